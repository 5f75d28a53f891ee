"""The Counting algorithm (thesis §3.1, Algorithm 5)."""

from __future__ import annotations

from adapt.core import objectives
from adapt.core.algorithms.base import ModelBasedPolicyGradient, Objective
from adapt.core.checks import Annotated, number
from adapt.core.tabular import TabularModel


class Counting(ModelBasedPolicyGradient):
    """Count-based P̂, R̂, v̂ from all data so far; J(θ) = v̂ᵀ(I − γP̂_π)⁻¹R̂_π.

    Args (beyond :class:`ModelBasedPolicyGradient`):
        pseudo_count: α added to every N(s, a, s') (the thesis code uses 1; we default to 0,
            the estimator of Algorithm 5).
        pseudo_count_per_batch: add α once per batch collected, so that after k batches every
            (s, a, s') carries k·α (the thesis code starts each batch's counts at 1 and sums
            them); ``False``: α once.
        perfect_model: optimise on the env's true model instead of counts ("perfect model",
            thesis §4.1); the data are still collected and logged.
        (``natural_step``: see :class:`ModelBasedPolicyGradient`; the objective is a
        :class:`~adapt.core.objectives.TabularReturn`, so any model takes natural steps.)
    """

    def __init__(
        self,
        *args,
        pseudo_count: Annotated[float, number(0.0)] = 0.0,
        pseudo_count_per_batch: bool = False,
        perfect_model: bool = False,
        **kwargs,
    ) -> None:
        super().__init__(*args, **kwargs)
        if not self.features.tabular:
            raise ValueError("algorithm=counting needs tabular features (features=onehot)")
        self.pseudo_count = pseudo_count
        self.pseudo_count_per_batch = pseudo_count_per_batch
        self.true_model = TabularModel.from_env(self.env) if perfect_model else None

    def effective_pseudo_count(self) -> float:
        """The α of the model fitted now: ``pseudo_count``, times the batches if per batch."""
        return self.pseudo_count * (self.num_batches if self.pseudo_count_per_batch else 1)

    def fit(self, dataset) -> Objective:
        if self.true_model is not None:
            model = self.true_model
        else:
            counts = dataset.counts()
            model = TabularModel.from_counts(counts, pseudo_count=self.effective_pseudo_count())
            model = self.exploration.tabular(model, counts, self.gamma)
        return objectives.TabularReturn(model, self.gamma)
