"""pipelines/rlberry_peers.py's pure parts (rlberry itself runs in a venv of its own): the affine
reward map of PSRL's runs and bsuite's solve episode, checked by brute force on our Deep Sea."""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np
import pytest

import adapt.core.envs  # noqa: F401
from adapt.core.tabular import TabularModel
from pipelines.rlberry_peers import (
    config_text,
    grid_configs,
    parse_params,
    solve_episode,
    unit_map,
    unit_return,
)


def every_episode(size: int) -> tuple[np.ndarray, np.ndarray]:
    """The return of each of the 2^N action sequences of Deep Sea N, and the same with every
    reward of the table mapped by unit_map (one row per sequence)."""
    env = gym.make("adapt/DeepSea-v0", size=size).unwrapped
    reward = TabularModel.from_env(env).reward  # (S, A)
    low, width = unit_map(reward)
    raw, mapped = [], []
    for actions in itertools.product(range(2), repeat=size):
        state, total, total_mapped = 0, 0.0, 0.0
        for action in actions:
            ((_, state_next, r, _),) = env.P[state][action]
            assert r == reward[state, action]
            total += r
            total_mapped += (r - low) / width
            state = state_next
        raw.append(total)
        mapped.append(total_mapped)
    return np.array(raw), np.array(mapped)


@pytest.mark.parametrize("size", [3, 5, 8])
def test_the_unit_map_keeps_every_episodes_ranking_and_maps_back(size: int) -> None:
    env = gym.make("adapt/DeepSea-v0", size=size).unwrapped
    reward = TabularModel.from_env(env).reward
    low, width = unit_map(reward)
    mapped_table = (reward - low) / width
    assert mapped_table.min() == 0.0 and mapped_table.max() == 1.0  # Bernoulli means
    raw, mapped = every_episode(size)
    # the same order of all 2^N episodes (ties included), and the optimum is the one episode
    assert (np.argsort(raw, kind="stable") == np.argsort(mapped, kind="stable")).all()
    assert (np.sign(raw[:, None] - raw[None]) == np.sign(mapped[:, None] - mapped[None])).all()
    assert np.isclose(raw.max(), 0.99) and (raw == raw.max()).sum() == 1
    back = np.array([unit_return(m, size, low, width) for m in mapped])
    np.testing.assert_allclose(back, raw, atol=1e-12)
    # bsuite's bad episodes (return < 1/2) are the same episodes after mapping back
    assert ((back < 0.5) == (raw < 0.5)).all()


def test_solve_episode_is_bsuites_first_episode_below_a_running_bad_fraction_of_09() -> None:
    assert solve_episode([0.0] * 5) is None
    assert solve_episode([]) is None
    assert solve_episode([0.99]) == 1  # 0/1 bad
    # 9 bad then good ones: fractions 9/10 = 0.9 (not below), 9/11 < 0.9 -> episode 11
    assert solve_episode([0.0] * 9 + [0.99] * 3) == 11
    runs = np.random.default_rng(0).choice([0.0, 0.99], size=(50, 40), p=[0.85, 0.15])
    for returns in runs:  # against the running fraction computed one episode at a time
        bad, expected = 0, None
        for i, r in enumerate(returns, start=1):
            bad += r < 0.5
            if bad / i < 0.9:
                expected = i
                break
        assert solve_episode(list(returns)) == expected


def test_scan_configs_are_every_combination_in_order() -> None:
    configs = grid_configs(["bonus_scale_factor=0,0.5", "real_time_dp=true,false"])
    assert configs == [
        {"bonus_scale_factor": 0, "real_time_dp": True},
        {"bonus_scale_factor": 0, "real_time_dp": False},
        {"bonus_scale_factor": 0.5, "real_time_dp": True},
        {"bonus_scale_factor": 0.5, "real_time_dp": False},
    ]
    assert config_text(configs[2]) == "bonus_scale_factor=0.5 real_time_dp=True"
    assert config_text({}) == "defaults"
    with pytest.raises(SystemExit, match="expected key=value"):
        parse_params(["bonus_scale_factor"])
