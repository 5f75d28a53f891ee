"""Environments of the thesis, registered with gymnasium under the ``adapt/`` namespace."""

from __future__ import annotations

import gymnasium
from gymnasium.envs.toy_text.frozen_lake import MAPS, generate_random_map

from adapt.core.envs.deepsea import DeepSeaEnv, DeepSeaThesisCodeEnv
from adapt.core.envs.riverswim import RiverSwimEnv
from adapt.core.envs.temperature import TemperatureControlEnv

__all__ = [
    "DeepSeaEnv",
    "DeepSeaThesisCodeEnv",
    "RiverSwimEnv",
    "TemperatureControlEnv",
    "frozenlake_map",
]

gymnasium.register(id="adapt/DeepSea-v0", entry_point="adapt.core.envs.deepsea:DeepSeaEnv")
gymnasium.register(
    id="adapt/DeepSeaThesisCode-v0", entry_point="adapt.core.envs.deepsea:DeepSeaThesisCodeEnv"
)
gymnasium.register(
    id="adapt/RiverSwim-v0",
    entry_point="adapt.core.envs.riverswim:RiverSwimEnv",
    max_episode_steps=20,
)
gymnasium.register(
    id="adapt/TemperatureControl-v0",
    entry_point="adapt.core.envs.temperature:TemperatureControlEnv",
    max_episode_steps=100,
)


def frozenlake_map(n: int) -> list[str]:
    """FrozenLake map of side `n`: gymnasium's standard 4x4 / 8x8 maps, else a fixed random one.

    Other sizes use `generate_random_map(size=n, p=0.8, seed=0)` (always has a path to the goal).
    """
    if n < 2:
        raise ValueError(f"FrozenLake map size must be >= 2, got {n}")
    if n == 4:
        return list(MAPS["4x4"])
    if n == 8:
        return list(MAPS["8x8"])
    return generate_random_map(size=n, p=0.8, seed=0)
