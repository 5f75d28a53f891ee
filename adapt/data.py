"""Transitions and the on-policy rollout collector shared by every model-based agent."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields

import gymnasium as gym
import numpy as np


@dataclass(frozen=True)
class Transitions:
    """Transitions as parallel arrays; ``episode_start`` flags the first step of an episode."""

    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_obs: np.ndarray
    terminated: np.ndarray
    episode_start: np.ndarray

    def __len__(self) -> int:
        return len(self.actions)

    @property
    def start_obs(self) -> np.ndarray:
        return self.obs[self.episode_start]

    def concat(self, other: Transitions) -> Transitions:
        return Transitions(
            *(np.concatenate([getattr(self, f.name), getattr(other, f.name)]) for f in fields(self))
        )

    def tail(self, size: int | None) -> Transitions:
        """The most recent ``size`` transitions (all of them for ``None``)."""
        if size is None or len(self) <= size:
            return self
        return Transitions(*(getattr(self, f.name)[-size:] for f in fields(self)))


ActionProbabilities = Callable[[np.ndarray], np.ndarray]


class RolloutCollector:
    """Steps one env with a stochastic policy; episodes carry over from one batch to the next.

    Actions are drawn from the collector's own ``numpy`` generator so that a seed fixes the
    whole data stream. Truncated episodes (time limits) are reset but are not terminal.
    """

    def __init__(self, env: gym.Env, seed: int) -> None:
        self.env = env
        self.rng = np.random.default_rng(seed)
        self._obs, _ = env.reset(seed=seed)
        self._start = True
        self._episode_return = 0.0
        self.episode_returns: list[float] = []

    def collect(self, n_steps: int, action_probabilities: ActionProbabilities) -> Transitions:
        obs_list, next_list, actions, rewards, terminated, starts = [], [], [], [], [], []
        uniforms = self.rng.random(n_steps)
        for u in uniforms:
            probs = action_probabilities(np.asarray(self._obs)[None])[0]
            action = int(min(np.searchsorted(np.cumsum(probs), u * probs.sum()), len(probs) - 1))
            next_obs, reward, term, trunc, _ = self.env.step(action)
            obs_list.append(self._obs)
            next_list.append(next_obs)
            actions.append(action)
            rewards.append(reward)
            terminated.append(term)
            starts.append(self._start)
            self._episode_return += float(reward)
            if term or trunc:
                self.episode_returns.append(self._episode_return)
                self._episode_return = 0.0
                self._obs, _ = self.env.reset()
                self._start = True
            else:
                self._obs = next_obs
                self._start = False
        return Transitions(
            obs=np.asarray(obs_list),
            actions=np.asarray(actions, dtype=np.int64),
            rewards=np.asarray(rewards, dtype=np.float64),
            next_obs=np.asarray(next_list),
            terminated=np.asarray(terminated, dtype=bool),
            episode_start=np.asarray(starts, dtype=bool),
        )

    def pop_episode_returns(self) -> list[float]:
        returns, self.episode_returns = self.episode_returns, []
        return returns
