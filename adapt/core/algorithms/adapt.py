"""ADAPT: Alternating Dynamics Approximation and Policy opTimization (§3.2.1, Algorithm 6)."""

from __future__ import annotations

from typing import Literal

from adapt.core.algorithms.base import ModelBasedPolicyGradient, Objective
from adapt.core.algorithms.fits import fit_ridge, fits_by_counts
from adapt.core.checks import Annotated, number

OBJECTIVES = ("consistent", "printed")


class ADAPT(ModelBasedPolicyGradient):
    """Ridge-regression model of the feature dynamics; gradient ascent on its J(θ).

    Args (beyond :class:`ModelBasedPolicyGradient`):
        objective: ``consistent`` — the fitted model's expected discounted return
            Eᵀ(C_λ − γDᵀ)⁻¹W; ``printed`` — the thesis' formula (C_λ⁻¹E)ᵀ(C_λ − γD)⁻¹C_λW.
        ridge: λ of C_λ = XᵀX + λI (0.01 in the thesis code).
        (``buffer_size``, ``buffer_trim_excess``: see :class:`ModelBasedPolicyGradient`; the
        thesis code keeps a deque of 10,000 trimmed twice, ≈ 6,000 transitions at batch 4,000;
        ``None`` fits on all data so far, as Algorithm 6 is written.)
        (``natural_step``: see :class:`ModelBasedPolicyGradient`. For the consistent J with
        one-hot features fitted by counts only: that J is the return of the count model with
        denominators N(s, a) + λ (:class:`~adapt.core.algorithms.fits.TabularRidgeFit`), whose
        advantages move the logits, as Counting's do at λ → 0.)
    """

    #: the objectives that take natural steps (``natural_step``): the return of a tabular model
    natural_objectives: tuple[str, ...] = ("consistent",)

    def __init__(
        self,
        *args,
        objective: Literal["consistent", "printed"] = "consistent",
        ridge: Annotated[float, number(0.0, low_open=True)] = 0.01,
        **kwargs,
    ) -> None:
        super().__init__(*args, **kwargs)
        if objective not in OBJECTIVES:
            raise ValueError(f"algorithm.objective={objective}: allowed {', '.join(OBJECTIVES)}")
        if self.natural_step is not None and (
            objective not in self.natural_objectives or not fits_by_counts(self.features)
        ):
            given = f"algorithm.objective={objective}, features {type(self.features).__name__}"
            given += " (dense)" if getattr(self.features, "dense", False) else ""
            raise ValueError(
                f"algorithm.natural_step needs algorithm.objective=consistent with features=onehot"
                f" (features.dense=false), not {given}; or set algorithm.natural_step=null"
            )
        self.objective = objective
        self.ridge = ridge

    def fit(self, dataset) -> Objective:
        fitted = fit_ridge(self.features, dataset, self.ridge, self.gamma, self.exploration)
        if self.natural_step is not None:
            return fitted.consistent_return  # a TabularRidgeFit (checked above)
        return getattr(fitted, self.objective)
