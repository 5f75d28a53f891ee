"""The feature-map interface: φ(x, a), the logits and mean embeddings a softmax policy reads."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Protocol

import numpy as np
import torch

from adapt.core.data import TransitionBuffer

Tensor = torch.Tensor


class Policy(Protocol):
    """What a fitted model reads of a policy (e.g. :class:`adapt.core.policies.SoftmaxPolicy`)."""

    def probs(self, obs: np.ndarray, encoded: Tensor | None = None) -> Tensor:
        """π(·|x) for each observation: shape (m, |A|) (``encoded``: φ(x, ·) of ``obs``)."""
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

    def logits(self, theta: Tensor, obs: np.ndarray, encoded: Tensor | None = None) -> Tensor:
        """θᵀφ(x, b) for every action: shape (m, |A|). ``encoded``: :meth:`encode_all` of
        ``obs`` computed before (it does not depend on θ; a fit reuses it every epoch)."""
        return (self.encode_all(obs) if encoded is None else encoded) @ theta

    def mean_embedding(
        self, probs: Tensor, obs: np.ndarray, encoded: Tensor | None = None
    ) -> Tensor:
        """μ_π(x) = Σ_b π(b|x) φ(x, b): shape (m, K) (``encoded``: as for :meth:`logits`)."""
        phi = self.encode_all(obs) if encoded is None else encoded
        return torch.einsum("ma,mak->mk", probs, phi)

    def dataset(self, capacity: int | None, trim_excess: bool = False) -> TransitionBuffer:
        """What the agent keeps of its data: here the most recent ``capacity`` transitions
        (:class:`~adapt.core.data.TransitionBuffer`)."""
        return TransitionBuffer(capacity, trim_excess)
