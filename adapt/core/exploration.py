"""Exploration terms for the model-based agents (issue 14, beyond the thesis).

The thesis' objectives value no information: J(π) is the return of the fitted model only.
ADAPT and Counting fit an explicit model (P̂, r̂ with one-hot features; C_λ, M̂, ŵ with any
features), so an exploration term enters J directly, before the epochs of ascent on it:

- :class:`NoExploration` (``exploration=none``, the default): the thesis' method unchanged.
- :class:`Bonus` (``exploration=bonus``): optimism in the face of uncertainty, a bonus added
  to the fitted reward — β·(n(s,a) + 1)^-½ with counts (MBIE-EB, Strehl & Littman 2008,
  eq. 3), β·sqrt(φᵀC_λ⁻¹φ) with any features (the elliptical bonus of LinUCB, Li et al. 2010,
  and LSVI-UCB, Jin et al. 2020, Algorithm 1 line 6).
- :class:`Posterior` (``exploration=posterior``): posterior sampling (PSRL, Osband et al.
  2013): one model drawn per batch — Dirichlet rows of P̂ over the next states observed, Gaussian
  rewards with variance σ²/(n + 1) (counts); Gaussian rows of ŵ with covariance σ²C_λ⁻¹
  (any features, the linear-Gaussian posterior of RLSVI, Osband et al. 2016, eq. 4).

Each option has one constant (β or σ). β was chosen by the coarse scan of
``benchmarks/exploration.md`` on Deep Sea N = 15, 25, 41 (not the tests' N = 8; N = 12, one of
bsuite's scored sizes, served the first phases, which chose the formula and the optimizer);
σ = 0.1 was not scanned.
The math is in the pure functions below; the classes only apply them to a fitted model.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import torch

from adapt.core.checks import Annotated, number
from adapt.core.tabular import TabularModel, TransitionCounts

Tensor = torch.Tensor


def count_bonus(n_sa: np.ndarray, scale: float, gamma: float) -> np.ndarray:
    """b(s, a) = β·(n(s, a) + 1)^-½ for a visited pair (MBIE-EB's bonus β/√n(s,a), Strehl &
    Littman 2008, eq. 3), and b = β/(1 − γ) for an unvisited one.

    An unvisited pair has no fitted continuation (P̂(·|s,a) = 0), so its bonus alone must stand
    for an optimistic future: β/(1 − γ) is the value of earning β at every step, R-max's
    V_max = R_max/(1 − γ) with R_max = β (Brafman & Tennenholtz 2002, §3). With β/√(n + 1) there
    instead, a long path of visited pairs, each paying a bonus, outvalues a single unvisited
    pair and the agent re-walks old paths (measured: ``benchmarks/exploration.md``, phase 1).
    """
    n_sa = np.asarray(n_sa, dtype=np.float64)
    return np.where(n_sa > 0, scale / np.sqrt(n_sa + 1.0), scale / (1.0 - gamma))


def elliptical_bonus(phi: Tensor, c: Tensor, scale: float) -> Tensor:
    """b(x, a) = β·sqrt(φ(x, a)ᵀC_λ⁻¹φ(x, a)) for each row of ``phi`` (m, K).

    LinUCB (Li et al. 2010, Algorithm 1, line 8) and LSVI-UCB (Jin et al. 2020, Algorithm 1,
    line 6), with C_λ = XᵀX + λI the Gram matrix of ADAPT's ridge fit (thesis §3.2.1). With
    one-hot features φᵀC_λ⁻¹φ = 1/(n(s,a) + λ): the count bonus with λ in place of 1.
    """
    solved = torch.linalg.solve(c, phi.T).T
    return scale * torch.sqrt(torch.clamp((phi * solved).sum(dim=1), min=0.0))


def dirichlet_rows(
    counts: TransitionCounts, prior: float, rng: np.random.Generator
) -> np.ndarray:
    """One draw of P̃(s'|s,a) ~ Dirichlet(N(s,a,s') + α) over the next states observed after
    (s, a), scaled by the observed continuation fraction N_live(s,a)/N(s,a) (terminal outcomes
    keep their share); the weight of each stored transition, aligned with ``counts.sa``.

    Dirichlet draws are normalised Gamma(N + α, 1) draws (Devroye 1986, §XI.4). The support is
    restricted to observed next states so the model stays sparse; in a deterministic env the
    draw is exactly the empirical P̂ (one next state per pair).
    """
    gamma = rng.gamma(counts.count + prior)
    size = counts.n_states * counts.n_actions
    totals = np.bincount(counts.sa, weights=gamma, minlength=size)
    live = np.bincount(counts.sa, weights=counts.count, minlength=size)
    with np.errstate(divide="ignore", invalid="ignore"):
        fraction = np.where(counts.n_sa > 0, live / counts.n_sa, 0.0)
    return gamma / totals[counts.sa] * fraction[counts.sa]


def gaussian_rewards(
    mean: np.ndarray, n_sa: np.ndarray, scale: float, rng: np.random.Generator
) -> np.ndarray:
    """r̃(s, a) ~ N(r̂(s, a), σ²/(n(s, a) + 1)): the posterior of a mean reward under a
    N(0, σ²) prior and unit-precision observations scaled by σ² (PSRL, Osband et al. 2013)."""
    std = scale / np.sqrt(np.asarray(n_sa, dtype=np.float64) + 1.0)
    return mean + std * rng.standard_normal(np.shape(mean))


def gaussian_weights(
    mean: Tensor, c: Tensor, scale: float, generator: torch.Generator
) -> Tensor:
    """w̃ ~ N(ŵ, σ²C_λ⁻¹), drawn as ŵ + σ·L⁻ᵀz with C_λ = LLᵀ, z ~ N(0, I) (RLSVI, Osband et
    al. 2016, eq. 4: the posterior of Bayesian linear regression with prior N(0, σ²/λ·I))."""
    chol = torch.linalg.cholesky(c)
    z = torch.randn(mean.shape, generator=generator, dtype=mean.dtype)
    noise = torch.linalg.solve_triangular(chol.T, z[:, None], upper=True)[:, 0]
    return mean + scale * noise


class Exploration:
    """What an agent does to its fitted model before ascending J (none: nothing).

    ``tabular`` transforms a count model (Counting; ADAPT with one-hot features);
    ``reward_weights`` transforms the ridge reward weights ŵ = C_λ⁻¹E of the dense fit (ADAPT
    with any features), given the data rows X and C_λ. Both are called once per batch.
    """

    def reset(self, seed: int) -> None:
        """Seed the draws (posterior sampling)."""

    def tabular(
        self, model: TabularModel, counts: TransitionCounts, gamma: float
    ) -> TabularModel:
        return model

    def reward_weights(self, weights: Tensor, x: Tensor, c: Tensor) -> Tensor:
        return weights


class NoExploration(Exploration):
    """The thesis' method: J is the fitted model's return (``exploration=none``)."""


class Bonus(Exploration):
    """Optimism: r̂ + b with the count bonus (tabular) or the elliptical bonus (any features).

    Tabular: R̂(s,a) + β(n(s,a) + 1)^-½, β/(1 − γ) if unvisited (:func:`count_bonus`).
    Dense features: the bonus of the data rows, b_i = β·sqrt(φ_iᵀC_λ⁻¹φ_i)
    (:func:`elliptical_bonus`), is fitted like the rewards, ŵ_b = ŵ + C_λ⁻¹Xᵀb, so the linear
    model's reward ŵ_bᵀφ carries it; unlike the tabular bonus it vanishes far from the data
    (ridge regression extrapolates towards 0).

    Args:
        scale: β (the scan: ``benchmarks/exploration.md``).
    """

    def __init__(self, scale: Annotated[float, number(0.0)] = 0.1) -> None:
        self.scale = scale

    def tabular(
        self, model: TabularModel, counts: TransitionCounts, gamma: float
    ) -> TabularModel:
        bonus = count_bonus(counts.n_sa, self.scale, gamma).reshape(model.reward.shape)
        return replace(model, reward=model.reward + bonus)

    def reward_weights(self, weights: Tensor, x: Tensor, c: Tensor) -> Tensor:
        bonus = elliptical_bonus(x, c, self.scale)
        return weights + torch.linalg.solve(c, x.T @ bonus)


class Posterior(Exploration):
    """Posterior sampling: J of one model drawn per batch (PSRL; RLSVI for linear features).

    Tabular: Dirichlet(N(s,a,·) + α) rows of P̂ over the observed next states
    (:func:`dirichlet_rows`, α = 1) and rewards N(r̂, σ²/(n + 1)) (:func:`gaussian_rewards`).
    Dense features: ŵ ~ N(C_λ⁻¹E, σ²C_λ⁻¹) (:func:`gaussian_weights`).

    Args:
        scale: σ (the scan: ``benchmarks/exploration.md``).
        prior: α of the Dirichlet rows.
    """

    def __init__(
        self,
        scale: Annotated[float, number(0.0)] = 0.1,
        prior: Annotated[float, number(0.0, low_open=True)] = 1.0,
    ) -> None:
        self.scale = scale
        self.prior = prior
        self.reset(0)

    def reset(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)
        self.generator = torch.Generator().manual_seed(seed)

    def tabular(
        self, model: TabularModel, counts: TransitionCounts, gamma: float
    ) -> TabularModel:
        if model.uniform is not None:
            raise ValueError("exploration=posterior draws its own transitions: pseudo_count=0")
        prob = dirichlet_rows(counts, self.prior, self.rng)
        n_sa = counts.n_sa.reshape(model.reward.shape)
        return replace(
            model, prob=prob, reward=gaussian_rewards(model.reward, n_sa, self.scale, self.rng)
        )

    def reward_weights(self, weights: Tensor, x: Tensor, c: Tensor) -> Tensor:
        return gaussian_weights(weights, c, self.scale, self.generator)
