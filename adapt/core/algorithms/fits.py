"""ADAPT's fitted models (thesis §3.2.1): the ridge regression of the feature dynamics, with
both objectives of ``algorithm.objective`` as methods of the fit.

:class:`DenseRidgeFit` is the literal K×K formulas (any feature map); :class:`TabularRidgeFit`
the equivalent |S|×|S| reduction by counts for one-hot features. :func:`fit_ridge` picks one.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import torch

from adapt.core import objectives
from adapt.core.data import Transitions
from adapt.core.exploration import Exploration, NoExploration
from adapt.core.features.base import Features, Policy
from adapt.core.tabular import TabularModel, TransitionCounts

Tensor = torch.Tensor


def fit_ridge(
    features: Features,
    dataset,
    ridge: float,
    gamma: float,
    exploration: Exploration | None = None,
) -> RidgeFit:
    """ADAPT's model fitted on ``dataset`` (``features.dataset(...)``) [with ``exploration``'s
    term]: by counts for tabular features (unless ``features.dense``), else the K×K formulas."""
    if fits_by_counts(features):
        return TabularRidgeFit(dataset.counts(), ridge, gamma, exploration)
    return DenseRidgeFit(features, dataset.transitions(), ridge, gamma, exploration)


def fits_by_counts(features: Features) -> bool:
    """Whether :func:`fit_ridge` fits ``features`` by counts (:class:`TabularRidgeFit`): tabular
    features, unless ``features.dense`` asks for the literal K×K formulas."""
    return features.tabular and not getattr(features, "dense", False)


class RidgeFit(ABC):
    """ADAPT's fitted model; both objectives of ``algorithm.objective`` are methods."""

    @abstractmethod
    def printed(self, policy: Policy) -> Tensor: ...

    @abstractmethod
    def consistent(self, policy: Policy) -> Tensor: ...


class DenseRidgeFit(RidgeFit):
    """The literal formulas of §3.2.1 with K×K matrices (the path for non-tabular features).

    What does not depend on θ (X, C_λ, E and the features φ(x′, ·), φ(x₀, ·) of the next and
    start states) is computed once per batch; Y, D and W each epoch. An ``exploration`` term
    changes the reward weights ŵ = C_λ⁻¹E (and E = C_λŵ with them).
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
        self.c, self.e = objectives.ridge_statistics(x, rewards, ridge)
        self.live = torch.as_tensor(~data.terminated, dtype=x.dtype)[:, None]
        self.start_obs = data.start_obs
        self._encoded: tuple[Tensor, Tensor] | None = None  # φ(x′, ·), φ(x₀, ·): at first use
        self._reward_weights: Tensor | None = None
        if not isinstance(exploration or NoExploration(), NoExploration):
            self._reward_weights = exploration.reward_weights(
                torch.linalg.solve(self.c, self.e), x, self.c
            )
            self.e = self.c @ self._reward_weights

    def _d_and_w(self, policy: Policy) -> tuple[Tensor, Tensor]:
        next_obs, start_obs, features = self.data.next_obs, self.start_obs, self.features
        if self._encoded is None:
            self._encoded = (features.encode_all(next_obs), features.encode_all(start_obs))
        phi_next, phi_start = self._encoded
        probs = policy.probs(next_obs, phi_next)
        y = self.live * features.mean_embedding(probs, next_obs, phi_next)
        w = features.mean_embedding(policy.probs(start_obs, phi_start), start_obs, phi_start)
        return self.x.T @ y, w.mean(0)

    def printed(self, policy: Policy) -> Tensor:
        d, w = self._d_and_w(policy)
        if self._reward_weights is None:  # C_λ⁻¹E does not change within a batch
            self._reward_weights = torch.linalg.solve(self.c, self.e)
        return objectives.printed_objective(self.c, d, self.e, w, self.gamma,
                                            self._reward_weights)

    def consistent(self, policy: Policy) -> Tensor:
        d, w = self._d_and_w(policy)
        return objectives.consistent_objective(self.c, d, self.e, w, self.gamma)


class TabularRidgeFit(RidgeFit):
    """ADAPT's ridge fit with one-hot features, by counts: one |S|×|S| solve per objective.

    C_λ = diag(N(s,a) + λ) and D[(s,a),(s',a')] = N(s,a,s')π(a'|s'), so the ridge model is
    the count model with denominators N(s,a) + λ (see :meth:`TabularModel.from_counts`);
    ``exploration`` then changes that model (:meth:`adapt.core.exploration.Exploration.tabular`).
    """

    def __init__(
        self,
        counts: TransitionCounts,
        ridge: float,
        gamma: float,
        exploration: Exploration | None = None,
    ) -> None:
        model = TabularModel.from_counts(counts, ridge=ridge)
        self.model = (exploration or NoExploration()).tabular(model, counts, gamma)
        self.reward_flow = objectives.printed_reward_flow(self.model)
        self.gamma = gamma

    def printed(self, policy: Policy) -> Tensor:
        return objectives.tabular_printed_objective(
            self.model, policy.table(), self.gamma, self.reward_flow
        )

    def consistent(self, policy: Policy) -> Tensor:
        return objectives.tabular_return(self.model, policy.table(), self.gamma)

    @property
    def consistent_return(self) -> objectives.TabularReturn:
        """:meth:`consistent` as a :class:`~adapt.core.objectives.TabularReturn` (the same J),
        whose advantages give ADAPT's natural steps."""
        return objectives.TabularReturn(self.model, self.gamma)
