"""A uniform replay buffer as plain JAX arrays (jit-, scan- and pmap-friendly).

One ring of ``capacity`` transitions per device. Each vectorized environment step inserts
one transition per environment with ``dynamic_update_slice`` (the capacity is a multiple
of the batch of environments, so a batch never wraps); sampling draws indices uniformly
from the filled part.

A transition (all float32): ``obs`` (n, obs_size), ``action`` (n, act_size), ``reward``
(n,), ``discount`` (n,): 0 after a termination (success, failure, non-finite physics), 1
otherwise, including time-limit truncation, whose ``next_obs`` is the episode's true last
observation (``pushjax.wrappers`` keeps it), so the critic bootstraps through it; ``last``
(n,): 1 where the episode ended (termination or truncation; the next row of that environment
starts a new episode).

n-step returns (``sample_n_step``): the rows of one environment are ``stride`` (= environments
per insert) apart, so a sampled row's next n - 1 transitions are found without an index.
"""
from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np


class Transition(NamedTuple):
    obs: jax.Array
    action: jax.Array
    reward: jax.Array
    discount: jax.Array
    next_obs: jax.Array
    last: jax.Array


class ReplayBuffer(NamedTuple):
    data: Transition
    insert_at: jax.Array   # int32: next row written
    size: jax.Array        # int32: rows holding data (<= capacity)

    @property
    def capacity(self) -> int:
        return int(self.data.reward.shape[0])


def ring_capacity(requested: int, batch: int) -> int:
    """The largest multiple of ``batch`` that is <= ``requested`` (at least ``batch``)."""
    return max(batch, (requested // batch) * batch)


def init(capacity: int, obs_size: int, action_size: int) -> ReplayBuffer:
    z = lambda *s: jnp.zeros(s, jnp.float32)  # noqa: E731
    data = Transition(z(capacity, obs_size), z(capacity, action_size), z(capacity), z(capacity),
                      z(capacity, obs_size), z(capacity))
    return ReplayBuffer(data, jnp.zeros((), jnp.int32), jnp.zeros((), jnp.int32))


def insert(buf: ReplayBuffer, batch: Transition) -> ReplayBuffer:
    """Write ``n`` transitions at ``insert_at`` (``capacity`` must be a multiple of ``n``)."""
    n = batch.reward.shape[0]
    cap = buf.capacity
    if cap % n:
        raise ValueError(f"replay capacity {cap} is not a multiple of the insert batch {n}")
    at = buf.insert_at
    data = jax.tree.map(lambda store, x: jax.lax.dynamic_update_slice_in_dim(store, x.astype(store.dtype), at, 0),
                        buf.data, batch)
    return ReplayBuffer(data, (at + n) % cap, jnp.minimum(buf.size + n, cap))


def restore_state(template: ReplayBuffer, saved: dict, envs_per_device: int, restore) -> ReplayBuffer:
    """A saved replay buffer (state dict, leading device axis) restored into ``template`` with
    ``restore`` (``checkpoint.restore``), ready for a resumed run: a buffer saved before the
    ``last`` column existed gets one (no episode end known), and the newest row of every
    environment is marked as an episode end, since the resumed run starts fresh episodes (an
    n-step return must not run on into them; its next_obs is still the true next observation)."""
    data = dict(saved.get("data", {}))
    if "last" not in data:
        data["last"] = np.zeros(np.shape(template.data.last), np.float32)
    buf = restore(template, {**saved, "data": data}, "replay buffer")
    last = np.array(buf.data.last)
    cap = last.shape[-1]
    for d in range(last.shape[0]):  # one ring per device
        if int(np.asarray(buf.size)[d]) > 0:
            last[d, (int(np.asarray(buf.insert_at)[d]) - envs_per_device + np.arange(envs_per_device)) % cap] = 1.0
    return buf._replace(data=buf.data._replace(last=last))


def sample(buf: ReplayBuffer, key: jax.Array, batch_size: int) -> Transition:
    """``batch_size`` transitions drawn uniformly (with replacement) from the filled rows."""
    idx = jax.random.randint(key, (batch_size,), 0, jnp.maximum(buf.size, 1))
    return jax.tree.map(lambda store: jnp.take(store, idx, axis=0), buf.data)


def sample_n_step(buf: ReplayBuffer, key: jax.Array, batch_size: int, n_step: int, stride: int,
                  gamma: float) -> Transition:
    """``batch_size`` n-step transitions: for a uniformly drawn row of one environment and its
    next ``n_step - 1`` rows (``stride`` apart), ``reward`` = sum_k gamma^k r_k up to and
    including the first episode end, ``next_obs`` that step's next observation and ``discount``
    gamma^(m-1) * d_(m-1) for the m steps used, so ``reward + gamma * discount * V(next_obs)`` is
    the n-step target. Rows too new to have ``n_step - 1`` successors are not drawn.
    ``n_step`` = 1 gives ``sample``'s transitions."""
    span = (n_step - 1) * stride
    oldest = jnp.where(buf.size < buf.capacity, 0, buf.insert_at)
    j = jax.random.randint(key, (batch_size,), 0, jnp.maximum(buf.size - span, 1))
    rows = [(oldest + j + k * stride) % buf.capacity for k in range(n_step)]
    take = lambda store, idx: jnp.take(store, idx, axis=0)  # noqa: E731
    d = buf.data
    ret = boot = jnp.zeros((batch_size,), jnp.float32)
    next_obs = jnp.zeros((batch_size, d.next_obs.shape[-1]), d.next_obs.dtype)
    alive = jnp.ones((batch_size,), jnp.float32)  # 0 once an episode end was included
    g = 1.0
    for idx in rows:
        ret = ret + alive * g * take(d.reward, idx)
        boot = jnp.where(alive > 0, g * take(d.discount, idx), boot)
        next_obs = jnp.where((alive > 0)[:, None], take(d.next_obs, idx), next_obs)
        alive = alive * (1.0 - take(d.last, idx))
        g = g * gamma
    first = rows[0]
    return Transition(take(d.obs, first), take(d.action, first), ret, boot, next_obs, take(d.last, first))
