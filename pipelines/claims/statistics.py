"""What a check computes from the runs it reads: one estimate with its 95% interval (and, for
some rules, a reference: an optimum, another estimate); and, per condition run with both ADAPT
objectives, their difference (:func:`objective_differences`)."""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from pipelines.claims.rules import ABOVE_ZERO, BELOW_ZERO, Reference, fmt
from pipelines.claims.tables import (
    ADAPT_LABELS,
    AUC,
    FINAL,
    OnCurve,
    Runs,
    Study,
    Tables,
    Value,
    select,
)
from pipelines.stats import Estimate, binomial_ci, diff_ci, mean_ci, paired_diff_ci

NO_ESTIMATE = Estimate(np.nan, np.nan, np.nan, 0)


@dataclass(frozen=True)
class Measurement:
    estimate: Estimate
    text: str
    reference: Reference = None


class Statistic(ABC):
    """Computes one estimate from the tables; :attr:`what` says what it is in the rule column."""

    @property
    @abstractmethod
    def what(self) -> str: ...

    @abstractmethod
    def measure(self, tables: Tables) -> Measurement: ...

    def sources(self) -> list[Runs | Study]:
        """The runs or studies it reads."""
        return [v for v in vars(self).values() if isinstance(v, (Runs, Study))]

    def but(self, where: Mapping[str, str]) -> Statistic:
        """The same statistic on runs with more config values (see :meth:`Runs.but`)."""
        changes = {k: v.but(where) for k, v in vars(self).items() if isinstance(v, Runs)}
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class Difference(Statistic):
    """mean(value of ``a``) − mean(value of ``b``), independent samples, bootstrap CI."""

    a: Runs
    b: Runs
    value: Value = AUC

    @property
    def what(self) -> str:
        return f"{self.value.what}, {self.a.title} − {self.b.title} (bootstrap CI)"

    def measure(self, tables: Tables) -> Measurement:
        a, a_name = self.a.values(tables, self.value)
        b, b_name = self.b.values(tables, self.value)
        d = diff_ci(a, b)
        means = f"{a_name} {mean_ci(a).text()}, {b_name} {mean_ci(b).text()}"
        return Measurement(d, f"{self.value.what}, {a_name} − {b_name} = {d.text()} ({means})")


@dataclass(frozen=True)
class Change(Statistic):
    """Per run, the last value of ``metric`` minus the first; paired bootstrap CI."""

    runs: Runs
    metric: str
    name: str

    @property
    def what(self) -> str:
        return f"{self.name} at the last epoch − at the first, paired per run (bootstrap CI)"

    def measure(self, tables: Tables) -> Measurement:
        last, _ = self.runs.values(tables, OnCurve("last", metric=self.metric))
        first, _ = self.runs.values(tables, OnCurve("first", metric=self.metric, first=True))
        d = paired_diff_ci(last, first) if len(first) else NO_ESTIMATE
        return Measurement(d, f"{self.name}, last − first epoch {d.text()}")


@dataclass(frozen=True)
class Mean(Statistic):
    """The mean of ``value`` over the runs (bootstrap CI), against their env's optimum."""

    runs: Runs
    value: Value = FINAL

    def measure(self, tables: Tables) -> Measurement:
        values, _ = self.runs.values(tables, self.value)
        m = mean_ci(values)
        return Measurement(m, f"{self.value.what} {m.text()}", self.runs.optimum(tables))

    @property
    def what(self) -> str:
        return f"{self.value.what} (bootstrap CI of the mean)"


@dataclass(frozen=True)
class Successes(Statistic):
    """The share of runs ending optimal (final greedy return near-optimal), exact binomial CI."""

    runs: Runs

    @property
    def what(self) -> str:
        return "runs ending optimal (final greedy return near-optimal), exact binomial CI [lo, hi]"

    def measure(self, tables: Tables) -> Measurement:
        chosen = select(tables.runs(self.runs.group), self.runs.conditions())
        k, n = int(chosen["near_optimal"].fillna(False).astype(bool).sum()), len(chosen)
        rate = binomial_ci(k, n)
        text = (
            f"{k}/{n} end optimal, 95% CI [{fmt(rate.low)}, {fmt(rate.high)}]" if n else "no runs"
        )
        return Measurement(rate, text)


def _share(trials: pd.DataFrame) -> tuple[Estimate, str]:
    k, n = int(trials["near_optimal"].sum()), len(trials)
    rate = binomial_ci(k, n)
    return rate, f"{k}/{n} trials near-optimal, CI [{fmt(rate.low)}, {fmt(rate.high)}]"


@dataclass(frozen=True)
class Share(Statistic):
    """The share of a study's trials that are near-optimal, exact binomial CI [lo, hi]; with
    ``versus``, against that study's share."""

    study: Study
    versus: Study | None = None

    @property
    def what(self) -> str:
        other = " against the other study's" if self.versus else ""
        return f"share of near-optimal trials, exact binomial CI [lo, hi]{other}"

    def measure(self, tables: Tables) -> Measurement:
        rate, text = _share(self.study.trials(tables))
        if self.versus is None:
            return Measurement(rate, text)
        other, other_text = _share(self.versus.trials(tables))
        return Measurement(rate, f"{text}; {self.versus.title} {other_text}", other)


@dataclass(frozen=True)
class Split:
    """Trials by ``column``: above the study's median (``median``), or inside [``low``,
    ``high``] (``below``: under ``high``) against the rest."""

    column: str
    low: float = -np.inf
    high: float = np.inf
    median: bool = False
    name: str = ""

    def sides(self, trials: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
        if self.median:
            medians = trials.groupby("study")[self.column].transform("median")
            inside = trials[self.column] > medians
        else:
            inside = trials[self.column].between(self.low, self.high, inclusive="both")
            if np.isinf(self.low):
                inside = trials[self.column] < self.high
        return trials[inside]["value"].to_numpy(), trials[~inside]["value"].to_numpy()


@dataclass(frozen=True)
class TrialDifference(Statistic):
    """Mean trial value on one side of ``split`` − on the other, bootstrap CI."""

    study: Study
    split: Split
    what = property(lambda self: f"mean trial value, {self.split.name} (bootstrap CI)")

    def measure(self, tables: Tables) -> Measurement:
        inside, outside = self.split.sides(self.study.trials(tables))
        d = diff_ci(inside, outside)
        sizes = f"{len(inside)} trials vs {len(outside)}"
        return Measurement(d, f"mean trial value, {self.split.name}: {d.text()} ({sizes})")


def objective_differences(tables: Tables, groups: list[str]) -> pd.DataFrame:
    """Per condition run with both ADAPT objectives: mean area under the curve of each and
    consistent − printed with its 95% CI; ``differ`` when that CI excludes 0."""
    rows = []
    for group in groups:
        runs = tables.runs(group)
        if runs is None or not set(ADAPT_LABELS) <= set(runs["label"]):
            continue
        adapt = runs[runs["label"].isin(ADAPT_LABELS)]
        columns = list(
            runs.columns[list(runs.columns).index("label") + 1 : list(runs.columns).index("seed")]
        )
        columns = [
            c for c in columns if c != "algorithm.objective" and adapt[c].astype(str).nunique() > 1
        ]
        # keys that only follow the protocol (its env, budget, data handling) or the env (its
        # map, n, budget) add nothing
        for anchor in ("protocol.name", "env.id"):
            if anchor in columns:
                columns = [
                    c
                    for c in columns
                    if c == anchor or adapt.groupby(anchor)[c].nunique(dropna=False).max() > 1
                ]
        cells = adapt.groupby(columns, dropna=False, sort=True) if columns else [((), adapt)]
        for key, cell in cells:
            key = key if isinstance(key, tuple) else (key,)
            ok = cell[cell["status"] == "FINISHED"]
            consistent = ok[ok["label"] == "adapt-consistent"]["auc"]
            printed = ok[ok["label"] == "adapt-printed"]["auc"]
            d = diff_ci(consistent, printed)
            rows.append(
                {
                    "group": group,
                    "condition": ", ".join(f"{c}={v}" for c, v in zip(columns, key, strict=True))
                    or "-",
                    "printed": mean_ci(printed).text(),
                    "consistent": mean_ci(consistent).text(),
                    "difference": d.text(),
                    "differ": ABOVE_ZERO.decide(d) is True or BELOW_ZERO.decide(d) is True,
                }
            )
    return pd.DataFrame(rows)

