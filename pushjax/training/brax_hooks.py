"""The few places where pushjax changes Brax SAC's behaviour, all in one context manager.

Brax 0.14.2's ``sac.train`` (1) always learns the entropy coefficient alpha, starting at
1.0, (2) restores only the policy and normalizer from a checkpoint, and (3) never hands the
full learner state to the caller. The paper fixes alpha = 0.2, and ``--resume`` needs the
whole learner state. Rather than copying Brax's training loop, ``sac_hooks`` patches, for
the duration of one ``train`` call:

* ``_init_training_state``: starts from a given learner state (resume) and/or sets
  ``log_alpha = log(alpha)`` for a fixed alpha;
* ``losses.make_losses``: with a fixed alpha the alpha loss is a constant 0, so its
  gradient is exactly 0 and Adam leaves ``log_alpha`` untouched (alpha stays fixed);
* ``jax.pmap`` for the function named ``training_epoch`` only: records the learner state
  each epoch returns, so the progress callback can checkpoint it.

The patches are checked against the Brax version they were written for (``BRAX_VERSIONS``) and
``EpochRecorder.check_fired`` fails loudly when a Brax change stopped the capture from firing.

Also the ``jax.device_put_replicated`` shim: jax >= 0.10 removed it and brax 0.14.2 still
calls it. Remove the shim once brax stops calling it.
"""
from __future__ import annotations

import contextlib
import importlib.metadata
import math
from typing import Any

import jax
import jax.numpy as jnp


def install_device_put_replicated_shim() -> None:
    """brax 0.14.2 calls jax.device_put_replicated, removed in jax 0.10."""
    if not hasattr(jax, "device_put_replicated"):
        from jax._src.api import device_put_replicated  # noqa: PLC0415
        jax.device_put_replicated = device_put_replicated


install_device_put_replicated_shim()

BRAX_VERSIONS = ("0.14.",)  # the releases whose sac.train these patches were written against


def check_brax_version() -> None:
    version = importlib.metadata.version("brax")
    if not version.startswith(BRAX_VERSIONS):
        raise RuntimeError(f"--algo brax patches Brax {' / '.join(v + 'x' for v in BRAX_VERSIONS)} internals; "
                           f"brax {version} is installed: use --algo pushjax or install brax 0.14")

from brax.training.agents.sac import losses as sac_losses  # noqa: E402
from brax.training.agents.sac import train as sac_train  # noqa: E402


class EpochRecorder:
    """Holds the learner state after the latest training epoch (replicated over devices)."""

    def __init__(self):
        self.training_state: Any = None

    def unreplicated(self) -> Any:
        return jax.tree.map(lambda x: x[0], self.training_state)

    def param_trees(self) -> tuple:
        """The replicated parameters (leading axis = device)."""
        s = self.training_state
        return s.policy_params, s.q_params, s.target_q_params, s.alpha_params

    def check_fired(self) -> None:
        if self.training_state is None:
            raise RuntimeError("Brax's sac.train ran without the learner-state capture firing "
                               "(brax_hooks no longer matches this Brax); use --algo pushjax")


@contextlib.contextmanager
def sac_hooks(alpha: float | None, initial_state: Any = None):
    """Patch Brax SAC for fixed/learned alpha, resume and per-epoch learner-state capture.

    alpha: fixed entropy coefficient, or None to let Brax learn it (its default).
    initial_state: the state dict of an unreplicated Brax SAC TrainingState (resume).
    Yields an EpochRecorder.
    """
    check_brax_version()
    recorder = EpochRecorder()
    orig_init = sac_train._init_training_state
    orig_make_losses = sac_losses.make_losses
    orig_pmap = jax.pmap

    def init_training_state(*args, local_devices_to_use, **kwargs):
        state = orig_init(*args, local_devices_to_use=local_devices_to_use, **kwargs)
        if initial_state is not None:
            from pushjax.training.checkpoint import restore  # noqa: PLC0415

            fresh = jax.tree.map(lambda x: x[0], state)
            loaded = jax.tree.map(jnp.asarray, restore(fresh, initial_state, "Brax learner state"))
            state = jax.device_put_replicated(loaded, jax.local_devices()[:local_devices_to_use])
        if alpha is not None:
            state = state.replace(alpha_params=jnp.full_like(state.alpha_params, math.log(alpha)))
        return state

    def make_losses(*args, **kwargs):
        alpha_loss, critic_loss, actor_loss = orig_make_losses(*args, **kwargs)
        if alpha is None:
            return alpha_loss, critic_loss, actor_loss

        def fixed_alpha_loss(log_alpha, *a, **k):
            return 0.0 * log_alpha  # constant: zero gradient, alpha never moves

        return fixed_alpha_loss, critic_loss, actor_loss

    def pmap(fun, *args, **kwargs):
        mapped = orig_pmap(fun, *args, **kwargs)
        if getattr(fun, "__name__", "") != "training_epoch":
            return mapped

        def recorded(*a, **k):
            out = mapped(*a, **k)
            recorder.training_state = out[0]
            return out

        return recorded

    sac_train._init_training_state = init_training_state
    sac_losses.make_losses = make_losses
    jax.pmap = pmap
    try:
        yield recorder
    finally:
        sac_train._init_training_state = orig_init
        sac_losses.make_losses = orig_make_losses
        jax.pmap = orig_pmap
