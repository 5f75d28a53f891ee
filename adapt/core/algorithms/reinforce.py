"""Tabular REINFORCE with the squaremax policy (thesis §2.3.1, Appendix A; Williams, 1992)."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import gymnasium as gym
import numpy as np
import torch

from adapt.core.algorithms.base import Agent, TrainingCallback, ascend
from adapt.core.checks import Annotated, integer, number
from adapt.core.data import RolloutCollector, Transitions
from adapt.core.features.base import Features
from adapt.core.policies import SquaremaxPolicy

Tensor = torch.Tensor


def discounted_returns(rewards: np.ndarray, gamma: float) -> np.ndarray:
    """G_t = Σ_{k≥t} γ^{k−t} r_k for every step t of one episode."""
    returns = np.zeros(len(rewards), dtype=np.float64)
    running = 0.0
    for t in range(len(rewards) - 1, -1, -1):
        running = float(rewards[t]) + gamma * running
        returns[t] = running
    return returns


class Reinforce(Agent):
    """Monte-Carlo policy gradient on a tabular squaremax policy π(a|s) = θ²_{s,a} / Σ_b θ²_{s,b}.

    The episodic REINFORCE of Sutton & Barto (2018, §13.3, "REINFORCE: Monte-Carlo
    Policy-Gradient Control (episodic)"), **with** its γ^t weighting: after every finished episode
    s_0, a_0, r_0, …, s_{T−1}, a_{T−1}, r_{T−1} we take one gradient-ascent step on

        Σ_{t<T} γ^t G_t log π(a_t|s_t),   G_t = Σ_{k≥t} γ^{k−t} r_k,

    whose gradient is an unbiased estimate of ∇_θ E[Σ_t γ^t r_t], the discounted return from the
    start state that the other agents optimise. (Sutton & Barto apply the T per-step updates
    sequentially within the episode; we sum them into one step with θ fixed during the episode,
    the usual batched form.) ``discount_weighting=False`` drops γ^t (the common "deep RL"
    variant −Σ_t G_t log π(a_t|s_t), a biased gradient of the discounted objective).

    No baseline, θ = 1 (uniform) initially. Truncated episodes (time limits) are updated with
    the returns observed so far (no bootstrapping); the episode still running when the budget
    ``total_timesteps`` is spent is kept and finished by a later ``learn`` call.

    Args:
        env: env with ``Discrete`` observation and action spaces.
        features: ignored (the policy is a table).
        optimizer: partial of a torch optimizer awaiting the parameters (Appendix A: lr 0.01,
            0.0015 or 0.001); ``None`` is plain gradient ascent ``SGD(lr=0.01)``.
        gamma: discount γ (0.99 in the thesis).
        seed: seeds the env and the actions (drawn from the collector's numpy generator).
        eval_every: env steps between ``callback.on_checkpoint`` calls.
        discount_weighting: multiply step t's term by γ^t (Sutton & Barto's form).
    """

    def __init__(
        self,
        env: gym.Env,
        features: Features | None = None,
        optimizer: Callable[..., torch.optim.Optimizer] | None = None,
        gamma: Annotated[float, number(0.0, 1.0)] = 0.99,
        seed: int = 0,
        eval_every: Annotated[int, integer(1)] = 1000,
        discount_weighting: bool = True,
    ) -> None:
        obs_space, action_space = env.observation_space, env.action_space
        if not isinstance(obs_space, gym.spaces.Discrete):
            raise ValueError(
                f"REINFORCE is tabular: it needs a Discrete observation space, got {obs_space}"
            )
        if not isinstance(action_space, gym.spaces.Discrete):
            raise ValueError(f"REINFORCE needs a Discrete action space, got {action_space}")
        if eval_every < 1:
            raise ValueError(f"eval_every must be >= 1, got {eval_every}")
        self.env = env
        self.gamma = gamma
        self.eval_every = eval_every
        self.discount_weighting = discount_weighting
        self.obs_offset = int(obs_space.start)
        self.policy = SquaremaxPolicy(int(obs_space.n), int(action_space.n))
        optimizer = optimizer or partial(torch.optim.SGD, lr=0.01)
        self.optimizer = optimizer(self.policy.parameters())
        self.collector = RolloutCollector(env, seed)
        self.num_timesteps = 0
        self.num_episodes = 0
        self._episode: list[Transitions] = []  # steps of the episode still running

    def _states(self, obs: np.ndarray) -> np.ndarray:
        return np.asarray(obs, dtype=np.int64).reshape(-1) - self.obs_offset

    def action_probabilities(self, obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return self.policy.probs(self._states(obs)).numpy()

    def episode_objective(self, episode: Transitions) -> Tensor:
        """Σ_t γ^t G_t log π(a_t|s_t) of one episode (γ^t only with ``discount_weighting``)."""
        weights = discounted_returns(episode.rewards, self.gamma)
        if self.discount_weighting:
            weights = weights * self.gamma ** np.arange(len(weights))
        probs = self.policy.probs(self._states(episode.obs))
        chosen = probs[torch.arange(len(episode)), torch.as_tensor(episode.actions)]
        return (torch.as_tensor(weights) * torch.log(chosen)).sum()

    def update(self, episode: Transitions) -> float:
        """One ascent step on :meth:`episode_objective`; returns the objective's value."""
        return ascend(self.optimizer, lambda: self.episode_objective(episode), [self.policy.theta])

    def _sampler(self) -> Callable[[np.ndarray], np.ndarray]:
        table = self.action_probabilities(np.arange(self.policy.n_states) + self.obs_offset)
        return lambda obs: table[self._states(obs)]

    def learn(self, total_timesteps: int, callback: TrainingCallback | None = None) -> Reinforce:
        """Run until ``total_timesteps`` env steps in total (counting earlier ``learn`` calls)."""
        callback = callback or TrainingCallback()
        sampler = self._sampler()
        returns: list[float] = []
        bad: list[bool] | None = []  # their flags, where the env reports every one
        next_checkpoint = (self.num_timesteps // self.eval_every + 1) * self.eval_every
        while self.num_timesteps < total_timesteps:
            self._episode.append(self.collector.collect(1, sampler))
            self.num_timesteps += 1
            finished, flags = self.collector.pop_episodes()
            if finished:
                returns.extend(finished)
                bad = None if bad is None or flags is None else bad + flags
                callback.on_objective(self.update(Transitions.join(self._episode)))
                self._episode = []
                self.num_episodes += 1
                sampler = self._sampler()
            if next_checkpoint <= self.num_timesteps < total_timesteps:
                _report_episodes(callback, self.num_timesteps, returns, bad)
                returns, bad = [], []
                callback.on_checkpoint(self.num_timesteps)
                callback.on_progress(self.num_timesteps, total_timesteps)
                next_checkpoint += self.eval_every
        _report_episodes(callback, self.num_timesteps, returns, bad)
        callback.on_checkpoint(self.num_timesteps, final=True)
        callback.on_progress(self.num_timesteps, total_timesteps)
        return self


def _report_episodes(
    callback: TrainingCallback, step: int, returns: list[float], bad: list[bool] | None
) -> None:
    if bad is not None:
        callback.on_bad_episodes(bad)
    callback.on_episodes(step, returns)
