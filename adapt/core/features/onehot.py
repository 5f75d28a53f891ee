"""One-hot features of (state, action): the tabular case (thesis §3.2, Chapter 4)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch

from adapt.core.data import TransitionBuffer, Transitions
from adapt.core.features.base import Features
from adapt.core.tabular import TransitionCounts

Tensor = torch.Tensor


class OneHotFeatures(Features):
    """φ(s, a) = e_{s|A| + a} ∈ R^{|S||A|}; θ is then a table of logits.

    Args:
        observation_space, action_space: the env's spaces; both must be Discrete.
        dense: fit ADAPT with the literal |S||A|×|S||A| formulas instead of the
            equivalent |S|×|S| reduction (slow; for checks and benchmarks).
    """

    tabular = True

    def __init__(
        self, observation_space: gym.Space, action_space: gym.Space, dense: bool = False
    ) -> None:
        if not isinstance(observation_space, gym.spaces.Discrete):
            raise ValueError(
                f"features=onehot needs a Discrete observation space, got {observation_space}; "
                "use features=rff"
            )
        self.n_states = int(observation_space.n)
        self.n_actions = int(action_space.n)
        self.dim = self.n_states * self.n_actions
        self.dense = dense

    def encode_all(self, obs: np.ndarray) -> Tensor:
        obs = torch.as_tensor(np.asarray(obs, dtype=np.int64).reshape(-1))
        out = torch.zeros(len(obs), self.n_actions, self.dim, dtype=torch.float64)
        actions = torch.arange(self.n_actions)
        rows = torch.arange(len(obs))[:, None]
        out[rows, actions[None, :], obs[:, None] * self.n_actions + actions] = 1.0
        return out

    def encode(self, obs: np.ndarray, actions: np.ndarray) -> Tensor:
        index = np.asarray(obs, dtype=np.int64).reshape(-1) * self.n_actions + actions
        out = torch.zeros(len(index), self.dim, dtype=torch.float64)
        out[torch.arange(len(index)), torch.as_tensor(index)] = 1.0
        return out

    def logits(self, theta: Tensor, obs: np.ndarray, encoded: Tensor | None = None) -> Tensor:
        index = torch.as_tensor(np.asarray(obs, dtype=np.int64).reshape(-1))
        return theta.view(self.n_states, self.n_actions)[index]

    def mean_embedding(
        self, probs: Tensor, obs: np.ndarray, encoded: Tensor | None = None
    ) -> Tensor:
        """By index (one-hot φ: ``encoded`` is not needed)."""
        index = np.asarray(obs, dtype=np.int64).reshape(-1)
        out = torch.zeros(len(index), self.n_states, self.n_actions, dtype=probs.dtype)
        out = out.index_put((torch.arange(len(index)), torch.as_tensor(index)), probs)
        return out.reshape(len(index), self.dim)

    def counts(self, data: Transitions) -> TransitionCounts:
        return TransitionCounts.from_transitions(
            self.n_states,
            self.n_actions,
            data.obs,
            data.actions,
            data.rewards,
            data.next_obs,
            data.terminated,
            data.episode_start,
        )

    def dataset(self, capacity: int | None, trim_excess: bool = False) -> TabularDataset:
        return TabularDataset(self, capacity, keep_transitions=self.dense, trim_excess=trim_excess)


class TabularDataset:
    """Tabular data kept as counts: constant memory however many steps are collected.

    With a ``capacity`` (a sliding window of the most recent transitions) the window is kept
    and counted afresh after each batch; without one, counts are merged incrementally and
    transitions are kept only when ``keep_transitions`` (the dense path needs them).
    """

    def __init__(
        self,
        features: OneHotFeatures,
        capacity: int | None,
        keep_transitions: bool = False,
        trim_excess: bool = False,
    ) -> None:
        self.features = features
        windowed = capacity or keep_transitions
        self.window = TransitionBuffer(capacity, trim_excess) if windowed else None
        self._counts: TransitionCounts | None = TransitionCounts.empty(
            features.n_states, features.n_actions
        )
        self.capacity = capacity

    def add(self, batch: Transitions) -> None:
        if self.window is not None:
            self.window.add(batch)
        if self.capacity is None:
            self._counts = self._counts.merge(self.features.counts(batch))
        else:
            self._counts = None

    def counts(self) -> TransitionCounts:
        if self._counts is None:
            self._counts = self.features.counts(self.window.transitions())
        return self._counts

    def transitions(self) -> Transitions:
        if self.window is None:
            raise ValueError("this dataset keeps counts only")
        return self.window.transitions()
