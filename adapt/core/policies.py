"""Policy parameterisations: linear softmax with temperature (ADAPT, Counting) and squaremax."""

from __future__ import annotations

import numpy as np
import torch

from adapt.core.features.base import Features

Tensor = torch.Tensor


class SoftmaxPolicy(torch.nn.Module):
    """π(a|x) = softmax(θᵀφ(x, ·)/τ)(a) (thesis Definition 15); θ = 0 is the uniform policy."""

    def __init__(self, features: Features, temperature: float) -> None:
        super().__init__()
        self.features = features
        self.temperature = temperature
        self.theta = torch.nn.Parameter(torch.zeros(features.dim, dtype=torch.float64))

    def probs(self, obs: np.ndarray, encoded: Tensor | None = None) -> Tensor:
        """π(·|x) for each observation: shape (m, |A|) (``encoded``: φ(x, ·) of ``obs``,
        :meth:`Features.logits`)."""
        logits = self.features.logits(self.theta, obs, encoded)
        return torch.softmax(logits / self.temperature, dim=-1)

    def table(self) -> Tensor:
        """π as an (|S|, |A|) table (tabular features only)."""
        return self.probs(np.arange(self.features.n_states))


class SquaremaxPolicy(torch.nn.Module):
    """Tabular π(a|s) = θ²_{s,a} / Σ_b θ²_{s,b} (REINFORCE, Appendix A); θ = 1 is uniform."""

    def __init__(self, n_states: int, n_actions: int) -> None:
        super().__init__()
        self.n_states = n_states
        self.theta = torch.nn.Parameter(torch.ones(n_states, n_actions, dtype=torch.float64))

    def probs(self, obs: np.ndarray) -> Tensor:
        squares = self.theta[torch.as_tensor(np.asarray(obs, dtype=np.int64).reshape(-1))] ** 2
        return squares / squares.sum(dim=-1, keepdim=True)

    def table(self) -> Tensor:
        return self.probs(np.arange(self.n_states))
