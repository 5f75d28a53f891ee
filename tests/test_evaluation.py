"""The evaluation protocol (adapt/core/evaluation.py): horizon, seeding, exact vs sampled."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.toy_text.frozen_lake import FrozenLakeEnv

import adapt.core.envs  # noqa: F401  (registers the adapt/ envs)
from adapt.core.algorithms.base import Agent, TrainingCallback
from adapt.core.evaluation import Evaluator, RunMonitor, evaluation_horizon
from adapt.core.tabular import TabularModel, policy_return
from tests.helpers import compose_train

MAX_STEPS = 500  # adapt/conf/train.yaml: eval.max_steps


class TableAgent(Agent):
    """A fixed deterministic policy: ``actions[s]`` in state ``s``."""

    def __init__(self, actions: np.ndarray, n_actions: int) -> None:
        self.actions = np.asarray(actions, dtype=np.int64)
        self.n_actions = n_actions

    def learn(self, total_timesteps: int, callback: TrainingCallback | None = None) -> Agent:
        raise NotImplementedError

    def action_probabilities(self, obs: np.ndarray) -> np.ndarray:
        states = np.asarray(obs, dtype=np.int64).reshape(-1)
        return np.eye(self.n_actions)[self.actions[states]]


class ThermostatAgent(Agent):
    """Temperature Control: heat below ``switch``, cool above it."""

    def __init__(self, switch: float = 22.5) -> None:
        self.switch = switch

    def learn(self, total_timesteps: int, callback: TrainingCallback | None = None) -> Agent:
        raise NotImplementedError

    def action_probabilities(self, obs: np.ndarray) -> np.ndarray:
        heat = np.asarray(obs, dtype=np.float64).reshape(-1) < self.switch
        return np.stack([~heat, heat], axis=1).astype(np.float64)


class StepCounter(gym.Wrapper):
    """Records the seed of every reset and the length of every episode."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.seeds: list[int | None] = []
        self.lengths: list[int] = []

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        self.seeds.append(seed)
        self.lengths.append(0)
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        self.lengths[-1] += 1
        return self.env.step(action)


def greedy_table(model: TabularModel, gamma: float = 0.95) -> np.ndarray:
    """A stationary optimal policy: greedy in the discounted optimal values (shortest paths)."""
    matrix = model.transition_matrix()
    values = np.zeros(model.n_states)
    for _ in range(2000):
        q = model.reward + gamma * (matrix @ values).reshape(model.n_states, model.n_actions)
        values = q.max(axis=1)
    return q.argmax(axis=1)


def frozen_lake(slippery: bool) -> gym.Env:
    return gym.make("FrozenLake-v1", map_name="4x4", is_slippery=slippery)


def deep_sea() -> gym.Env:
    return gym.make("adapt/DeepSea-v0", size=10, randomize_actions=True)


# ---------------------------------------------------------------- horizon

HORIZONS: list[tuple[str, Callable[[], gym.Env], int, int]] = [
    ("FrozenLake-v1: its limit 100", lambda: frozen_lake(True), MAX_STEPS, 100),
    ("FrozenLake-v1 capped by max_steps", lambda: frozen_lake(True), 50, 50),
    ("Deep Sea: no limit", deep_sea, MAX_STEPS, MAX_STEPS),
    ("no spec at all", lambda: FrozenLakeEnv(is_slippery=False), MAX_STEPS, MAX_STEPS),
    ("River Swim: its limit 20", lambda: gym.make("adapt/RiverSwim-v0"), MAX_STEPS, 20),
    ("Taxi-v4: its limit 200", lambda: gym.make("Taxi-v4"), MAX_STEPS, 200),
    ("CliffWalking-v1: no limit", lambda: gym.make("CliffWalking-v1"), MAX_STEPS, MAX_STEPS),
    ("Temperature: its limit 100", lambda: gym.make("adapt/TemperatureControl-v0"), 500, 100),
]


@pytest.mark.parametrize(
    ("make", "max_steps", "expected"),
    [case[1:] for case in HORIZONS],
    ids=[case[0] for case in HORIZONS],
)
def test_horizon_is_the_env_time_limit_capped_at_max_steps(
    make: Callable[[], gym.Env], max_steps: int, expected: int
) -> None:
    env = make()
    assert evaluation_horizon(env, max_steps) == expected
    assert Evaluator(env, episodes=1, max_steps=max_steps, seed=0).horizon == expected


def test_the_configured_cap_is_500_steps() -> None:
    assert compose_train().eval.max_steps == MAX_STEPS


@pytest.mark.parametrize(
    ("env", "max_steps", "length"),
    [
        (FrozenLakeEnv(is_slippery=False), MAX_STEPS, MAX_STEPS),  # no limit: the cap ends it
        (frozen_lake(False), MAX_STEPS, 100),  # the TimeLimit ends it first
        (frozen_lake(False), 30, 30),
    ],
    ids=["no limit", "limit 100", "max_steps 30"],
)
def test_sampled_episodes_last_exactly_the_horizon(
    env: gym.Env, max_steps: int, length: int
) -> None:
    """Always LEFT from the start never terminates, so each episode runs to the horizon."""
    counter = StepCounter(env)
    evaluator = Evaluator(counter, episodes=3, max_steps=max_steps, seed=0)
    assert evaluator.sampled_return(TableAgent(np.zeros(16), 4)) == 0.0
    assert counter.lengths == [length] * 3


# ---------------------------------------------------------------- seeding


def test_episode_i_is_seeded_with_seed_plus_i() -> None:
    counter = StepCounter(gym.make("adapt/TemperatureControl-v0"))
    Evaluator(counter, episodes=4, max_steps=MAX_STEPS, seed=70).sampled_return(ThermostatAgent())
    assert counter.seeds == [70, 71, 72, 73]


def test_sampled_return_is_the_mean_over_the_episodes_of_seeds_seed_plus_i() -> None:
    """Temperature starts are continuous, so every episode's return tells its seed apart."""
    agent = ThermostatAgent()

    def sampled(seed: int, episodes: int) -> float:
        env = gym.make("adapt/TemperatureControl-v0")
        return Evaluator(env, episodes, MAX_STEPS, seed).sampled_return(agent)

    singles = [sampled(seed, 1) for seed in range(100, 110)]
    assert len(set(singles)) > 5  # the episodes differ ...
    assert sampled(100, 10) == pytest.approx(np.mean(singles), abs=1e-12)  # ... and are these
    assert sampled(104, 3) == pytest.approx(np.mean(singles[4:7]), abs=1e-12)
    assert sampled(101, 10) != sampled(100, 10)


def test_same_seed_same_sampled_return_on_a_stochastic_env() -> None:
    model = TabularModel.from_env(frozen_lake(True))
    agent = TableAgent(greedy_table(model), 4)
    first = Evaluator(frozen_lake(True), episodes=30, max_steps=MAX_STEPS, seed=5)
    again = Evaluator(frozen_lake(True), episodes=30, max_steps=MAX_STEPS, seed=5)
    value = first.sampled_return(agent)
    assert 0.0 < value < 1.0  # slippery: some episodes fail, some succeed
    assert again.sampled_return(agent) == value
    assert first.sampled_return(agent) == value  # every call reseeds: evaluations repeat
    others = {
        Evaluator(frozen_lake(True), 30, MAX_STEPS, seed).sampled_return(agent)
        for seed in (35, 65, 95)  # disjoint episode seeds
    }
    assert others - {value}  # the episodes do depend on the seed


# ---------------------------------------------------------------- exact vs sampled


def policies(model: TabularModel, count: int, seed: int) -> list[np.ndarray]:
    """The optimal policy, the constant ones and random deterministic ones."""
    rng = np.random.default_rng(seed)
    constant = [np.full(model.n_states, a) for a in range(model.n_actions)]
    random = [rng.integers(0, model.n_actions, model.n_states) for _ in range(count)]
    return [greedy_table(model), *constant, *random]


@pytest.mark.parametrize(
    ("make", "optimum", "distinct"),
    [(deep_sea, 0.99, 10), (lambda: frozen_lake(False), 1.0, 2)],  # FrozenLake: 0 or 1
    ids=["Deep Sea N=10", "FrozenLake is_slippery=False"],
)
def test_exact_and_sampled_returns_agree_exactly_on_a_deterministic_env(
    make: Callable[[], gym.Env], optimum: float, distinct: int
) -> None:
    env = make()
    evaluator = Evaluator(env, episodes=2, max_steps=MAX_STEPS, seed=0)
    assert evaluator.model is not None
    seen = []
    for actions in policies(evaluator.model, count=20, seed=1):
        metrics = evaluator(TableAgent(actions, evaluator.model.n_actions))
        assert metrics["eval/return"] == pytest.approx(metrics["eval/exact_return"], abs=1e-12)
        seen.append(round(metrics["eval/exact_return"], 9))
    assert seen[0] == pytest.approx(optimum)  # the optimal policy
    assert len(set(seen)) >= distinct  # policies of different returns were compared


@pytest.mark.parametrize(
    ("make", "episodes"),
    [(lambda: gym.make("adapt/RiverSwim-v0"), 3000), (lambda: frozen_lake(True), 2000)],
    ids=["River Swim, horizon 20", "FrozenLake slippery, horizon 100"],
)
def test_exact_and_sampled_returns_agree_statistically_on_a_stochastic_env(
    make: Callable[[], gym.Env], episodes: int
) -> None:
    """Mean of ``episodes`` sampled returns within 4 standard errors of the exact return.

    A horizon mismatch (500 instead of 20 or 100) moves the exact return far outside."""
    model = TabularModel.from_env(make())
    agent = TableAgent(greedy_table(model), model.n_actions)
    seed = 1000
    exact = Evaluator(make(), episodes, MAX_STEPS, seed)(agent)["eval/exact_return"]
    env = make()  # one episode per seed: the per-episode returns, for the standard error
    returns = np.array(
        [Evaluator(env, 1, MAX_STEPS, seed + i).sampled_return(agent) for i in range(episodes)]
    )
    standard_error = returns.std(ddof=1) / np.sqrt(episodes)
    assert standard_error > 0
    assert abs(returns.mean() - exact) < 4 * standard_error
    # the test can tell the horizon: over 500 steps the same policy's return is far off
    assert evaluation_horizon(env, MAX_STEPS) < MAX_STEPS
    longer = policy_return(model, MAX_STEPS, np.eye(model.n_actions)[agent.actions])
    assert abs(returns.mean() - longer) > 4 * standard_error


def test_exact_return_is_that_of_the_greedy_policy() -> None:
    """A stochastic policy is evaluated by its argmax (both for the exact and sampled return)."""

    class Leaning(TableAgent):
        def action_probabilities(self, obs: np.ndarray) -> np.ndarray:
            return 0.1 + 0.6 * super().action_probabilities(obs)  # 0.7 on the table's action

    model = TabularModel.from_env(frozen_lake(False))
    actions = greedy_table(model)
    evaluator = Evaluator(frozen_lake(False), episodes=1, max_steps=MAX_STEPS, seed=0)
    metrics = evaluator(Leaning(actions, 4))
    assert metrics == {"eval/return": 1.0, "eval/exact_return": pytest.approx(1.0)}


def test_non_tabular_envs_get_only_the_sampled_return() -> None:
    evaluator = Evaluator(gym.make("adapt/TemperatureControl-v0"), 5, MAX_STEPS, seed=0)
    assert evaluator.model is None
    assert set(evaluator(ThermostatAgent())) == {"eval/return"}
    assert evaluator(ThermostatAgent(), sampled=False) == {}


# ---------------------------------------------------------------- the optimum


@pytest.mark.parametrize(
    ("make", "optimum", "tolerance"),
    [
        (deep_sea, 0.99, 1e-12),  # right at every step: 1 − move_cost
        (lambda: gym.make("CliffWalking-v1"), -13.0, 1e-12),  # 13 steps along the cliff
        (lambda: frozen_lake(True), 0.7442, 1e-4),  # DP within FrozenLake's 100 steps
        (lambda: frozen_lake(False), 1.0, 1e-12),
        (lambda: gym.make("adapt/TemperatureControl-v0"), -12.6, 1e-12),  # env's exact integral
    ],
    ids=["Deep Sea N=10", "CliffWalking", "FrozenLake", "FrozenLake deterministic", "Temperature"],
)
def test_optimal_return(make: Callable[[], gym.Env], optimum: float, tolerance: float) -> None:
    evaluator = Evaluator(make(), episodes=1, max_steps=MAX_STEPS, seed=0)
    assert evaluator.optimal_return == pytest.approx(optimum, abs=tolerance)


def test_optimal_return_is_over_the_evaluation_horizon() -> None:
    """Deep Sea N=10 needs 10 steps for its bonus: with a 9-step cap the optimum is 0."""
    assert Evaluator(deep_sea(), 1, 9, seed=0).optimal_return == pytest.approx(0.0, abs=1e-12)
    assert Evaluator(deep_sea(), 1, 10, seed=0).optimal_return == pytest.approx(0.99)


def test_no_policy_beats_the_optimal_return() -> None:
    env = deep_sea()
    evaluator = Evaluator(env, episodes=1, max_steps=MAX_STEPS, seed=0)
    for actions in policies(evaluator.model, count=50, seed=2):
        exact = evaluator(TableAgent(actions, 2), sampled=False)["eval/exact_return"]
        assert exact <= evaluator.optimal_return + 1e-12


# ---------------------------------------------------------------- RunMonitor


def test_run_monitor_exploitation_only_samples_every_every_epochs_and_at_the_end() -> None:
    logged: list[tuple[str, float, int]] = []
    evaluator = Evaluator(frozen_lake(False), 1, MAX_STEPS, seed=0)
    agent = TableAgent(greedy_table(evaluator.model), 4)
    monitor = RunMonitor(
        evaluator, lambda *row: logged.append(row), per_epoch=True, every_epochs=4, progress=False
    ).watch(agent)
    for epoch in range(1, 11):
        monitor.on_checkpoint(epoch, final=epoch == 10)
    monitor.close()
    steps = {key: [s for k, _, s in logged if k == key] for key, _, _ in logged}
    assert steps["eval/exact_return"] == list(range(1, 11))
    assert steps["eval/return"] == [4, 8, 10]
    assert [row["step"] for row in monitor.history] == list(range(1, 11))


# ---------------------------------------------------------------- a greedy table is evaluated once


class CountingAgent(TableAgent):
    """A :class:`TableAgent` whose table can change, counting its ``predict`` calls."""

    def __init__(self, actions: np.ndarray, n_actions: int) -> None:
        super().__init__(actions, n_actions)
        self.calls = 0

    def action_probabilities(self, obs: np.ndarray) -> np.ndarray:
        self.calls += 1
        return super().action_probabilities(obs)


@pytest.mark.parametrize(
    "make", [lambda: frozen_lake(True), deep_sea], ids=["FrozenLake", "Deep Sea"]
)
def test_an_evaluation_equals_the_per_step_predict_path_and_is_not_repeated(make) -> None:
    """Both metrics are functions of the greedy table (the episodes' seeds are fixed): they
    equal the episodes stepped with ``agent.predict`` and the exact return of the table, and a
    table seen before is not evaluated again (no env step), a new one is."""
    env = StepCounter(make())
    evaluator = Evaluator(env, episodes=5, max_steps=MAX_STEPS, seed=7)
    n_states, n_actions = evaluator.model.n_states, evaluator.model.n_actions
    rng = np.random.default_rng(0)
    tables = [rng.integers(n_actions, size=n_states) for _ in range(3)]
    for table in tables:
        agent = CountingAgent(table, n_actions)
        reference = {
            "eval/return": Evaluator(make(), 5, MAX_STEPS, seed=7).sampled_return(agent),
            "eval/exact_return": policy_return(
                evaluator.model, evaluator.horizon, np.eye(n_actions)[table]
            ),
        }
        steps = sum(env.lengths)
        assert evaluator(agent) == reference
        assert sum(env.lengths) > steps
        steps, agent.calls = sum(env.lengths), 0
        assert evaluator(agent) == reference  # the same table again: no episode is run
        exact = {"eval/exact_return": reference["eval/exact_return"]}
        assert evaluator(agent, sampled=False) == exact
        assert sum(env.lengths) == steps and agent.calls == 2  # the greedy table, once a call


def _induction_without_early_exit(model: TabularModel, horizon: int, policy) -> np.ndarray:
    """V_h = R_π + P_π V_{h-1}, ``horizon`` times, written out with dense arrays."""
    p = model.transition_matrix().toarray().reshape(model.n_states, model.n_actions, -1)
    values = np.zeros(model.n_states)
    for _ in range(horizon):
        q = model.reward + p @ values
        values = q.max(axis=1) if policy is None else (policy * q).sum(axis=1)
    return values


@pytest.mark.parametrize(
    "make",
    [
        lambda: gym.make("adapt/DeepSea-v0", size=6, randomize_actions=True, mapping_seed=42),
        lambda: gym.make("FrozenLake-v1"),  # cycles: the values never stop changing
        lambda: gym.make("adapt/RiverSwim-v0"),
    ],
)
def test_finite_horizon_values_stop_early_at_exactly_the_full_inductions_values(make) -> None:
    from adapt.core.tabular import finite_horizon_values

    model = TabularModel.from_env(make())
    rng = np.random.default_rng(0)
    stochastic = rng.dirichlet(np.ones(model.n_actions), size=model.n_states)
    for policy in (
        None,
        stochastic,
        np.eye(model.n_actions)[rng.integers(model.n_actions, size=model.n_states)],
    ):
        for horizon in (1, 3, MAX_STEPS):
            expected = _induction_without_early_exit(model, horizon, policy)
            np.testing.assert_allclose(
                finite_horizon_values(model, horizon, policy), expected, rtol=1e-12, atol=1e-12
            )
