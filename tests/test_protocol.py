"""The ``protocol`` config group: the thesis code's algorithms against literal re-computations.

Each ``thesis_code`` objective is compared with the formula the published code evaluates
("Code/Counting/Counting Algorithm.ipynb", "Code/ADAPT/ADAPT Tabular.py"), re-derived here in
dense numpy from the raw batches, on the same data and policy.
"""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from adapt.core.data import TransitionBuffer, Transitions
from adapt.run import cli as train
from adapt.run.build import build
from tests.helpers import compose_train

GAMMA = 0.99


def _agent(*overrides: str):
    cfg = compose_train("env=deepsea", "n=5", "seed=3", *overrides)
    return cfg, build(cfg).agent


def _record_batches(agent, sizes: list[int]) -> list[Transitions]:
    """Collect batches through the agent (as ``learn`` does) and keep the raw ones."""
    batches: list[Transitions] = []
    collect = agent.collector.collect

    def recording(n_steps, probabilities):
        batch = collect(n_steps, probabilities)
        batches.append(batch)
        return batch

    agent.collector.collect = recording
    for size in sizes:
        agent._collect(size)
    return batches


def _random_policy(agent, seed: int = 0) -> np.ndarray:
    theta = np.random.default_rng(seed).normal(size=agent.policy.theta.shape)
    with torch.no_grad():
        agent.policy.theta.copy_(torch.as_tensor(theta))
    return agent.action_probabilities(np.arange(agent.features.n_states))


def _code_counting_objective(batches: list[Transitions], pi: np.ndarray, n_states: int) -> float:
    """The notebook's J: counts start at 1 per batch and are summed; no terminal flag."""
    n_actions = pi.shape[1]
    counts = np.zeros((n_states, n_actions, n_states))
    reward_total = np.zeros((n_states, n_actions))
    reward_count = np.zeros((n_states, n_actions))
    starts = np.zeros(n_states)
    for batch in batches:
        counts += 1.0
        np.add.at(counts, (batch.obs, batch.actions, batch.next_obs), 1.0)
        np.add.at(reward_total, (batch.obs, batch.actions), batch.rewards)
        np.add.at(reward_count, (batch.obs, batch.actions), 1.0)
        np.add.at(starts, batch.start_obs, 1.0)
    p = counts / counts.sum(axis=-1, keepdims=True)
    r = reward_total / np.where(reward_count != 0, reward_count, 1.0)
    v = starts / starts.sum()
    p_pi = np.einsum("sa,sak->sk", pi, p)
    r_pi = (pi * r).sum(axis=1)
    return float(v @ np.linalg.solve(np.eye(n_states) - GAMMA * p_pi, r_pi))


def _code_window(batches: list[Transitions], max_size: int) -> tuple[list, list]:
    """The code's ``VectorizedAccumulatedData``: deques of ``maxlen`` trimmed by the excess."""
    steps: deque = deque(maxlen=max_size)
    initial: deque = deque(maxlen=max_size)
    total = 0
    for batch in batches:
        initial.extend(batch.start_obs.tolist())
        steps.extend(zip(batch.obs, batch.actions, batch.rewards, batch.next_obs, strict=True))
        total += len(batch)
        if total > max_size:
            for _ in range(total - max_size):
                steps.popleft()
            total = max_size
    return list(steps), list(initial)


def _code_adapt_objective(steps: list, initial: list, pi: np.ndarray, ridge: float) -> float:
    """The code's ``tabular_feature_map``: J = (C⁻¹E)ᵀ(I − γC⁻¹D)⁻¹W, Y unmasked at the end."""
    n_states, n_actions = pi.shape
    dim = n_states * n_actions
    obs, actions, rewards, next_obs = (np.array(column) for column in zip(*steps, strict=True))
    x = np.zeros((len(obs), dim))
    x[np.arange(len(obs)), obs * n_actions + actions] = 1.0
    y = np.zeros((len(obs), dim))
    y[np.arange(len(obs))[:, None], next_obs[:, None] * n_actions + np.arange(n_actions)] = pi[
        next_obs
    ]
    w = np.zeros(dim)
    np.add.at(
        w,
        (np.array(initial)[:, None] * n_actions + np.arange(n_actions)).ravel(),
        pi[np.array(initial)].ravel(),
    )
    w /= len(initial)
    c = x.T @ x + ridge * np.eye(dim)
    a = np.linalg.solve(c, x.T @ rewards)
    m = np.linalg.solve(c, x.T @ y)
    return float(a @ np.linalg.solve(np.eye(dim) - GAMMA * m, w))


def test_thesis_code_protocol_composes_the_codes_settings() -> None:
    cfg = compose_train("env=deepsea", "n=9", "protocol=thesis_code", "algorithm=counting")
    assert cfg.env.id == "adapt/DeepSeaThesisCode-v0" and cfg.env.randomize_actions is False
    assert cfg.total_timesteps == 10_000 * 8  # 10,000 episodes of N - 1 steps
    assert (cfg.algorithm.pseudo_count, cfg.algorithm.pseudo_count_per_batch) == (1.0, True)
    assert cfg.algorithm.max_episode_steps == 200 and cfg.algorithm.absorbing_terminal is False
    adapt = compose_train("env=deepsea", "n=9", "protocol=thesis_code", "algorithm=adapt")
    assert adapt.algorithm.objective == "printed"
    assert (adapt.algorithm.buffer_size, adapt.algorithm.buffer_trim_excess) == (10_000, True)
    text = compose_train("env=deepsea", "n=9", "algorithm=counting")
    assert text.protocol.name == "text" and text.env.id == "adapt/DeepSea-v0"
    assert text.total_timesteps == 10_000 * 9 and text.algorithm.pseudo_count == 0.0
    # the baselines are untouched by the protocol, but run on its env
    ppo = compose_train("env=deepsea", "n=9", "protocol=thesis_code", "algorithm=ppo")
    assert ppo.env.id == "adapt/DeepSeaThesisCode-v0" and "max_episode_steps" not in ppo.algorithm


def test_thesis_code_counting_is_the_notebooks_objective() -> None:
    _, agent = _agent("protocol=thesis_code", "algorithm=counting")
    batches = _record_batches(agent, [37, 50, 23, 80])
    assert agent.effective_pseudo_count() == 4.0
    pi = _random_policy(agent)
    value = agent.fit(agent.dataset)(agent.policy).item()
    expected = _code_counting_objective(batches, pi, agent.features.n_states)
    assert value == pytest.approx(expected, rel=1e-9, abs=1e-12)
    # the text protocol's Counting (no pseudo-counts, absorbing terminal) is another number
    _, plain = _agent("algorithm=counting")
    _record_batches(plain, [37, 50, 23, 80])
    _random_policy(plain)
    assert abs(plain.fit(plain.dataset)(plain.policy).item() - expected) > 1e-6


@pytest.mark.parametrize("dense", [False, True])
def test_thesis_code_adapt_is_the_codes_objective(dense: bool) -> None:
    sizes, max_size = [37, 50, 23, 80, 40], 100
    _, agent = _agent(
        "protocol=thesis_code",
        "algorithm=adapt",
        f"algorithm.buffer_size={max_size}",
        f"features.dense={str(dense).lower()}",
    )
    batches = _record_batches(agent, sizes)
    steps, initial = _code_window(batches, max_size)
    assert len(agent.dataset.window) == len(steps)
    pi = _random_policy(agent, seed=1)
    value = agent.fit(agent.dataset)(agent.policy).item()
    expected = _code_adapt_objective(steps, initial, pi, ridge=agent.ridge)
    assert value == pytest.approx(expected, rel=1e-8, abs=1e-12)


def test_trimmed_buffer_keeps_what_the_codes_deque_keeps() -> None:
    def batch(start: int, size: int) -> Transitions:
        index = np.arange(start, start + size)
        flags = np.zeros(size, dtype=bool)
        return Transitions(index, index, index.astype(float), index, flags, flags)

    buffer, window, start = TransitionBuffer(10_000, trim_excess=True), [], 0
    for _ in range(6):
        buffer.add(batch(start, 4000))
        start += 4000
        window.append(len(buffer))
        assert buffer.transitions().obs[-1] == start - 1  # the most recent are kept
    assert window == [4000, 8000, 8000, 6000, 6000, 6000]
    plain = TransitionBuffer(10_000)
    for i in range(3):
        plain.add(batch(4000 * i, 4000))
    assert len(plain) == 10_000
    too_big = TransitionBuffer(100, trim_excess=True)
    too_big.add(batch(0, 120))  # the code keeps 80 of a first batch larger than maxlen
    assert len(too_big) == 80
    with pytest.raises(ValueError, match="empty deque"):
        too_big.add(batch(120, 120))


def test_thesis_code_run_is_tagged_and_named(tracking_uri: str) -> None:
    from mlflow.tracking import MlflowClient

    cfg = compose_train(
        "env=deepsea",
        "n=5",
        "protocol=thesis_code",
        "algorithm=counting",
        "total_timesteps=2000",
        "algorithm.batch_size=500",
        "algorithm.epochs=5",
        "experiment_name=protocol-tags",
    )
    final = train.run(cfg)
    assert set(final) >= {"eval/exact_return", "eval/return"}
    client = MlflowClient(tracking_uri)
    experiment = client.get_experiment_by_name("protocol-tags")
    (run,) = client.search_runs([experiment.experiment_id])
    assert run.data.tags["protocol"] == "thesis_code"
    assert run.info.run_name.endswith("-n5/thesis_code/seed0")
    assert run.data.params["protocol.name"] == "thesis_code"
    assert run.data.metrics["eval/optimal_return"] == pytest.approx(1 - 4 * 0.01 / 5)
    assert OmegaConf.select(cfg, "env.id") == "adapt/DeepSeaThesisCode-v0"
