"""Training wrappers: Brax's episode/vmap wrappers plus an auto-reset that draws a *fresh*
episode (new Table 1 randomization) every time an environment finishes.

Brax's ``AutoResetWrapper`` restores the first reset state of each environment, which
would replay one randomization per environment for the whole run.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
from brax.envs.base import Env, State, Wrapper
from brax.envs.wrappers.training import EpisodeWrapper, VmapWrapper

from pushjax.mjx_env import EPISODE_INFO_KEYS


class FreshAutoResetWrapper(Wrapper):
    """On ``done``, replace the state with ``reset(new key)`` (batched env below).

    ``info["final_obs"]``: the observation the step produced, before a finished episode's
    is replaced by the fresh episode's first (equal to ``obs`` where nothing finished): the
    true next observation of a time-limit truncation, which the learner bootstraps from."""

    def reset(self, rng: jax.Array) -> State:
        state = self.env.reset(rng)
        state.info["final_obs"] = state.obs
        return state

    def step(self, state: State, action: jax.Array) -> State:
        if "steps" in state.info:
            state.info.update(steps=jnp.where(state.done, jnp.zeros_like(state.info["steps"]), state.info["steps"]))
        state = state.replace(done=jnp.zeros_like(state.done))
        state = self.env.step(state, action)
        keys = jax.vmap(lambda k: jax.random.split(k)[0])(state.info["rng"])
        fresh = self.env.reset(keys)
        done = state.done

        def where_done(new, old):
            if old.ndim == 0 or old.shape[0] != done.shape[0]:
                return old  # unbatched leaves (e.g. empty backend buffers) are shared
            d = jnp.reshape(done, (done.shape[0],) + (1,) * (old.ndim - 1))
            return jnp.where(d, new, old)

        pipeline_state = jax.tree.map(where_done, fresh.pipeline_state, state.pipeline_state)
        obs = where_done(fresh.obs, state.obs)
        info = dict(state.info)
        info["final_obs"] = state.obs
        for k in EPISODE_INFO_KEYS:
            info[k] = where_done(fresh.info[k], state.info[k])
        return state.replace(pipeline_state=pipeline_state, obs=obs, info=info)


def wrap_for_training(env: Env, episode_length: int, action_repeat: int = 1,
                      randomization_fn=None) -> Env:
    """Vmap -> EpisodeWrapper (truncation at ``episode_length``) -> fresh auto-reset.

    Same signature as ``brax.envs.training.wrap`` so it can be Brax SAC's ``wrap_env_fn``.
    ``randomization_fn`` is not supported: randomization is per episode, inside the env.
    """
    if randomization_fn is not None:
        raise ValueError("per-episode randomization is done by PushEnv; randomization_fn is not supported")
    env = VmapWrapper(env)
    env = EpisodeWrapper(env, episode_length, action_repeat)
    return FreshAutoResetWrapper(env)
