"""The feature-map interface and ADAPT's generic (dense K×K) ridge fit."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Protocol

import numpy as np
import torch

from adapt import objectives
from adapt.data import TransitionBuffer, Transitions
from adapt.exploration import Exploration, NoExploration

Tensor = torch.Tensor


class Policy(Protocol):
    """What a fitted model reads of a policy (e.g. :class:`adapt.policies.SoftmaxPolicy`)."""

    def probs(self, obs: np.ndarray) -> Tensor:
        """π(·|x) for each observation: shape (m, |A|)."""
        ...

    def table(self) -> Tensor:
        """π as an (|S|, |A|) table (tabular features only)."""
        ...


class Features(ABC):
    """A map φ(x, a) ∈ R^K over a discrete action set; the policy is softmax(θᵀφ(x, ·)/τ)."""

    n_actions: int
    dim: int
    tabular: bool = False

    @abstractmethod
    def encode_all(self, obs: np.ndarray) -> Tensor:
        """φ(x, b) for every action b: shape (m, |A|, K)."""

    def encode(self, obs: np.ndarray, actions: np.ndarray) -> Tensor:
        """φ(x_i, a_i): shape (m, K)."""
        return self.encode_all(obs)[torch.arange(len(actions)), torch.as_tensor(actions)]

    def logits(self, theta: Tensor, obs: np.ndarray) -> Tensor:
        """θᵀφ(x, b) for every action: shape (m, |A|)."""
        return self.encode_all(obs) @ theta

    def mean_embedding(self, probs: Tensor, obs: np.ndarray) -> Tensor:
        """μ_π(x) = Σ_b π(b|x) φ(x, b): shape (m, K)."""
        return torch.einsum("ma,mak->mk", probs, self.encode_all(obs))

    def dataset(self, capacity: int | None, trim_excess: bool = False) -> TransitionBuffer:
        """What the agent keeps of its data: here the most recent ``capacity`` transitions
        (:class:`~adapt.data.TransitionBuffer`)."""
        return TransitionBuffer(capacity, trim_excess)

    def fit_ridge(
        self,
        dataset: TransitionBuffer,
        ridge: float,
        gamma: float,
        exploration: Exploration | None = None,
    ) -> RidgeFit:
        """ADAPT's model fitted on ``dataset`` [with ``exploration``'s term]: objectives as
        functions of the policy."""
        return DenseRidgeFit(self, dataset.transitions(), ridge, gamma, exploration)


class RidgeFit(ABC):
    """ADAPT's fitted model; both objectives of ``algorithm.objective`` are methods."""

    @abstractmethod
    def printed(self, policy: Policy) -> Tensor: ...

    @abstractmethod
    def consistent(self, policy: Policy) -> Tensor: ...


class DenseRidgeFit(RidgeFit):
    """The literal formulas of §3.2.1 with K×K matrices (the path for non-tabular features).

    What does not depend on θ (X, C_λ, E) is computed once per batch; Y, D and W each epoch.
    An ``exploration`` term changes the reward weights ŵ = C_λ⁻¹E (and E = C_λŵ with them).
    """

    def __init__(
        self,
        features: Features,
        data: Transitions,
        ridge: float,
        gamma: float,
        exploration: Exploration | None = None,
    ) -> None:
        self.features, self.data, self.gamma = features, data, gamma
        x = features.encode(data.obs, data.actions)
        rewards = torch.as_tensor(data.rewards, dtype=x.dtype)
        self.x = x
        self.c = x.T @ x + ridge * torch.eye(x.shape[1], dtype=x.dtype)
        self.e = x.T @ rewards
        self.live = torch.as_tensor(~data.terminated, dtype=x.dtype)[:, None]
        self.start_obs = data.start_obs
        self._reward_weights: Tensor | None = None
        if not isinstance(exploration or NoExploration(), NoExploration):
            self._reward_weights = exploration.reward_weights(
                torch.linalg.solve(self.c, self.e), x, self.c
            )
            self.e = self.c @ self._reward_weights

    def _d_and_w(self, policy: Policy) -> tuple[Tensor, Tensor]:
        next_obs = self.data.next_obs
        y = self.live * self.features.mean_embedding(policy.probs(next_obs), next_obs)
        w = self.features.mean_embedding(policy.probs(self.start_obs), self.start_obs).mean(0)
        return self.x.T @ y, w

    def printed(self, policy: Policy) -> Tensor:
        d, w = self._d_and_w(policy)
        if self._reward_weights is None:  # C_λ⁻¹E does not change within a batch
            self._reward_weights = torch.linalg.solve(self.c, self.e)
        return objectives.printed_objective(self.c, d, self.e, w, self.gamma,
                                            self._reward_weights)

    def consistent(self, policy: Policy) -> Tensor:
        d, w = self._d_and_w(policy)
        return objectives.consistent_objective(self.c, d, self.e, w, self.gamma)
