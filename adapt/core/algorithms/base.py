"""The interface every agent shares (stable-baselines3 style) and the model-based PG loop."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from adapt.core.checks import Annotated, integer, number
from adapt.core.data import make_collector
from adapt.core.exploration import Exploration, NoExploration
from adapt.core.features.base import Features
from adapt.core.objectives import TabularReturn
from adapt.core.policies import SoftmaxPolicy

Tensor = torch.Tensor
Objective = Callable[[SoftmaxPolicy], Tensor]


class NumericalError(RuntimeError):
    """A singular system or a non-finite objective/gradient during training."""


class TrainingCallback:
    """Hooks an agent calls while learning; the default does nothing.

    ``step`` is the x-axis of the curves: env steps online, epochs in exploitation-only mode.
    """

    def on_objective(self, value: float) -> None: ...

    def on_episodes(self, step: int, returns: list[float]) -> None: ...

    def on_bad_episodes(self, bad: list[bool]) -> None:
        """The bad-episode flags of the episodes the next ``on_episodes`` reports, called just
        before it where the env tells them (``info["bad_episode"]``: bsuite's stochastic Deep
        Sea, whose returns cannot tell)."""

    def on_checkpoint(self, step: int, final: bool = False) -> None: ...

    def on_progress(self, done: int, total: int) -> None: ...

    def should_stop(self) -> bool:
        """True ends ``learn`` at the next batch/rollout boundary (default: never)."""
        return False


class Agent(ABC):
    """What every agent is, packaged or a user's own (``_target_: mypkg.MyAgent``): SB3's
    ``learn(total_timesteps)`` and ``predict(observation, deterministic=...)``, so SB3 tools
    such as ``evaluate_policy`` accept our agents too.

    A subclass implements :meth:`learn` and either :meth:`predict` or
    :meth:`action_probabilities` (π(·|x), from which :meth:`predict` acts). Its constructor
    takes its config's keys and, of what the run builds, those it names: ``env`` (the training
    env), ``features``, ``optimizer`` (a partial ``torch.optim`` class) and ``seed``.
    ``learn`` calls the :class:`TrainingCallback` it is given, if it takes one:
    ``on_episodes`` with the returns of finished training episodes (and, before it,
    ``on_bad_episodes`` with their flags where the env reports them), ``on_checkpoint(step)``
    where the run evaluates the greedy policy (without any, the run evaluates once, after
    ``learn``), ``should_stop()`` between batches.
    """

    #: curves are per epoch (exploitation-only) instead of per env step
    per_epoch: bool = False

    @abstractmethod
    def learn(self, total_timesteps: int, callback: TrainingCallback | None = None) -> Agent: ...

    def action_probabilities(self, obs: np.ndarray) -> np.ndarray:
        """π(·|x) for a batch of observations, as a numpy array (m, |A|)."""
        raise NotImplementedError(
            f"{type(self).__name__} implements neither predict nor action_probabilities "
            "(adapt.core.algorithms.base.Agent)"
        )

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, None]:
        """Actions for a batch of observations (the greedy ones if ``deterministic``), SB3's
        signature; from :meth:`action_probabilities`."""
        probs = self.action_probabilities(np.asarray(observation))
        if deterministic:
            return probs.argmax(axis=1), None
        cumulative = probs.cumsum(axis=1)
        draws = np.random.random((len(probs), 1)) * cumulative[:, -1:]
        return (draws > cumulative).sum(axis=1).clip(max=probs.shape[1] - 1), None


def ascend(optimizer: torch.optim.Optimizer, objective: Callable[[], Tensor], params) -> float:
    """One gradient-ascent step on J; raises :class:`NumericalError` on a non-finite J or ∇J."""
    optimizer.zero_grad()
    try:
        value = objective()
    except torch.linalg.LinAlgError as error:
        raise NumericalError(f"singular linear system in the objective: {error}") from error
    if not torch.isfinite(value):
        raise NumericalError(f"objective is {value.item()}")
    (-value).backward()
    for p in params:
        if p.grad is not None and not torch.isfinite(p.grad).all():
            raise NumericalError("gradient of the objective is not finite")
    optimizer.step()
    return float(value.item())


def natural_ascend(policy: SoftmaxPolicy, objective: TabularReturn, step: float) -> float:
    """One natural policy gradient step on a tabular J: the logits θ/τ move by η·A_π̂(s, a).

    For a tabular softmax policy the natural gradient F⁻¹∇J is A_π/(1 − γ) in the logits
    (Kakade 2001; Agarwal et al. 2021, the NPG update θ ← θ + η/(1 − γ)·A), the same step at
    every state however rarely π reaches it; ∇J itself carries the occupancy d_π(s)
    (:func:`adapt.core.objectives.tabular_advantages`). 1/(1 − γ) is folded into η. Returns J
    before the step; raises :class:`NumericalError` on a non-finite J or A.
    """
    with torch.no_grad():
        try:
            value = objective(policy)
            advantages = objective.advantages(policy)
        except torch.linalg.LinAlgError as error:
            raise NumericalError(f"singular linear system in the objective: {error}") from error
        if not torch.isfinite(value) or not torch.isfinite(advantages).all():
            raise NumericalError(f"objective {value.item()} or its advantages are not finite")
        policy.theta += step * policy.temperature * advantages.reshape(-1)
    return float(value.item())


class ModelBasedPolicyGradient(Agent):
    """Algorithms 5 and 6: alternate data collection, model fitting and K epochs of ascent on J.

    Online: batches of ``batch_size`` env steps, ``epochs`` ascent steps after each.
    Exploitation-only (``offline=True``, thesis §4.1): one dataset of ``total_timesteps``
    steps collected by the initial (uniform) policy, then ``epochs`` ascent steps on it.
    Every batch starts fresh episodes and runs them one after another under the batch's
    policy, cut at ``batch_size`` steps (Algorithms 5/6, line 4); they are simulated side by
    side over the env's transition table where it has one (``n_envs=1``: the env's own
    ``step``, one transition at a time).

    Args (the ``protocol`` config group sets the thesis code's values, README "Protocols"):
        buffer_size: fit on the most recent transitions only; ``None``: all data so far.
        buffer_trim_excess: after the most-recent window, also drop as many of the oldest as
            the running total exceeds ``buffer_size`` (the thesis code's deque, which keeps
            ``buffer_size − batch_size`` transitions once full).
        max_episode_steps: cap every collected episode at this many steps and ignore the env's
            truncation (the thesis code: 200); ``None``: the env's own time limit.
        absorbing_terminal: a terminal step contributes its reward but no continuation (the
            model's terminal state is absorbing with reward 0); ``False``: its next state is
            recorded like any other (the thesis code, which ignores the done flag in the model).
        exploration: the term added to the fitted model before the ascent
            (:mod:`adapt.core.exploration`); ``None``: none, the thesis' method.
        reset_optimizer: start every batch's epochs with a fresh optimizer state (Adam's
            moments), so a model that changed is followed at full step size; ``False``: one
            state for the whole run (the thesis).
        natural_step: η of a natural policy gradient step per epoch instead of a step of
            ``optimizer`` on ∇J: the logits move by η·A(s, a), the fitted model's advantages
            (:func:`natural_ascend`; beyond the thesis, issue 14). It needs an objective with
            ``advantages`` (:class:`adapt.core.objectives.TabularReturn`), which ``fit`` then
            returns; ``None``: the optimizer (the thesis).
    """

    def __init__(
        self,
        env: gym.Env,
        features: Features,
        optimizer: Callable[..., torch.optim.Optimizer],
        batch_size: Annotated[int, integer(1)],
        epochs: Annotated[int, integer(1)],
        gamma: Annotated[float, number(0.0, 1.0)],
        temperature: Annotated[float, number(0.0, low_open=True)],
        offline: bool = False,
        seed: int = 0,
        buffer_size: Annotated[int, integer(1)] | None = None,
        n_envs: Annotated[int, integer(1)] = 64,
        buffer_trim_excess: bool = False,
        max_episode_steps: Annotated[int, integer(1)] | None = None,
        absorbing_terminal: bool = True,
        exploration: Exploration | None = None,
        reset_optimizer: bool = False,
        natural_step: Annotated[float, number(0.0, low_open=True)] | None = None,
    ) -> None:
        self.env = env
        self.exploration = exploration or NoExploration()
        self.exploration.reset(seed)
        self.reset_optimizer = reset_optimizer
        self.natural_step = natural_step
        self.features = features
        self.batch_size = batch_size
        self.epochs = epochs
        self.gamma = gamma
        self.offline = offline
        self.per_epoch = offline
        self.policy = SoftmaxPolicy(features, temperature)
        self.optimizer = optimizer(self.policy.parameters())
        self.collector = make_collector(env, seed, n_envs, max_episode_steps)
        self.dataset = features.dataset(buffer_size, trim_excess=buffer_trim_excess)
        self.absorbing_terminal = absorbing_terminal
        self.num_timesteps = 0
        self.num_batches = 0

    @abstractmethod
    def fit(self, dataset) -> Objective:
        """The model of the data so far (``features.dataset``), as the objective J(π) to ascend
        (with natural steps, a :class:`TabularReturn`)."""

    def action_probabilities(self, obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return self.policy.probs(obs).numpy()

    def _sampler(self) -> Callable[[np.ndarray], np.ndarray]:
        if self.features.tabular:
            table = self.action_probabilities(np.arange(self.features.n_states))
            return lambda obs: table[np.asarray(obs, dtype=np.int64).reshape(-1)]
        return self.action_probabilities

    def _collect(self, n_steps: int) -> None:
        batch = self.collector.collect(n_steps, self._sampler())
        if not self.absorbing_terminal:
            batch = replace(batch, terminated=np.zeros_like(batch.terminated))
        self.dataset.add(batch)
        self.num_timesteps += n_steps
        self.num_batches += 1

    def _report_episodes(self, callback: TrainingCallback, step: int) -> None:
        returns, bad = self.collector.pop_episodes()
        if bad is not None:
            callback.on_bad_episodes(bad)
        callback.on_episodes(step, returns)

    def _ascend(self, objective: Objective) -> float:
        if self.natural_step is not None:
            return natural_ascend(self.policy, objective, self.natural_step)
        return ascend(self.optimizer, lambda: objective(self.policy), self.policy.parameters())

    def learn(
        self, total_timesteps: int, callback: TrainingCallback | None = None
    ) -> ModelBasedPolicyGradient:
        callback = callback or TrainingCallback()
        if self.offline:
            self._collect(total_timesteps)
            self._report_episodes(callback, 0)
            objective = self.fit(self.dataset)
            for epoch in range(1, self.epochs + 1):
                callback.on_objective(self._ascend(objective))
                callback.on_checkpoint(epoch, final=epoch == self.epochs)
                callback.on_progress(epoch, self.epochs)
            return self
        while self.num_timesteps < total_timesteps and not callback.should_stop():
            self._collect(min(self.batch_size, total_timesteps - self.num_timesteps))
            self._report_episodes(callback, self.num_timesteps)
            objective = self.fit(self.dataset)
            if self.reset_optimizer:
                self.optimizer.state.clear()
            for _ in range(self.epochs):
                callback.on_objective(self._ascend(objective))
            callback.on_checkpoint(self.num_timesteps, final=self.num_timesteps >= total_timesteps)
            callback.on_progress(self.num_timesteps, total_timesteps)
        return self
