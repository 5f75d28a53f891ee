"""Data collection (Algorithms 5/6: each batch is consecutive fresh episodes, the last one cut)
and the statistics kept of it."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from scipy.stats import chi2_contingency

import adapt.core.envs  # noqa: F401
from adapt.core.data import (
    OutcomeTable,
    RolloutCollector,
    TabularVectorCollector,
    TransitionBuffer,
    make_collector,
)
from adapt.core.features.onehot import OneHotFeatures

#: probability that a correct implementation fails one of the chi-square checks below
FALSE_ALARM = 1e-4

#: ``n_envs`` of make_collector: the plain loop, the table with several rounds, the default
N_ENVS = [1, 2, 64]


def uniform(n_actions: int):
    return lambda obs: np.full((len(obs), n_actions), 1.0 / n_actions)


def constant(n_actions: int, action: int):
    return lambda obs: np.eye(n_actions)[np.full(len(obs), action)]


def tabular(table: np.ndarray):
    return lambda obs: table[np.asarray(obs, dtype=np.int64).reshape(-1)]


def skewed(n_states: int, n_actions: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).dirichlet(np.ones(n_actions), size=n_states)


def pieces(data) -> np.ndarray:
    """Lengths of a batch's episodes in order, the last one possibly cut (a batch without
    a start at step 0 counts its first steps as one piece)."""
    bounds = np.union1d(np.flatnonzero(data.episode_start), [0])
    return np.diff(np.r_[bounds, len(data)])


def homogeneity_pvalue(x: np.ndarray, y: np.ndarray, min_count: int = 20) -> float:
    """Chi-square test that two samples of an integer statistic share one distribution;
    adjacent values are pooled until every bin holds ``min_count`` observations."""
    size = max(x.max(), y.max()) + 1
    counts = np.stack([np.bincount(v, minlength=size) for v in (x, y)])
    bins, pending = [], np.zeros(2)
    for column in counts.T:
        pending = pending + column
        if pending.sum() >= min_count:
            bins.append(pending)
            pending = np.zeros(2)
    bins[-1] = bins[-1] + pending
    return chi2_contingency(np.array(bins).T).pvalue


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


@pytest.mark.parametrize("n_envs", N_ENVS)
def test_deep_sea_batches_are_consecutive_fresh_episodes(n_envs: int) -> None:
    """Deep Sea episodes last exactly N steps, one row per step: a batch of B steps of the
    sequential process visits row r at steps r, r + N, … (⌊B/N⌋ or ⌈B/N⌉ times), starts an
    episode every N steps from step 0 and cuts the last one, whatever the previous batch."""
    n = 10
    collector = make_collector(gym.make("adapt/DeepSea-v0", size=n), seed=0, n_envs=n_envs)
    policy = uniform(2)
    for _ in range(4):
        rows = collector.collect(200, policy).obs // n
        assert np.array_equal(np.bincount(rows, minlength=n), np.full(n, 20))
    collector.pop_episode_returns()
    for size in (10, 37, 200, 1000, 13):
        data = collector.collect(size, policy)
        step = np.arange(size) % n
        assert np.array_equal(np.bincount(data.obs // n, minlength=n), np.bincount(step))
        assert np.array_equal(data.obs // n, step)
        assert np.array_equal(data.episode_start, step == 0)
        assert np.array_equal(data.terminated, step == n - 1)
        complete = size // n * n
        returns = data.rewards[:complete].reshape(-1, n).sum(axis=1)
        assert np.allclose(collector.pop_episode_returns(), returns)  # not the cut episode's


@pytest.mark.parametrize("n_envs", [1, 64])
def test_episode_returns_are_those_of_the_episodes_that_ended_in_the_batch(n_envs: int) -> None:
    collector = make_collector(gym.make("FrozenLake-v1"), seed=0, n_envs=n_envs)
    for _ in range(20):
        data = collector.collect(57, uniform(4))  # < the 100-step limit: episodes terminate
        ends = np.r_[np.flatnonzero(data.episode_start)[1:] - 1, len(data) - 1]
        assert data.terminated[ends[:-1]].all()
        complete = ends if data.terminated[-1] else ends[:-1]
        episode = np.cumsum(data.episode_start) - 1
        returns = np.bincount(episode, weights=data.rewards)[: len(complete)]
        assert np.allclose(collector.pop_episode_returns(), returns)


@pytest.mark.parametrize("size, n_batches", [(10, 3000), (50, 1500), (200, 800)])
def test_frozenlake_batches_are_the_same_process_as_stepping_the_env(
    size: int, n_batches: int
) -> None:
    """Per batch (batches are independent): the number of episode starts, the length of the
    first episode and that of the last (cut) one, table vs env's ``step``, slippery 4x4 lake.

    Each of the 9 chi-square checks is at FALSE_ALARM; the same statistics tell the sampled
    process apart from one with another policy and from episodes carried over between batches.
    """
    policy = tabular(skewed(16, 4))

    def statistics(collector, policy) -> np.ndarray:
        rows = []
        for _ in range(n_batches):
            lengths = pieces(collector.collect(size, policy))
            rows.append((len(lengths), lengths[0], lengths[-1]))
        return np.array(rows).T

    plain = statistics(make_collector(gym.make("FrozenLake-v1"), seed=1, n_envs=1), policy)
    table = statistics(make_collector(gym.make("FrozenLake-v1"), seed=2, n_envs=64), policy)
    for x, y in zip(plain, table, strict=True):
        assert homogeneity_pvalue(x, y) > FALSE_ALARM
    # the checks have power: another policy, and episodes carried over from batch to batch
    other = statistics(make_collector(gym.make("FrozenLake-v1"), seed=3, n_envs=64), uniform(4))
    carried = statistics(RolloutCollector(gym.make("FrozenLake-v1"), seed=4), policy)
    for different in (other, carried):
        pvalues = [homogeneity_pvalue(x, y) for x, y in zip(plain, different, strict=True)]
        assert min(pvalues) < FALSE_ALARM


def transition_histogram(data, n_states: int, n_actions: int) -> np.ndarray:
    key = ((data.obs * n_actions + data.actions) * n_states + data.next_obs) * 2 + data.terminated
    return np.bincount(key.astype(np.int64), minlength=n_states * n_actions * n_states * 2)


@pytest.mark.parametrize("env_id", ["FrozenLake-v1", "adapt/RiverSwim-v0"])
def test_long_batches_have_the_transition_and_episode_length_distributions_of_env_step(
    env_id: str,
) -> None:
    """Chi-square tests on (s, a, s', terminated) frequencies and on episode lengths in one
    batch of 60,000 steps.

    FrozenLake is slippery with a 100-step limit and RiverSwim truncates at 20 steps, so both
    the dynamics and the time limits are compared; the policy is a skewed fixed table.
    """
    env = gym.make(env_id)
    n_states, n_actions = env.observation_space.n, env.action_space.n
    policy = tabular(skewed(n_states, n_actions))

    def histogram(data) -> np.ndarray:
        return transition_histogram(data, n_states, n_actions)

    plain = make_collector(env, seed=1, n_envs=1).collect(60_000, policy)
    table = make_collector(gym.make(env_id), seed=2, n_envs=32).collect(60_000, policy)
    counts = np.stack([histogram(plain), histogram(table)])
    assert chi2_contingency(counts[:, counts.sum(axis=0) > 0]).pvalue > FALSE_ALARM
    assert homogeneity_pvalue(pieces(plain)[:-1], pieces(table)[:-1]) > FALSE_ALARM
    # and the test has power: a different policy is detected
    other = make_collector(gym.make(env_id), seed=3, n_envs=32).collect(60_000, uniform(n_actions))
    counts = np.stack([histogram(plain), histogram(other)])
    assert chi2_contingency(counts[:, counts.sum(axis=0) > 0]).pvalue < FALSE_ALARM


@pytest.mark.parametrize("n_envs", [1, 64])
@pytest.mark.parametrize(
    "env_id, kwargs, max_episode_steps, length",
    [
        ("FrozenLake-v1", {"is_slippery": False}, None, 100),  # the env's TimeLimit
        ("FrozenLake-v1", {"is_slippery": False}, 200, 200),  # past the TimeLimit
        ("adapt/RiverSwim-v0", {}, None, 20),
        ("adapt/RiverSwim-v0", {}, 7, 7),
    ],
)
def test_max_episode_steps_caps_every_episode_and_ignores_truncation(
    env_id: str, kwargs: dict, max_episode_steps: int | None, length: int, n_envs: int
) -> None:
    """Always LEFT on the deterministic lake stays in the start cell: episodes never
    terminate, so they end at the cap (the thesis code's 200 steps) or at the env's limit."""
    env = gym.make(env_id, **kwargs)
    collector = make_collector(env, seed=0, n_envs=n_envs, max_episode_steps=max_episode_steps)
    for _ in range(2):
        data = collector.collect(1000, constant(env.action_space.n, 0))
        assert np.array_equal(data.episode_start, np.arange(1000) % length == 0)
        assert not data.terminated.any()
        assert len(collector.pop_episode_returns()) == 1000 // length


class Mirror(gym.ActionWrapper):
    """Swaps left with right and up with down: dynamics the table P does not know."""

    def action(self, action: int) -> int:
        return (int(action) + 2) % 4


def test_a_wrapper_that_changes_the_dynamics_is_stepped_with_a_warning() -> None:
    env = Mirror(gym.make("FrozenLake-v1", is_slippery=False))
    with pytest.warns(UserWarning, match="Mirror"):
        collector = make_collector(env, seed=0, n_envs=64)
    assert isinstance(collector, RolloutCollector)
    data = collector.collect(300, constant(4, 2))  # right, mirrored: left, into the wall
    assert (data.next_obs == 0).all()
    with pytest.raises(TypeError, match="Mirror"):
        TabularVectorCollector(env, seed=0, n_envs=64)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the wrappers of gymnasium.make are no reason to warn
        assert isinstance(make_collector(gym.make("FrozenLake-v1"), 0, 64), TabularVectorCollector)


@pytest.mark.parametrize("n_envs", [1, 16])
def test_collection_is_deterministic_for_a_seed(n_envs: int) -> None:
    def run(seed: int) -> list:
        collector = make_collector(gym.make("Taxi-v4"), seed=seed, n_envs=n_envs)
        return [collector.collect(size, uniform(6)) for size in (500, 37, 1200)]

    first, again, other = run(5), run(5), run(6)
    for field in ("obs", "actions", "rewards", "next_obs", "terminated", "episode_start"):
        for a, b in zip(first, again, strict=True):
            assert np.array_equal(getattr(a, field), getattr(b, field))
    assert not np.array_equal(first[0].actions, other[0].actions)


def test_envs_without_a_table_fall_back_to_the_plain_collector() -> None:
    collector = make_collector(gym.make("adapt/TemperatureControl-v0"), 0, 16)
    assert isinstance(collector, RolloutCollector) and not collector.carry_over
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
