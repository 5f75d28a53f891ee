"""pipelines/rlberry_peers.py's pure parts (rlberry itself runs in a venv of its own): the affine
reward map of PSRL's runs and bsuite's solve episode, checked by brute force on our Deep Sea; the
stochastic Deep Sea's FiniteMDP (its arrays, noise and bad flags) against our env, whose own
tests check it against bsuite's."""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

import adapt.core.envs  # noqa: F401
from adapt.core.tabular import TabularModel
from pipelines.rlberry_peers import (
    NoisyRewards,
    config_text,
    export_tables,
    grid_configs,
    mdp_arrays,
    parse_params,
    solve_episode,
    table_path,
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


def test_solve_episode_of_deep_sea_stochastic_is_bsuites_from_its_flags() -> None:
    """The stochastic criterion (running bad fraction below 0.8, from episode 100 on) on the env's
    flags, against bsuite's own deep_sea_stochastic ``find_solution`` on the same logs."""
    from pipelines.bsuite import bsuite_log, solutions

    assert solve_episode([0.99] * 120, [False] * 120, "deep_sea_stochastic") == 100
    assert solve_episode([0.99] * 99, [False] * 99, "deep_sea_stochastic") is None
    rng = np.random.default_rng(1)
    runs = [rng.random(300) < p for p in np.linspace(0.7, 0.9, 40)]
    ours = [solve_episode(np.zeros(len(bad)), bad, "deep_sea_stochastic") for bad in runs]
    logs = pd.concat([bsuite_log(np.zeros(len(bad)), 10, bad, agent="x", seed=i)
                      for i, bad in enumerate(runs)])
    found = solutions(logs, analysis="bsuite.experiments.deep_sea_stochastic.analysis")
    theirs = [int(row.episode) if row.solved else None for row in found.itertuples()]
    assert ours == theirs and any(ours) and None in ours


class FiniteMDPSteps:
    """rlberry's ``FiniteMDP`` stepping (rlberry/envs/finite_mdp.py: ``reset`` draws the initial
    state, ``step`` samples ``P[s, a]`` and rewards ``reward_fn``), for the project's venv."""

    def __init__(self, R, P, initial, seed):
        self.R, self.P, self.initial = R, P, initial
        self.rng = np.random.default_rng(seed)

    def reset(self, seed=None, options=None):
        self.state = int(self.rng.choice(len(self.initial), p=self.initial))
        return self.state, {}

    def step(self, action):
        next_state = int(self.rng.choice(self.P.shape[2], p=self.P[self.state, action]))
        reward = self.reward_fn(self.state, action, next_state)
        self.state = next_state
        return next_state, reward, False, False, {}

    def reward_fn(self, state, action, next_state):
        return self.R[state, action]


class NoisyFiniteMDPSteps(NoisyRewards, FiniteMDPSteps):
    pass


def test_the_stochastic_finite_mdp_is_our_stochastic_deep_sea(tmp_path) -> None:
    """``tables --stochastic`` then :func:`mdp_arrays`: the transitions of our
    ``deterministic=False`` Deep Sea (a right move fails with probability 1/N), its mean rewards,
    noise and bad pairs (an absorbing state past the end); :class:`NoisyRewards` replaying the
    env's episodes reports the env's bad flags, and its noise on the two noisy cells is N(0, 1)."""
    size = 5
    export_tables([size], tmp_path, stochastic=True)
    arrays = mdp_arrays(np.load(table_path(size, True, tmp_path)))
    env = gym.make("adapt/DeepSea-v0", size=size, deterministic=False)
    base = env.unwrapped
    absorbing = size * size
    for state in range(size * size):
        for action in range(2):
            expected = np.zeros(absorbing + 1)
            for prob, next_state, reward, terminated in base.P[state][action]:
                expected[absorbing if terminated else next_state] += prob
                assert reward == arrays["R"][state, action]
            np.testing.assert_allclose(arrays["P"][state, action], expected, atol=1e-15)
    right = base.action_mapping[0, 0]  # from cell 0 a right move reaches (1, 1) w.p. 1 - 1/N
    assert arrays["P"][0, right, size + 1] == pytest.approx(1 - 1 / size)
    assert arrays["noise_std"][absorbing].sum() == 0 and not arrays["bad_actions"][absorbing].any()
    np.testing.assert_array_equal(arrays["noise_std"][:absorbing], base.reward_noise_std)
    np.testing.assert_array_equal(arrays["bad_actions"][:absorbing], base.bad_actions)

    mdp = NoisyFiniteMDPSteps(arrays["R"], arrays["P"], arrays["initial"], seed=0)
    mdp.noise_std, mdp.bad_actions = arrays["noise_std"], arrays["bad_actions"]
    policy = np.random.default_rng(0)
    flags, noise = [], {0: [], 1: []}
    for episode in range(400):
        state, _ = env.reset(seed=episode)
        mdp.reset()
        done = False
        while not done:
            action = int(policy.integers(2))
            mdp.state = state  # the env's trajectory, replayed
            _, reward, *_ = mdp.step(action)
            if arrays["noise_std"][state, action]:
                noise[action].append(reward - arrays["R"][state, action])
            else:
                assert reward == arrays["R"][state, action]
            state, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        flags.append(info["bad_episode"])
    assert mdp.bad_flags() == flags and 0 < sum(flags) < len(flags)
    draws = np.concatenate([noise[0], noise[1]])
    assert len(draws) > 200
    assert abs(draws.mean()) < 4 / np.sqrt(len(draws))  # N(0, 1): mean within 4 standard errors
    assert abs(draws.std() - 1) < 4 / np.sqrt(2 * len(draws))
