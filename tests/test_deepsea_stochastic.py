"""Deep Sea's stochastic mode (``env.deterministic=false``) against bsuite 0.3.6's
``DeepSea(size, deterministic=False)``: transition and reward frequencies, both sampled, within
their confidence intervals; bsuite's bad episodes; the table collector's noise and flags; the
deep_sea_stochastic criterion and the episode tables that carry the flags."""

from __future__ import annotations

import itertools
import warnings
from functools import partial

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
import torch
from bsuite.environments import deep_sea  # the test dependency bsuite==0.3.6 (dev extra)
from gymnasium.utils.env_checker import check_env

import adapt.core.envs  # noqa: F401  (registers adapt/DeepSea-v0)
from adapt.core.algorithms.base import TrainingCallback
from adapt.core.algorithms.counting import Counting
from adapt.core.algorithms.reinforce import Reinforce
from adapt.core.algorithms.sb3 import StableBaselinesAgent
from adapt.core.data import RolloutCollector, TabularVectorCollector
from adapt.core.envs.deepsea import BsuiteSolved, DeepSeaEnv
from adapt.core.evaluation import write_episodes
from adapt.core.features.onehot import OneHotFeatures
from adapt.core.tabular import TabularModel
from pipelines.bsuite import bsuite_log, solutions
from pipelines.episodes import compact, expand

#: a normal quantile wide enough that a right implementation fails one test in ~10^5
Z = 4.4
#: steps from a (cell, action) with a random outcome (a right move that can fail, or noise);
#: at N = 5 the failure frequency's interval is 0.2 ± 0.018, its noise variance's 1 ± 0.062
SAMPLES = 10_000


def bsuite_env(size: int, seed: int) -> deep_sea.DeepSea:
    return deep_sea.DeepSea(size=size, deterministic=False, mapping_seed=42, seed=seed)


def ours_from(env: DeepSeaEnv, cell: int, action: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Next cells and rewards of ``n`` steps of ``action`` from ``cell`` (our env)."""
    cells, rewards = np.empty(n, dtype=np.int64), np.empty(n)
    for i in range(n):
        env.s = cell
        cells[i], rewards[i], *_ = env.step(action)
    return cells, rewards


def theirs_from(
    env: deep_sea.DeepSea, row: int, col: int, action: int, n: int
) -> tuple[np.ndarray, np.ndarray]:
    """New columns and rewards of ``n`` steps of ``action`` from ``(row, col)`` (bsuite's)."""
    cols, rewards = np.empty(n, dtype=np.int64), np.empty(n)
    for i in range(n):
        env.reset()
        env._row, env._column = row, col
        step = env.step(action)
        cols[i], rewards[i] = env._column, step.reward
    return cols, rewards


def within_binomial(count: int, n: int, p: float) -> bool:
    return abs(count / n - p) <= Z * np.sqrt(p * (1 - p) / n) + 1e-12


def test_check_env_stochastic() -> None:
    check_env(DeepSeaEnv(size=6, deterministic=False), skip_render_check=True)
    check_env(gym.make("adapt/DeepSea-v0", size=6, deterministic=False).unwrapped,
              skip_render_check=True)


def test_deterministic_mode_has_no_noise_and_no_flags() -> None:
    env = DeepSeaEnv(size=5)
    assert env.reward_noise_std is None and env.bad_actions is None
    env.reset(seed=0)
    *_, info = env.step(0)
    assert info == {"prob": 1.0}
    assert all(len(env.P[s][a]) == 1 for s in range(25) for a in range(2))


# cells (row, col) at N = 5, where the failure probability 1/N is large: the start, the last
# column above the bottom row (right cannot fail there), the bottom row's two noisy end cells
CELLS = [(0, 0), (3, 4), (4, 0), (4, 4)]


@pytest.mark.parametrize(("row", "col"), CELLS)
def test_transitions_and_rewards_equal_bsuite(row: int, col: int) -> None:
    """Both actions from each cell, 10,000 steps each in our env and in bsuite's where the
    outcome is random (100 where it is not): the frequency
    of the failed right move (column unchanged) against the table's 1/N and each other within
    binomial intervals; the reward mean and variance against the table's expected reward and
    the noise (N(0, 1) in the bottom row's end cells, none elsewhere) and each other."""
    n = 5
    ours = DeepSeaEnv(size=n, deterministic=False)
    ours.reset(seed=row * n + col)
    theirs = bsuite_env(n, seed=100 + row * n + col)
    np.testing.assert_array_equal(ours.action_mapping, theirs._action_mapping)
    cell = row * n + col
    noisy = row == n - 1 and col in (0, n - 1)
    for action in range(2):
        right = action == ours.action_mapping[row, col]
        random = noisy or (right and col < n - 1)
        samples = SAMPLES if random else 100
        next_cells, our_rewards = ours_from(ours, cell, action, samples)
        their_cols, their_rewards = theirs_from(theirs, row, col, action, samples)
        our_cols = next_cells % n
        new_row = min(row + 1, n - 1)
        assert (next_cells // n == new_row).all()
        table = ours.P[cell][action]
        expected_col = {s % n: p for p, s, _, _ in table}
        assert set(np.unique(our_cols)) == set(expected_col)
        assert set(np.unique(their_cols)) == set(expected_col)
        if right and col < n - 1:  # a right move that can fail
            assert expected_col[col] == pytest.approx(1 / n)  # the failure probability
            for cols in (our_cols, their_cols):
                assert within_binomial(int((cols == col).sum()), samples, 1 / n)
            # two-sample: the difference of the two frequencies
            p = ((our_cols == col).mean() + (their_cols == col).mean()) / 2
            spread = Z * np.sqrt(2 * p * (1 - p) / samples)
            assert abs((our_cols == col).mean() - (their_cols == col).mean()) <= spread
        expected_reward = sum(p * r for p, _, r, _ in table)
        assert len({r for _, _, r, _ in table}) == 1  # the reward is decided before the move
        if not noisy:
            assert (our_rewards == expected_reward).all()
            np.testing.assert_allclose(their_rewards, expected_reward, rtol=0, atol=1e-15)
            assert ours.reward_noise_std[cell, action] == 0
            continue
        assert ours.reward_noise_std[cell, action] == 1.0
        for rewards in (our_rewards, their_rewards):
            assert abs(rewards.mean() - expected_reward) <= Z / np.sqrt(samples)
            # the sample variance of N(0, 1) has standard deviation sqrt(2 / n)
            assert abs(rewards.var(ddof=1) - 1.0) <= Z * np.sqrt(2 / samples)
        assert abs(our_rewards.mean() - their_rewards.mean()) <= Z * np.sqrt(2 / samples)


def test_table_is_bsuite_in_every_cell() -> None:
    """Every (cell, action) at N = 5..12: our table's outcomes are bsuite's possible ones, with
    probability 1 − 1/N and 1/N for a right move that can fail; the expected reward is bsuite's
    noise-free reward (bsuite's `_step` with its noise and failure draws fixed)."""
    for size in range(5, 13):
        ours = DeepSeaEnv(size=size, deterministic=False)
        theirs = bsuite_env(size, seed=0)
        model = TabularModel.from_env(ours)
        for row, col, action in itertools.product(range(size), range(size), range(2)):
            right = action == ours.action_mapping[row, col]
            table = ours.P[row * size + col][action]
            assert sum(p for p, *_ in table) == pytest.approx(1.0)
            cost = 0.01 / size if right else 0.0
            bonus = 1.0 if right and col == size - 1 else 0.0
            assert model.reward[row * size + col, action] == pytest.approx(bonus - cost)
            outcomes = {s % size: p for p, s, _, _ in table}
            if right and col < size - 1:
                assert outcomes == pytest.approx({col + 1: 1 - 1 / size, col: 1 / size})
            else:
                assert outcomes == {min(col + 1, size - 1) if right else max(col - 1, 0): 1.0}
            assert all(t == (row == size - 1) for *_, t in table)
            # bsuite with its noise draw fixed at 0 and its failure draw forced to succeed
            # (rand() > 1/N) or to fail: our outcomes and expected reward, exactly
            for fails in (False, True):
                theirs.reset()
                theirs._row, theirs._column = row, col
                theirs._rng = _Forced(0.0 if fails else 1.0)
                step = theirs.step(action)
                assert step.reward == table[0][2]  # bsuite's reward, bit for bit
                if right and fails:
                    assert theirs._column == col
                assert theirs._column in outcomes


class _Forced:
    """A stand-in for bsuite's RandomState: ``rand()`` returns ``u``, ``randn()`` 0."""

    def __init__(self, u: float) -> None:
        self.u = u

    def rand(self) -> float:
        return self.u

    def randn(self) -> float:
        return 0.0


def _their_episodes(size: int, episodes: int, seed: int) -> tuple[list[list[tuple]], list[int]]:
    """bsuite's env under uniformly random actions: each episode's (row, col, action) steps,
    and bsuite's running ``total_bad_episodes`` after each episode."""
    env = bsuite_env(size, seed)
    rng = np.random.default_rng(seed)
    trajectories, totals = [], []
    for _ in range(episodes):
        step, steps = env.reset(), []
        while not step.last():
            action = int(rng.integers(2))
            steps.append((env._row, env._column, action))
            step = env.step(action)
        trajectories.append(steps)
        totals.append(env.bsuite_info()["total_bad_episodes"])
    return trajectories, totals


def test_bad_actions_count_as_bsuite_counts() -> None:
    """On bsuite's own (stochastic) trajectories, an episode that takes a pair of our
    ``bad_actions`` is exactly one bsuite counts in ``total_bad_episodes`` (a left move on the
    diagonal; a failed right move is none)."""
    for size in (5, 10):
        env = DeepSeaEnv(size=size, deterministic=False)
        trajectories, totals = _their_episodes(size, 2000, seed=size)
        ours = [any(env.bad_actions[r * size + c, a] for r, c, a in t) for t in trajectories]
        np.testing.assert_array_equal(np.cumsum(ours), totals)
        failed = [  # good episodes that left the diagonal by a failed right move
            t for t, bad in zip(trajectories, ours, strict=True)
            if not bad and any(r > c for r, c, _ in t)
        ]
        assert failed  # the case a return-based count would get wrong exists


def test_info_bad_episode_and_its_frequency_equal_bsuite() -> None:
    """Our env's ``info["bad_episode"]`` on the terminating step is the episode's flag from its
    own steps; under uniformly random actions the fraction of bad episodes equals bsuite's
    within a two-sample binomial interval (N = 5, 2,000 episodes each)."""
    size, episodes = 5, 2000
    env = gym.make("adapt/DeepSea-v0", size=size, deterministic=False)
    base = env.unwrapped
    rng = np.random.default_rng(1)
    flags = []
    for episode in range(episodes):
        s, _ = env.reset(seed=episode)
        done, bad = False, False
        while not done:
            a = int(rng.integers(2))
            bad = bad or bool(base.bad_actions[s, a])
            s, _, done, _, info = env.step(a)
            assert info["bad_episode"] == bad
        flags.append(info["bad_episode"])
    _, totals = _their_episodes(size, episodes, seed=2)
    ours, theirs = np.mean(flags), totals[-1] / episodes
    p = (ours + theirs) / 2
    assert abs(ours - theirs) <= Z * np.sqrt(2 * p * (1 - p) / episodes)


def test_table_collector_applies_noise_and_flags() -> None:
    """The table collector (what Counting and ADAPT sample with) against the env: the failure
    frequency at the start, the end cells' noise (mean = the table's, variance 1), no noise
    elsewhere, and per-episode bad flags equal to a recount from its transitions; the
    stepping collector reports the same flags (``info``)."""
    size = 5
    env = gym.make("adapt/DeepSea-v0", size=size, deterministic=False)
    base = env.unwrapped
    uniform = lambda obs: np.full((len(obs), 2), 0.5)  # noqa: E731
    for collector in (TabularVectorCollector(env, seed=3, n_envs=64), RolloutCollector(env, 3)):
        steps = 40_000 if isinstance(collector, TabularVectorCollector) else 10_000
        batch = collector.collect(steps, uniform)
        returns, bad = collector.pop_episodes()
        assert bad is not None and len(bad) == len(returns) > 0
        episode = np.cumsum(batch.episode_start) - 1
        complete = len(returns)
        recount = np.bincount(episode, weights=base.bad_actions[batch.obs, batch.actions]) > 0
        np.testing.assert_array_equal(recount[:complete], bad)
        sums = np.bincount(episode, weights=batch.rewards)[:complete]
        np.testing.assert_allclose(sums, returns, rtol=0, atol=1e-9)
        model = TabularModel.from_env(env)
        noisy = base.reward_noise_std[batch.obs, batch.actions] > 0
        quiet = batch.rewards[~noisy] - model.reward[batch.obs, batch.actions][~noisy]
        np.testing.assert_allclose(quiet, 0.0, rtol=0, atol=1e-15)
        noise = batch.rewards[noisy] - model.reward[batch.obs, batch.actions][noisy]
        assert abs(noise.mean()) <= Z / np.sqrt(noise.size)
        assert abs(noise.var(ddof=1) - 1.0) <= Z * np.sqrt(2 / noise.size)
        right = batch.actions == base.action_mapping.reshape(-1)[batch.obs]
        start = (batch.obs == 0) & right
        failed = int((batch.next_obs[start] % size == 0).sum())
        assert within_binomial(failed, int(start.sum()), 1 / size)


def test_deterministic_collectors_report_no_flags() -> None:
    env = gym.make("adapt/DeepSea-v0", size=5)
    for collector in (TabularVectorCollector(env, seed=0, n_envs=8), RolloutCollector(env, 0)):
        collector.collect(100, lambda obs: np.full((len(obs), 2), 0.5))
        returns, bad = collector.pop_episodes()
        assert returns and bad is None


def test_stochastic_criterion_is_bsuites() -> None:
    """``BsuiteSolved(0.8, min_episode=100)`` stops at the episode bsuite's
    deep_sea_stochastic ``find_solution`` finds, from the flags alone (the returns are noise)."""
    rng = np.random.default_rng(4)
    for first_good in (10, 60, 150, 400):
        flags = np.r_[np.ones(first_good, dtype=bool), rng.random(600) < 0.05]
        returns = rng.standard_normal(len(flags))  # no bad flag can be read from these
        found = solutions(
            bsuite_log(returns, 10, flags, agent="a", seed=0),
            analysis="bsuite.experiments.deep_sea_stochastic.analysis",
        )
        [[episode, solved]] = found[["episode", "solved"]].to_numpy()
        assert solved
        stop = BsuiteSolved(threshold=0.8, min_episode=100, from_returns=False)
        first = next(k for k in range(1, len(flags) + 1) if stop(list(returns[:k]), flags[:k]))
        assert first == episode >= 100
    with pytest.raises(ValueError, match="needs every training episode's bad flag"):
        BsuiteSolved(0.8, 100, from_returns=False)([0.5], None)


def test_episode_tables_carry_the_flags(tmp_path) -> None:
    """``episodes.csv`` has a ``bad`` column where flags are given (none otherwise), and the
    run-length encoded episode table keeps it, bit for bit."""
    returns, flags = [0.5, 0.5, 0.5, -0.1], [True, False, False, True]
    path = write_episodes(returns, tmp_path / "with.csv", flags)
    assert path.read_text() == "episode,return,bad\n1,0.5,1\n2,0.5,0\n3,0.5,0\n4,-0.1,1\n"
    assert write_episodes(returns, tmp_path / "without.csv").read_text().startswith(
        "episode,return\n1,0.5\n"
    )
    with pytest.raises(ValueError, match="3 bad-episode flags for 4 episodes"):
        write_episodes(returns, tmp_path / "x.csv", flags[:3])
    table = pd.DataFrame({"agent": "a", "seed": 0, "size": 5, "episode": [1, 2, 3, 4],
                          "return": returns, "bad": np.array(flags, dtype=np.int64),
                          "wall_seconds": 1.0})
    rows = compact(table)
    assert list(rows["episodes"]) == [1, 2, 1]  # a stretch also ends where the flag changes
    pd.testing.assert_frame_equal(expand(rows), table)


@pytest.mark.slow  # a Hydra composition and a short Counting run (~10 s on a loaded machine)
def test_stochastic_preset_runs_with_flags() -> None:
    """``experiment=bsuite_deep_sea_stochastic`` at a small size bsuite does not score (N = 8,
    seed 0): every training episode's flag reaches the monitor, and the run stops by
    deep_sea_stochastic's criterion. (At N = 6, seed 0, the preset's explorer never solves:
    benchmarks/exploration.md, phase 8.)"""
    from adapt.run.build import build
    from adapt.run.config import check_command

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cfg = check_command(["experiment=bsuite_deep_sea_stochastic", "n=8",
                             "total_timesteps=4000"])
    assert cfg.env.deterministic is False and cfg.eval.stop_when.threshold == 0.8
    run = build(cfg)
    monitor = run.monitor(lambda *_: None)
    run.learn(monitor)
    monitor.close()
    assert monitor.bad_episodes() is not None
    assert len(monitor.bad_episodes()) == len(monitor.episode_returns) >= 100
    assert monitor.should_stop()


class _Flags(TrainingCallback):
    """Each episode's return and bad flag, as the agent reports them."""

    def __init__(self) -> None:
        self.returns: list[float] = []
        self.bad: list[bool] = []

    def on_bad_episodes(self, bad: list[bool]) -> None:
        self.bad.extend(bad)

    def on_episodes(self, step: int, returns: list[float]) -> None:
        self.returns.extend(returns)
        assert len(self.bad) == len(self.returns)  # the flags come just before their returns


def _ppo(env: gym.Env):
    return StableBaselinesAgent("stable_baselines3.PPO", env, seed=0, eval_every=64,
                                n_steps=32, batch_size=32, n_epochs=1)


def _reinforce(env: gym.Env):
    return Reinforce(env, seed=0, eval_every=100)


def _counting_stepping(env: gym.Env):  # n_envs=1: the stepping collector
    features = OneHotFeatures(env.observation_space, env.action_space)
    return Counting(env, features, partial(torch.optim.SGD, lr=0.1), batch_size=50, epochs=1,
                    gamma=1.0, temperature=1.0, seed=0, n_envs=1)


@pytest.mark.parametrize("make", [_ppo, _reinforce, _counting_stepping])
def test_every_agent_family_reports_the_flags(make) -> None:
    """SB3 (``info["bad_episode"]`` through Monitor), REINFORCE and the model-based agents
    stepping the env report a flag for every episode, equal to bsuite's rule recounted from
    the episode's own steps (a wrapper records them)."""
    size = 4
    recorded = _StepRecorder(gym.make("adapt/DeepSea-v0", size=size, deterministic=False))
    flags = _Flags()
    make(recorded).learn(256, callback=flags)
    assert len(flags.bad) == len(flags.returns) > 0
    n = len(flags.bad)
    np.testing.assert_array_equal(flags.bad, recorded.bad[:n])


class _StepRecorder(gym.Wrapper):
    """Each finished episode's bsuite flag, recounted from the steps taken."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.bad: list[bool] = []
        self._bad = False

    def reset(self, **kwargs):
        self._bad = False
        return self.env.reset(**kwargs)

    def step(self, action):
        table = self.env.unwrapped.bad_actions
        self._bad = self._bad or bool(table[self.env.unwrapped.s, int(action)])
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated or truncated:
            self.bad.append(self._bad)
        return obs, reward, terminated, truncated, info


def test_the_thesis_codes_deep_sea_takes_the_key_but_has_no_stochastic_mode() -> None:
    import gymnasium as gym

    env = gym.make("adapt/DeepSeaThesisCode-v0", size=5, deterministic=True).unwrapped
    assert env.reward_noise_std is None and env.bad_actions is None
    with pytest.raises(ValueError, match="no stochastic mode"):
        gym.make("adapt/DeepSeaThesisCode-v0", size=5, deterministic=False)


def test_each_bsuite_experiment_scores_its_own_groups(monkeypatch) -> None:
    """The index names the bsuite experiment of every episode group (``pipeline.bsuite``,
    deep_sea unless a preset says otherwise): the stochastic preset's is deep_sea_stochastic.
    ``python -m pipelines.bsuite`` scores each experiment's groups (and its rlberry tables) with
    that experiment's own analysis into its own folder, and no table twice."""
    from pipelines import bsuite
    from pipelines.index import load_index
    from pipelines.spec import GroupFile

    index = load_index()
    experiments = index["bsuite_experiments"]
    assert sorted(g for groups in experiments.values() for g in groups) == sorted(
        index["episode_groups"])
    stochastic_groups = ["bsuite_deep_sea_stochastic", "bsuite_deep_sea_stochastic_adapt",
                         "bsuite_deep_sea_stochastic_ppo_1000"]
    assert experiments["deep_sea_stochastic"] == stochastic_groups
    group = GroupFile("g", {"sweeps": [""], "episodes": True}, "adapt/DeepSea-v0", 10, "counting")
    assert group.bsuite_experiment == "deep_sea"
    assert GroupFile("g", {"sweeps": [""]}, "adapt/DeepSea-v0", 10, "ppo").bsuite_experiment is None
    calls = {}

    def export(tables, folder, analysis):
        calls[analysis] = (folder, list(tables))
        return {"scores": pd.DataFrame({"agent": ["a"], "score": [1.0]})}

    monkeypatch.setattr(bsuite, "export", export)
    assert bsuite.main([]) == 0
    stochastic = "bsuite.experiments.deep_sea_stochastic.analysis"
    assert set(calls) == {bsuite.DEEP_SEA, stochastic}
    folder, tables = calls[stochastic]
    assert folder == bsuite.RESULTS / "deep_sea_stochastic"
    ours = len(stochastic_groups)
    assert tables[:ours] == [bsuite.EPISODES / f"{group}.csv.gz" for group in stochastic_groups]
    assert all(t.parent == folder for t in tables[ours:])  # its peers' tables, beside its scores
    folder, deep_sea_tables = calls[bsuite.DEEP_SEA]
    assert folder == bsuite.RESULTS
    assert not set(tables) & set(deep_sea_tables)


def test_the_report_has_a_section_per_bsuite_experiment() -> None:
    """By hand: two runs of one agent at N = 10 (solved at 100 and 140) under deep_sea_stochastic
    give its own heading, its analysis and threshold, its figures and tables' folder."""
    from pipelines import beyond

    found = pd.DataFrame({"agent": "counting-bonus-natural", "seed": [0, 1], "size": 10,
                          "episode": [100, 140], "solved": True, "finished": True,
                          "wall_seconds": [2.0, 4.0]})
    scores = pd.DataFrame({"agent": "counting-bonus-natural", "seed": [0, 1], "score": 1.0,
                           "sizes": 1})
    text = beyond.section(found, scores, found.iloc[:0], "deep_sea_stochastic")
    assert text.startswith("## Beyond the thesis: bsuite's deep_sea_stochastic, scored by bsuite")
    assert "`bsuite.experiments.deep_sea_stochastic.analysis.score`" in text
    assert "below 0.8 at an episode >= 100" in text
    assert "Tables: results/bsuite/deep_sea_stochastic/" in text
    assert "figures/bsuite_deep_sea_stochastic_episodes.png" in text
    assert "| 10 | 120 |" in text  # the per-size median of 100 and 140
    assert beyond.section(found, scores, found.iloc[:0]).startswith(beyond.SECTION)
