"""The SAC networks for a configuration (Brax's, with our hidden sizes and normalizer)."""
from __future__ import annotations

import functools

from brax.training.acme import running_statistics
from brax.training.agents.sac import networks as sac_networks

from pushjax.config import SACConfig


def network_factory(sac: SACConfig):
    """A Brax ``network_factory`` honouring ``sac.hidden_sizes``."""
    return functools.partial(sac_networks.make_sac_networks, hidden_layer_sizes=tuple(sac.hidden_sizes),
                             q_network_layer_norm=bool(sac.critic_layer_norm))


def make_networks(sac: SACConfig, observation_size: int, action_size: int) -> sac_networks.SACNetworks:
    preprocess = running_statistics.normalize if sac.normalize_observations else (lambda x, y: x)
    return network_factory(sac)(observation_size=observation_size, action_size=action_size,
                                preprocess_observations_fn=preprocess)
