"""The rules that decide a claim's checks: each holds its threshold once and writes its sentence.

A rule turns an estimate with its 95% interval (and, for some rules, a reference: an optimum, or
another estimate) into an outcome: supported (True), contradicted (False) or undecided (None).
It states itself in words from the same numbers it decides with (:attr:`Rule.holds`,
:attr:`Rule.fails`), so the report's rule column, the module docs and the decisions cannot drift.
The classes take their thresholds as fields; the thesis' rules, with the thresholds its claims
are decided by, are in :mod:`pipelines.claims.thesis`.
"""

from __future__ import annotations

import operator
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from pipelines.stats import NEAR_OPTIMAL, Estimate, near_optimal_threshold

Outcome = bool | None
Reference = float | Estimate | None
REPRODUCED, NOT_REPRODUCED, INCONCLUSIVE = "reproduced", "not reproduced", "inconclusive"
NOT_RUN = "not run"  # a claim with no check under that protocol (or objective)


def fmt(value: float) -> str:
    return "n/a" if not np.isfinite(value) else f"{value:.3g}"


def _finite(*values: float) -> bool:
    return all(np.isfinite(v) for v in values)


class Rule(ABC):
    """Decides an estimate; says when it holds and when it is contradicted."""

    @abstractmethod
    def decide(self, estimate: Estimate, reference: Reference = None) -> Outcome: ...

    @property
    @abstractmethod
    def holds(self) -> str:
        """When the rule gives True, e.g. ``CI > 0``."""

    @property
    @abstractmethod
    def fails(self) -> str:
        """When it gives False, e.g. ``CI ≤ 0``."""

    @property
    def condition(self) -> str:
        """``CI > 0 (contradicted if CI ≤ 0)``: the rule in one phrase."""
        return f"{self.holds} (contradicted if {self.fails})"

    def against(self, reference: Reference) -> str:
        """What a check's text adds about its reference (e.g. ``vs threshold 0.9``)."""
        return ""


@dataclass(frozen=True)
class Sign(Rule):
    """A difference's CI lies above 0 (``positive``) or below it."""

    positive: bool = True

    def decide(self, estimate: Estimate, reference: Reference = None) -> Outcome:
        low, high = estimate.low, estimate.high
        if not _finite(low, high):
            return None
        if self.positive:
            return True if low > 0 else False if high <= 0 else None
        return True if high < 0 else False if low >= 0 else None

    @property
    def holds(self) -> str:
        return "CI > 0" if self.positive else "CI < 0"

    @property
    def fails(self) -> str:
        return "CI ≤ 0" if self.positive else "CI ≥ 0"


@dataclass(frozen=True)
class Not(Rule):
    """The opposite claim: True where ``rule`` is False and the reverse."""

    rule: Rule

    def decide(self, estimate: Estimate, reference: Reference = None) -> Outcome:
        outcome = self.rule.decide(estimate, reference)
        return None if outcome is None else not outcome

    @property
    def holds(self) -> str:
        return self.rule.fails

    @property
    def fails(self) -> str:
        return self.rule.holds

    def against(self, reference: Reference) -> str:
        return self.rule.against(reference)


@dataclass(frozen=True)
class NearOptimal(Rule):
    """The CI of a mean return lies at or above the near-optimal threshold (optimum minus
    :data:`~pipelines.stats.NEAR_OPTIMAL` of |optimum|), the reference being the optimum."""

    def decide(self, estimate: Estimate, reference: Reference = None) -> Outcome:
        optimum = float(reference) if isinstance(reference, (int, float)) else np.nan
        if not _finite(estimate.low, estimate.high, optimum):
            return None
        threshold = near_optimal_threshold(optimum)
        return True if estimate.low >= threshold else False if estimate.high < threshold else None

    @property
    def holds(self) -> str:
        return f"CI ≥ optimum − {NEAR_OPTIMAL:.0%}·|optimum|"

    @property
    def fails(self) -> str:
        return f"CI < optimum − {NEAR_OPTIMAL:.0%}·|optimum|"

    def against(self, reference: Reference) -> str:
        optimum = float(reference) if isinstance(reference, (int, float)) else np.nan
        threshold = near_optimal_threshold(optimum) if np.isfinite(optimum) else np.nan
        return f"vs threshold {fmt(threshold)} (optimum {fmt(optimum)})"


@dataclass(frozen=True)
class FailsToLearn(NearOptimal):
    """ "Fails to learn": the CI of the mean lies below ``fraction`` of the (positive) optimum;
    contradicted when it is near-optimal."""

    fraction: float

    def decide(self, estimate: Estimate, reference: Reference = None) -> Outcome:
        optimum = float(reference) if isinstance(reference, (int, float)) else np.nan
        if not _finite(estimate.low, estimate.high, optimum):
            return None
        if estimate.high < self.fraction * optimum:
            return True
        return False if super().decide(estimate, reference) is True else None

    @property
    def holds(self) -> str:
        return f"CI < {self.fraction:g}·optimum"

    @property
    def fails(self) -> str:
        return super().holds


_OPS = {"<": operator.lt, ">": operator.gt}


@dataclass(frozen=True)
class Bound(Rule):
    """A share k/n through its exact binomial CI [lo, hi]. Most runs: lo > ``true_at`` → True,
    hi < ``false_at`` → False; with ``few``, the mirror image: hi < ``true_at`` → True,
    lo > ``false_at`` → False. ``claim`` is what a check asks of the runs."""

    claim: str
    true_at: float
    false_at: float
    few: bool = False

    def _sides(self) -> tuple[tuple[str, str], tuple[str, str]]:
        return (("hi", "<"), ("lo", ">")) if self.few else (("lo", ">"), ("hi", "<"))

    def decide(self, estimate: Estimate, reference: Reference = None) -> Outcome:
        if estimate.n == 0:
            return None
        ends = {"lo": estimate.low, "hi": estimate.high}
        (true_end, true_op), (false_end, false_op) = self._sides()
        if _OPS[true_op](ends[true_end], self.true_at):
            return True
        return False if _OPS[false_op](ends[false_end], self.false_at) else None

    @property
    def holds(self) -> str:
        (end, op), _ = self._sides()
        return f"{end} {op} {self.true_at:g}"

    @property
    def fails(self) -> str:
        _, (end, op) = self._sides()
        return f"{end} {op} {self.false_at:g}"


@dataclass(frozen=True)
class Between(Rule):
    """Some runs, not all: True if ``floor`` < lo and hi < ``ceiling``; False if the claimed
    share ``p`` lies outside [lo, hi] or, with no ``p``, if no run or every run succeeds."""

    claim: str
    floor: float
    ceiling: float
    p: float | None = None

    def decide(self, estimate: Estimate, reference: Reference = None) -> Outcome:
        if estimate.n == 0:
            return None
        if self.p is not None:
            outside = not estimate.low <= self.p <= estimate.high
        else:
            outside = estimate.value in (0, 1)
        if outside:
            return False
        return True if estimate.low > self.floor and estimate.high < self.ceiling else None

    @property
    def holds(self) -> str:
        inside = f"{self.p:g} ∈ [lo, hi] and " if self.p is not None else ""
        return f"{inside}{self.floor:g} < lo and hi < {self.ceiling:g}"

    @property
    def fails(self) -> str:
        return f"{self.p:g} ∉ [lo, hi]" if self.p is not None else "no run or every run succeeds"


@dataclass(frozen=True)
class AboveOther(Rule):
    """A share's exact CI lies above another's (the reference): disjoint above → True,
    disjoint below → False, overlapping → None."""

    def decide(self, estimate: Estimate, reference: Reference = None) -> Outcome:
        if not isinstance(reference, Estimate) or estimate.n == 0 or reference.n == 0:
            return None
        if estimate.low > reference.high:
            return True
        return False if estimate.high < reference.low else None

    @property
    def holds(self) -> str:
        return "CI above the other's"

    @property
    def fails(self) -> str:
        return "CI below the other's"


def verdict(outcomes: list[Outcome]) -> str:
    """**reproduced** if every check is True, **not reproduced** if any is False,
    **inconclusive** otherwise (and with no checks)."""
    if not outcomes:
        return INCONCLUSIVE
    if any(o is False for o in outcomes):
        return NOT_REPRODUCED
    if all(o is True for o in outcomes):
        return REPRODUCED
    return INCONCLUSIVE


#: the rules without a threshold of their own (the near-optimal one: pipelines.stats.NEAR_OPTIMAL)
ABOVE_ZERO, BELOW_ZERO = Sign(True), Sign(False)
NEAR_OPTIMUM = NearOptimal()
ABOVE_OTHER = AboveOther()
