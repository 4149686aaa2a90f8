"""Policies with one interface for every consumer (evaluation, deployment, tests):
``policy.act(obs, target_xy) -> action`` with numpy in, numpy out; ``act_batch`` in JAX.

* ``NeuralPolicy``: a trained SAC actor from a checkpoint (deterministic: the mode of
  the tanh-Gaussian), jitted once; ``sample`` draws from the distribution instead
  (``pushjax.stall_exploration``).
* ``ScriptedPolicy``: the reference pusher of ``pushjax.scripted``.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from pushjax.config import TaskConfig
from pushjax.scripted import scripted_action
from pushjax.training import checkpoint as ckpt
from pushjax.training.networks import make_networks
from brax.training.acme import running_statistics, specs
from brax.training.agents.sac import networks as sac_networks


class PolicyMismatchError(ckpt.CheckpointError):
    """The policy's observation/action sizes do not fit the task it is asked to run."""


@dataclass(frozen=True)
class ScriptedPolicy:
    task: TaskConfig
    name: str = "scripted"

    def act(self, obs, target_xy):
        return np.asarray(scripted_action(np.asarray(obs), np.asarray(target_xy), self.task, np))

    def act_batch(self, obs, target_xy):
        return jax.vmap(lambda o, t: scripted_action(o, t, self.task, jnp))(obs, target_xy)


class NeuralPolicy:
    def __init__(self, checkpoint: ckpt.Checkpoint):
        self.checkpoint = checkpoint
        self.config = checkpoint.config
        self.task = checkpoint.config.env.task
        self.name = checkpoint.path.name
        nets = make_networks(self.config.sac, checkpoint.observation_size, checkpoint.action_size)
        make_policy = sac_networks.make_inference_fn(nets)
        norm_state, policy_state = checkpoint.params
        try:
            norm = ckpt.restore(running_statistics.init_state(specs.Array((checkpoint.observation_size,),
                                                                          jnp.float32)),
                                norm_state, "observation normalizer")
            pol = ckpt.restore(nets.policy_network.init(jax.random.PRNGKey(0)), policy_state, "policy")
        except ckpt.CheckpointError as exc:
            raise ckpt.CheckpointError(f"checkpoint {checkpoint.path}: {exc}") from None
        params = jax.tree.map(jnp.asarray, (norm, pol))
        dist = nets.parametric_action_distribution

        def sample_one(o, key, temperature):  # tanh(loc + temperature * std * normal)
            d = dist.create_dist(nets.policy_network.apply(*params, o[None])[0])
            return jnp.tanh(d.loc + temperature * d.scale * jax.random.normal(key, d.loc.shape))

        try:
            fn = make_policy(params, deterministic=True)
            self._batch = jax.jit(lambda o: fn(o, jax.random.PRNGKey(0))[0])
            self._one = jax.jit(lambda o: fn(o[None], jax.random.PRNGKey(0))[0][0])
            self._sample = jax.jit(sample_one)
            self._one(jnp.zeros(checkpoint.observation_size))
        except Exception as exc:  # parameter shapes that do not fit the networks
            raise ckpt.CheckpointError(
                f"checkpoint {checkpoint.path}: parameters do not fit the configured networks ({type(exc).__name__})"
            ) from None

    def check_fits(self, task: TaskConfig) -> None:
        """PolicyMismatchError unless the task's observation and action are the checkpoint's:
        the sizes, and the observation's entries by name where the checkpoint records them (9
        values are either the target or the object's yaw appended to Eq. 4)."""
        if task.observation_size != self.checkpoint.observation_size or task.action_size != self.checkpoint.action_size:
            raise PolicyMismatchError(
                f"checkpoint {self.checkpoint.path} expects observations of size {self.checkpoint.observation_size} "
                f"and actions of size {self.checkpoint.action_size}, but the task has "
                f"{task.observation_size} and {task.action_size}")
        from pushjax.task import observation_names  # noqa: PLC0415

        names = self.checkpoint.meta.get("observation_names")
        if names is not None and tuple(names) != observation_names(task):
            raise PolicyMismatchError(
                f"checkpoint {self.checkpoint.path} expects the observation [{', '.join(names)}], but the task "
                f"gives [{', '.join(observation_names(task))}] (check --randomize-target / --observe-object-yaw / --observe-object-shape)")

    def act(self, obs, target_xy=None):
        return np.asarray(self._one(jnp.asarray(obs, jnp.float32)))

    def act_batch(self, obs, target_xy=None):
        return self._batch(obs)

    def sample(self, obs, key, temperature: float = 1.0):
        """An action drawn from the tanh-Gaussian (its pre-tanh std times ``temperature``) with ``key``."""
        return np.asarray(self._sample(jnp.asarray(obs, jnp.float32), key, jnp.float32(temperature)))


def load_policy(path_or_name: str | os.PathLike, task: TaskConfig | None = None):
    """``"scripted"`` or a checkpoint directory. Raises CheckpointError with a one-line message."""
    if str(path_or_name) == "scripted":
        return ScriptedPolicy(task or TaskConfig())
    pol = NeuralPolicy(ckpt.load(path_or_name))
    if task is not None:
        pol.check_fits(task)
    return pol
