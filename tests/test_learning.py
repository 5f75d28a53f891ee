"""Learning happened: final returns against the known optimum, through the same CLI configs.

"Near-optimal" is the project's rule (pipelines.stats.near_optimal_threshold): within 10% of
|optimum| of the optimum. Budgets and thresholds were measured before they were written down;
each test's docstring gives the measurement (seeds, returns) it rests on.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import pytest
import torch
from hydra.utils import instantiate
from omegaconf import DictConfig

from adapt.core.algorithms import fits as ridge_fits
from adapt.core.algorithms.adapt import ADAPT
from adapt.core.algorithms.base import Agent
from adapt.core.algorithms.fits import DenseRidgeFit
from adapt.core.data import TransitionBuffer, Transitions
from adapt.core.features import onehot
from adapt.core.tabular import TabularModel, TransitionCounts, optimal_return, policy_return
from adapt.run import cli as train
from adapt.run.build import build
from pipelines.stats import near_optimal_threshold
from tests.helpers import compose_train

DEEPSEA_N5 = [
    "env=deepsea",
    "n=5",
    "total_timesteps=30000",
    "algorithm.batch_size=2000",
    "algorithm.epochs=62",
    "optimizer.lr=0.01",
    "experiment_name=learning",
]


def test_adapt_consistent_learns_deep_sea() -> None:
    final = train.run(compose_train(*DEEPSEA_N5, "algorithm=adapt"))
    assert final["eval/exact_return"] >= 0.98  # optimum 0.99


def test_counting_learns_deep_sea() -> None:
    final = train.run(compose_train(*DEEPSEA_N5, "algorithm=counting"))
    assert final["eval/exact_return"] >= 0.98


FROZENLAKE_OPTIMUM = 0.7442  # slippery 4x4, DP within its 100 steps (tests/test_evaluation.py)


def test_counting_on_the_true_model_reaches_the_frozenlake_optimum() -> None:
    """Exploitation-only with the perfect model, Appendix A.1 (Adam, lr 0.01, 1000 epochs)."""
    cfg = compose_train(
        "env=frozenlake",
        "algorithm=counting",
        "algorithm.offline=true",
        "algorithm.perfect_model=true",
        "algorithm.epochs=1000",
        "optimizer.lr=0.01",
        "eval.every_epochs=1000",
        "experiment_name=learning",
    )
    final = train.run(cfg)
    assert final["eval/exact_return"] >= 0.98 * FROZENLAKE_OPTIMUM


# ---------------------------------------------------------------- FrozenLake, exploitation-only

#: the largest dataset of the thesis' Fig. 4.3 (800 to 10,000 steps), Adam lr 0.01 (A.2) and
#: the 1,000 epochs of Fig. 4.1
FROZENLAKE_OFFLINE = [
    "env=frozenlake",
    "algorithm=adapt",
    "algorithm.offline=true",
    "total_timesteps=10000",
    "algorithm.epochs=1000",
    "optimizer.lr=0.01",
]
FROZENLAKE_SEEDS = range(5)


def build_agent(cfg: DictConfig) -> ADAPT:
    """The agent :func:`adapt.run.cli.run` builds from ``cfg`` (:func:`adapt.run.build.build`)."""
    return build(cfg).agent


def evaluate(cfg: DictConfig, agent: Agent) -> dict[str, float]:
    """The final evaluation of :func:`adapt.run.cli.run` (same env, episodes and seeds)."""
    return build(cfg).evaluator(agent)


def discounted_optimum(model: TabularModel, gamma: float) -> tuple[float, np.ndarray]:
    """Optimal discounted value from the initial states, and its greedy actions."""
    matrix, values = model.transition_matrix(), np.zeros(model.n_states)
    for _ in range(5000):
        q = model.reward + gamma * (matrix @ values).reshape(model.n_states, model.n_actions)
        values = q.max(axis=1)
    return float(model.initial @ values), q.argmax(axis=1)


@dataclass(frozen=True)
class OfflineRun:
    objective: float  # J of the final policy: its discounted return in the fitted model
    model_optimum: float  # the fitted model's optimal discounted return (value iteration)
    greedy_return: float  # the true return (100 steps) of ADAPT's greedy policy
    model_greedy_return: float  # the true return of the fitted model's optimal policy


@functools.cache
def frozenlake_offline(seed: int) -> OfflineRun:
    cfg = compose_train(*FROZENLAKE_OFFLINE, f"seed={seed}")
    agent = build_agent(cfg)
    agent.learn(cfg.total_timesteps)
    true_model = TabularModel.from_env(agent.env)
    fitted = TabularModel.from_counts(agent.dataset.counts(), ridge=cfg.algorithm.ridge)
    model_optimum, model_greedy = discounted_optimum(fitted, cfg.algorithm.gamma)
    with torch.no_grad():
        objective = float(agent.fit(agent.dataset)(agent.policy))
    greedy = agent.action_probabilities(np.arange(true_model.n_states)).argmax(axis=1)
    eye = np.eye(true_model.n_actions)
    return OfflineRun(
        objective,
        model_optimum,
        policy_return(true_model, 100, eye[greedy]),
        policy_return(true_model, 100, eye[model_greedy]),
    )


def test_frozenlake_optimum() -> None:
    cfg = compose_train("env=frozenlake")
    model = TabularModel.from_env(instantiate(cfg.env))
    assert optimal_return(model, 100) == pytest.approx(FROZENLAKE_OPTIMUM, abs=1e-4)


@pytest.mark.parametrize("seed", FROZENLAKE_SEEDS)
def test_adapt_exploitation_only_solves_its_fitted_frozenlake_model(seed: int) -> None:
    """On a fixed 10,000-step dataset of the uniform policy, ADAPT's J reaches the fitted
    model's optimum and its greedy policy is as good, in the real env, as the fitted model's
    optimal policy (both near-optimal by the 10% rule).

    Measured (seeds 0-9): J ≥ 0.984 × the model's optimum, greedy return ≥ 0.98 × that of the
    model's optimal policy, on every seed.
    """
    run = frozenlake_offline(seed)
    assert run.objective <= run.model_optimum + 1e-9  # J is a return in the fitted model
    assert run.objective >= near_optimal_threshold(run.model_optimum)
    assert run.greedy_return >= near_optimal_threshold(run.model_greedy_return)


@pytest.mark.parametrize("seed", FROZENLAKE_SEEDS)
def test_adapt_exploitation_only_on_frozenlake_gets_60_percent_of_the_optimum(seed: int) -> None:
    """NOT near-optimal on every dataset: the data limit it, not the optimisation (above).

    The uniform policy's return is ≈ 0.014, the optimum 0.7442. Measured with this budget:
    greedy returns 0.486-0.7402 (≥ 0.65 × the optimum) over seeds 0-19, twice (before and
    after batches started fresh episodes); near-optimal (≥ 0.6698) on 11/20 and 16/20 seeds
    (at 200 epochs, the thesis' "near-optimal within 200 iterations" of §4.1.2: 11/20, 13/20).
    The fitted model's own optimal policy scores within 2% of ADAPT's greedy policy (seeds
    0-9): from 10,000 uniform steps the estimated model's optimum is not always the true one.
    """
    assert frozenlake_offline(seed).greedy_return >= 0.6 * FROZENLAKE_OPTIMUM


# ---------------------------------------------------------------- Temperature Control, RFF

TEMPERATURE_OPTIMUM = -12.6  # exact (TemperatureControlEnv.optimal_return)
TEMPERATURE_INITIAL = -55.0  # the initial policy (greedy: always cool), seeds 0-19: −55.0
TEMPERATURE_SEEDS = range(5)


def test_adapt_rff_on_temperature_control_halves_the_gap_and_is_often_near_optimal() -> None:
    """Exploitation-only ADAPT, Gaussian cos-sin RFF (A.8: 10,000 steps, 100 epochs, lr 0.01;
    30 features, bandwidth 2.0), 200 evaluation episodes per seed.

    NOT near-optimal on every seed: measured over seeds 0-19, 11/20 end near-optimal
    (≥ −13.86, the optimum being −12.6); the others end around −24 or, on 4 seeds, at −39 to
    −55 (the initial policy scores −49 to −60, −55.0 on average). The mean over seeds 0-19 is
    −20.5; no block of five seeds has a mean below −22.6 or fewer than 2 near-optimal seeds.
    (More epochs make it worse: 6/10 near-optimal at 100 epochs, 3/10 at 300, as the thesis'
    Fig. 4.36 hints.)
    """
    finals = []
    for seed in TEMPERATURE_SEEDS:
        cfg = compose_train(
            "env=temperature",
            "features=rff",
            "algorithm=adapt",
            "algorithm.offline=true",
            "total_timesteps=10000",
            "algorithm.epochs=100",
            "optimizer.lr=0.01",
            "eval.episodes=200",
            f"seed={seed}",
        )
        agent = build_agent(cfg).learn(cfg.total_timesteps)
        finals.append(evaluate(cfg, agent)["eval/return"])
    halfway = TEMPERATURE_INITIAL + 0.5 * (TEMPERATURE_OPTIMUM - TEMPERATURE_INITIAL)  # −33.8
    assert np.mean(finals) >= halfway, finals
    near_optimal = [r >= near_optimal_threshold(TEMPERATURE_OPTIMUM) for r in finals]
    assert sum(near_optimal) >= 2, finals


# ---------------------------------------------------------------- algorithm.buffer_size


def count_table(counts: TransitionCounts) -> dict:
    """Counts as comparable values, whatever the order of their arrays."""
    triples = zip(
        counts.sa.tolist(), counts.next_state.tolist(), counts.count.tolist(), strict=True
    )
    return {
        "transitions": {(sa, s): n for sa, s, n in triples if n},
        "n_sa": counts.n_sa.tolist(),
        "reward_sum": np.round(counts.reward_sum, 9).tolist(),
        "start_counts": counts.start_counts.tolist(),
    }


def concat(batches: list[Transitions]) -> Transitions:
    return functools.reduce(Transitions.concat, batches)


@pytest.mark.parametrize("buffer_size", [1000, None])
def test_adapt_buffer_size_fits_the_most_recent_transitions_and_learns(
    buffer_size: int | None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Deterministic FrozenLake, 10 batches of 500 steps, 50 epochs each; with
    ``algorithm.buffer_size=1000`` every fit counts exactly the last 1,000 transitions.

    Measured: exact return 1.0 (the optimum) on seeds 0-9 with the buffer.
    """
    batches: list[Transitions] = []
    fits: list[tuple[int, TransitionCounts]] = []
    add, fit = onehot.TabularDataset.add, ridge_fits.TabularRidgeFit.__init__

    def recording_add(self, batch: Transitions) -> None:
        batches.append(batch)
        add(self, batch)

    def recording_fit(self, counts: TransitionCounts, *args, **kwargs) -> None:
        fits.append((len(batches), counts))
        fit(self, counts, *args, **kwargs)

    monkeypatch.setattr(onehot.TabularDataset, "add", recording_add)
    monkeypatch.setattr(ridge_fits.TabularRidgeFit, "__init__", recording_fit)
    size = "null" if buffer_size is None else buffer_size
    cfg = compose_train(
        "env=frozenlake",
        "env.is_slippery=false",
        "algorithm=adapt",
        "algorithm.batch_size=500",
        "algorithm.epochs=50",
        f"algorithm.buffer_size={size}",
        "total_timesteps=5000",
        "experiment_name=learning",
    )
    final = train.run(cfg)

    env = instantiate(cfg.env)
    features = onehot.OneHotFeatures(env.observation_space, env.action_space)
    assert [n for n, _ in fits] == list(range(1, 11))  # one fit after every batch
    for n_batches, counts in fits:
        window = concat(batches[:n_batches]).tail(buffer_size)
        assert counts.n_sa.sum() == len(window) == min(500 * n_batches, buffer_size or 5000)
        assert count_table(counts) == count_table(features.counts(window))
    everything = count_table(features.counts(concat(batches)))
    assert (count_table(fits[-1][1]) == everything) == (buffer_size is None)
    assert final["eval/exact_return"] >= near_optimal_threshold(1.0)  # optimum 1.0


def test_adapt_buffer_size_bounds_the_rff_fit(monkeypatch: pytest.MonkeyPatch) -> None:
    """The K×K fit (RFF, Temperature Control) sees only the last ``buffer_size`` transitions."""
    batches: list[Transitions] = []
    fits: list[tuple[int, Transitions]] = []
    add, fit = TransitionBuffer.add, DenseRidgeFit.__init__

    def recording_add(self, batch: Transitions) -> None:
        batches.append(batch)
        add(self, batch)

    def recording_fit(self, features, data: Transitions, *args, **kwargs) -> None:
        fits.append((len(batches), data))
        fit(self, features, data, *args, **kwargs)

    monkeypatch.setattr(TransitionBuffer, "add", recording_add)
    monkeypatch.setattr(DenseRidgeFit, "__init__", recording_fit)
    cfg = compose_train(
        "env=temperature",
        "features=rff",
        "algorithm=adapt",
        "algorithm.batch_size=500",
        "algorithm.epochs=2",
        "algorithm.buffer_size=800",
        "total_timesteps=2000",
        "eval.episodes=1",
        "experiment_name=learning",
    )
    train.run(cfg)
    assert [n for n, _ in fits] == [1, 2, 3, 4]
    for n_batches, data in fits:
        window = concat(batches[:n_batches]).tail(800)
        assert len(data) == min(500 * n_batches, 800)
        for field in ("obs", "actions", "rewards", "next_obs", "terminated", "episode_start"):
            np.testing.assert_array_equal(getattr(data, field), getattr(window, field))
