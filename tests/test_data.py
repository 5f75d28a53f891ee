"""Data collection and the statistics kept of it."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from scipy.stats import chi2_contingency

import adapt.envs  # noqa: F401
from adapt.data import (
    OutcomeTable,
    RolloutCollector,
    TabularVectorCollector,
    TransitionBuffer,
    make_collector,
)
from adapt.features.onehot import OneHotFeatures

#: probability that a correct implementation fails one of the chi-square checks below
FALSE_ALARM = 1e-4


def uniform(n_actions: int):
    return lambda obs: np.full((len(obs), n_actions), 1.0 / n_actions)


def skewed(n_states: int, n_actions: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).dirichlet(np.ones(n_actions), size=n_states)


@pytest.mark.parametrize(
    "env_id",
    ["FrozenLake-v1", "Taxi-v4", "adapt/DeepSea-v0", "adapt/RiverSwim-v0", "CliffWalking-v1"],
)
def test_outcome_table_is_the_envs_own_table(env_id: str) -> None:
    env = gym.make(env_id)
    table = OutcomeTable.from_env(env)
    P = env.unwrapped.P
    for s in range(table.n_states):
        for a in range(table.n_actions):
            row = s * table.n_actions + a
            outcomes = P[s][a]
            probs = np.diff(np.r_[0.0, table.cumulative[row, : len(outcomes)]])
            assert np.allclose(probs, [o[0] for o in outcomes], atol=1e-12)
            assert list(table.next_state[row, : len(outcomes)]) == [o[1] for o in outcomes]
            assert list(table.reward[row, : len(outcomes)]) == [o[2] for o in outcomes]
            assert list(table.terminated[row, : len(outcomes)]) == [o[3] for o in outcomes]
            assert np.isinf(table.cumulative[row, len(outcomes) :]).all()


def transition_histogram(data, n_states: int, n_actions: int) -> np.ndarray:
    key = ((data.obs * n_actions + data.actions) * n_states + data.next_obs) * 2 + data.terminated
    return np.bincount(key.astype(np.int64), minlength=n_states * n_actions * n_states * 2)


def episode_lengths(data, n_envs: int = 1) -> np.ndarray:
    """Lengths of the completed episodes; batched data interleave ``n_envs`` episodes by step."""
    starts = data.episode_start.reshape(-1, n_envs)
    return np.concatenate([np.diff(np.flatnonzero(starts[:, e])) for e in range(n_envs)])


@pytest.mark.parametrize("env_id", ["FrozenLake-v1", "adapt/RiverSwim-v0"])
def test_batched_collection_is_the_same_process_as_env_step(env_id: str) -> None:
    """Chi-square tests on (s, a, s', terminated) frequencies and on episode lengths.

    FrozenLake is slippery with a 100-step limit and RiverSwim truncates at 20 steps, so both
    the dynamics and the time limits are compared; the policy is a skewed fixed table.
    """
    env = gym.make(env_id)
    n_states, n_actions = env.observation_space.n, env.action_space.n
    table = skewed(n_states, n_actions)

    def policy(obs):
        return table[np.asarray(obs, dtype=np.int64).reshape(-1)]

    plain = RolloutCollector(env, seed=1).collect(60_000, policy)
    batched = TabularVectorCollector(gym.make(env_id), seed=2, n_envs=32).collect(60_000, policy)
    counts = np.stack(
        [
            transition_histogram(plain, n_states, n_actions),
            transition_histogram(batched, n_states, n_actions),
        ]
    )
    counts = counts[:, counts.sum(axis=0) > 0]
    assert chi2_contingency(counts).pvalue > FALSE_ALARM
    lengths = [episode_lengths(plain), episode_lengths(batched, n_envs=32)]
    top = max(np.percentile(np.concatenate(lengths), 95).astype(int), 2)
    histogram = np.stack([np.bincount(np.minimum(x, top), minlength=top + 1) for x in lengths])
    histogram = histogram[:, histogram.sum(axis=0) > 0]
    assert chi2_contingency(histogram).pvalue > FALSE_ALARM
    # and the test has power: a different policy is detected
    other = TabularVectorCollector(gym.make(env_id), seed=3, n_envs=32).collect(
        60_000, uniform(n_actions)
    )
    counts = np.stack(
        [
            transition_histogram(plain, n_states, n_actions),
            transition_histogram(other, n_states, n_actions),
        ]
    )
    counts = counts[:, counts.sum(axis=0) > 0]
    assert chi2_contingency(counts).pvalue < FALSE_ALARM


def test_batched_collection_applies_the_time_limit() -> None:
    env = gym.make("adapt/RiverSwim-v0")  # never terminates; truncated at 20 steps
    data = TabularVectorCollector(env, seed=0, n_envs=8).collect(8 * 100, uniform(2))
    lengths = episode_lengths(data, n_envs=8)
    assert (lengths == 20).all() and len(lengths) > 0
    assert not data.terminated.any()


def test_batched_collection_is_deterministic() -> None:
    runs = [
        TabularVectorCollector(gym.make("Taxi-v4"), seed=5, n_envs=16).collect(5000, uniform(6))
        for _ in range(2)
    ]
    for field in ("obs", "actions", "rewards", "next_obs", "terminated", "episode_start"):
        assert np.array_equal(getattr(runs[0], field), getattr(runs[1], field))


def test_envs_without_a_table_fall_back_to_the_plain_collector() -> None:
    assert isinstance(
        make_collector(gym.make("adapt/TemperatureControl-v0"), 0, 16), RolloutCollector
    )
    assert isinstance(make_collector(gym.make("Taxi-v4"), 0, 16), TabularVectorCollector)
    assert isinstance(make_collector(gym.make("Taxi-v4"), 0, 1), RolloutCollector)


def test_incremental_counts_equal_counts_of_all_data() -> None:
    env = gym.make("FrozenLake-v1")
    features = OneHotFeatures(env.observation_space, env.action_space)
    collector = TabularVectorCollector(env, seed=0, n_envs=8)
    batches = [collector.collect(700, uniform(4)) for _ in range(5)]
    dataset = features.dataset(None)
    everything = TransitionBuffer()
    for batch in batches:
        dataset.add(batch)
        everything.add(batch)
    incremental, direct = dataset.counts(), features.counts(everything.transitions())
    for field in ("sa", "next_state", "count", "n_sa", "reward_sum", "start_counts"):
        assert np.array_equal(getattr(incremental, field), getattr(direct, field)), field
    assert dataset.window is None  # all-data mode keeps counts only


def test_windowed_dataset_counts_the_most_recent_transitions() -> None:
    env = gym.make("FrozenLake-v1")
    features = OneHotFeatures(env.observation_space, env.action_space)
    collector = TabularVectorCollector(env, seed=0, n_envs=8)
    dataset = features.dataset(1000)
    batches = [collector.collect(700, uniform(4)) for _ in range(3)]
    for batch in batches:
        dataset.add(batch)
    recent = batches[1].concat(batches[2]).tail(1000)
    assert np.array_equal(dataset.counts().n_sa, features.counts(recent).n_sa)
    assert dataset.counts().n_sa.sum() == 1000
