"""The thesis' claims as data (``reports/claims.md``).

A claim is a list of *checks*. A check names which runs it reads (:class:`Runs`: a run group,
a label, config values; :class:`Study`: Optuna trials), which statistic it computes from them
(:class:`Difference`, :class:`Mean`, :class:`Successes`, …: an estimate with its 95% interval)
and which rule decides it (:mod:`pipelines.rules`: each holds its threshold once and writes its
own sentence). Its outcome is supported (True), contradicted (False) or undecided (None).

A verdict is taken per ADAPT objective (printed / consistent J; checks whose runs are not
ADAPT's count for both) and, for Deep Sea, per protocol (``protocol.name``: *text*, Algorithms
5/6 on bsuite's Deep Sea; *thesis code*, the published code's Deep Sea and algorithms):
**reproduced** if every check is True, **not reproduced** if any is False, **inconclusive**
otherwise (also when data are missing); **not run** for a protocol no check used, and for an
objective none of a protocol's checks used while another protocol's did (claim 6: the thesis
code's ADAPT is the printed J, so it has no consistent-J sweep).
Thresholds are fixed in the rules, before looking at any result; none is tuned to a number.

The rules:

{rules}
"""

from __future__ import annotations

import dataclasses
import textwrap
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from adapt.run import names
from pipelines.export import PACKED, RESULTS, primary_metric, read_curves, runs_table
from pipelines.rules import (
    ABOVE_OTHER,
    ABOVE_ZERO,
    BELOW_ZERO,
    FAILS,
    FORTY,
    INCONCLUSIVE,
    INCONSISTENTLY,
    MAJORITY,
    MOSTLY,
    NEAR_OPTIMUM,
    NOT_REPRODUCED,
    NOT_RUN,
    RARELY,
    REPRODUCED,
    SIXTY,
    Between,
    Bound,
    Not,
    Outcome,
    Reference,
    Rule,
    fmt,
    verdict,
)
from pipelines.stats import (
    Estimate,
    area_under_curve,
    binomial_ci,
    diff_ci,
    mean_ci,
    near_optimal_threshold,
    paired_diff_ci,
)

__all__ = ["INCONCLUSIVE", "NOT_REPRODUCED", "NOT_RUN", "REPRODUCED", "verdict"]

OBJECTIVES = ("printed", "consistent")
#: the gymnasium envs of the thesis' baseline figures (their titles: :func:`env_title`)
ENVS = ("FrozenLake-v1", "CliffWalking-v1", "Taxi-v4")
NO_ESTIMATE = Estimate(np.nan, np.nan, np.nan, 0)


def protocols() -> dict[str, str]:
    """``protocol.name`` → how checks and verdicts name it (``protocol.title``)."""
    return names.protocol_titles()


def env_title(env_id: str) -> str:
    """``Frozen Lake``: the env config's ``names.env_title``."""
    return names.env_titles()[env_id]


def label_text(label: str) -> str:
    """``ADAPT-printed``, ``Counting (true model)``: how a check names a ``label``."""
    return names.labels()[label].short


def objective_of(label: str | None) -> str:
    """``adapt-printed`` → ``printed``; any other label (or none) → ``all``."""
    return label.split("-", 1)[1] if label and label.startswith("adapt-") else "all"


# --- the tables -----------------------------------------------------------------------------


class Tables:
    """The groups' tables under ``results/``, loaded on first use (None when absent)."""

    def __init__(self, root: Path = RESULTS) -> None:
        self.root = root
        self._curves: dict[str, pd.DataFrame | None] = {}
        self._runs: dict[str, pd.DataFrame | None] = {}

    def curves(self, group: str) -> pd.DataFrame | None:
        if group not in self._curves:
            path = self.root / group / PACKED
            self._curves[group] = read_curves(group, self.root) if path.exists() else None
        return self._curves[group]

    def runs(self, group: str) -> pd.DataFrame | None:
        if group not in self._runs:
            curves = self.curves(group)
            self._runs[group] = None if curves is None else runs_table(curves)
        return self._runs[group]

    def trials(self, figure: str) -> pd.DataFrame | None:
        """The Optuna trials of a contour figure (``results/<figure>/trials.csv``): COMPLETE
        ones, with ``near_optimal`` (value within 10% of its study's env optimum) and
        ``protocol`` ("text" in tables written before it was a column: those sweeps all ran
        Algorithms 5/6 on a randomised bsuite Deep Sea)."""
        path = self.root / figure / "trials.csv"
        if not path.exists():
            return None
        table = pd.read_csv(path)
        table = table[table["state"] == "COMPLETE"].copy()
        if "protocol" not in table:
            table["protocol"] = "text"
        table["near_optimal"] = table["value"] >= table["optimal_return"].map(
            near_optimal_threshold
        )
        return table


def select(table: pd.DataFrame, where: Mapping[str, object]) -> pd.DataFrame:
    """The rows whose ``column`` equals ``value`` for every item of ``where`` (none if the table
    lacks a column: e.g. Deep Sea runs exported before ``protocol.name`` existed)."""
    mask = np.ones(len(table), dtype=bool)
    for column, value in where.items():
        if column not in table:
            return table.iloc[0:0]
        mask &= table[column].astype(str).to_numpy() == str(value)
    return table[mask]


# --- which runs, which value of each ----------------------------------------------------------


class Value(ABC):
    """A number per run, from the runs table or from the run's curve."""

    what: str

    @abstractmethod
    def of(self, tables: Tables, group: str, run_ids: list[str]) -> np.ndarray:
        """The value of each run in ``run_ids`` (in that order)."""


@dataclass(frozen=True)
class Column(Value):
    """A runs-table column: ``auc`` (area under the primary metric's curve), ``final``."""

    column: str
    what: str

    def of(self, tables: Tables, group: str, run_ids: list[str]) -> np.ndarray:
        runs = tables.runs(group).set_index("run_id")
        return runs.loc[run_ids, self.column].to_numpy(dtype=float)


@dataclass(frozen=True)
class OnCurve(Value):
    """A function of the run's curve of ``metric`` (default: the primary metric) up to
    ``until``: the area under it (``area``), else its last (or, ``first``, first) value."""

    what: str
    until: float = np.inf
    metric: str | None = None
    area: bool = False
    first: bool = False

    def of(self, tables: Tables, group: str, run_ids: list[str]) -> np.ndarray:
        curves = tables.curves(group)
        metric = self.metric or primary_metric(curves)
        chosen = curves[curves["run_id"].isin(run_ids) & (curves["step"] <= self.until)]
        by_run = dict(tuple(chosen.groupby("run_id")))
        return np.array([self._value(by_run.get(r), metric) for r in run_ids])

    def _value(self, run: pd.DataFrame | None, metric: str) -> float:
        series = run[["step", metric]].dropna() if run is not None else pd.DataFrame()
        if not len(series):
            return np.nan
        if self.area:
            return area_under_curve(series["step"], series[metric])
        return float(series[metric].iloc[0 if self.first else -1])


AUC = Column("auc", "mean reward over epochs")
FINAL = Column("final", "final reward")


@dataclass(frozen=True)
class Best:
    """Of the values of ``column`` among the runs (those in ``among``; ≥ ``at_least``; <
    ``below``; the ``largest``; all but the largest with ``others``), the one whose runs have
    the highest mean value (chosen on the data, then named in the check)."""

    column: str
    among: tuple[str, ...] = ()
    at_least: float | None = None
    below: float | None = None
    largest: bool = False
    others: bool = False

    def candidates(self, values: list[str]) -> list[str]:
        ordered = sorted(set(values), key=lambda v: float(v) if _numeric(v) else v)
        if self.among:
            return [v for v in self.among if v in ordered]
        if self.largest or self.others:
            return ordered[-1:] if self.largest else ordered[:-1]
        low = -np.inf if self.at_least is None else self.at_least
        high = np.inf if self.below is None else self.below
        return [v for v in ordered if low <= float(v) < high]

    @property
    def what(self) -> str:
        short = self.column.rsplit(".", 1)[-1]
        if self.largest:
            return f"largest {short}"
        if self.others:
            return f"best other {short}"
        if self.at_least is not None:
            return f"best {short} ≥ {self.at_least:g}"
        if self.below is not None:
            return f"best {short} < {self.below:g}"
        return f"best {short} of {', '.join(self.among)}"


def _numeric(value: str) -> bool:
    try:
        float(value)
    except ValueError:
        return False
    return True


@dataclass(frozen=True)
class Runs:
    """The FINISHED runs of run group ``group`` with ``label`` and the config values ``where``;
    with ``best``, those of its best value. ``name`` is how checks name them."""

    group: str
    label: str | None = None
    where: tuple[tuple[str, str], ...] = ()
    best: Best | None = None
    name: str = ""

    def but(self, where: Mapping[str, str], name: str | None = None) -> Runs:
        """These runs with more (or other) config values (and another name)."""
        merged = tuple((dict(self.where) | dict(where)).items())
        return dataclasses.replace(self, where=merged, name=self.name if name is None else name)

    @property
    def title(self) -> str:
        return self.name or (self.best.what if self.best else label_text(self.label or ""))

    @property
    def protocol(self) -> str:
        return dict(self.where).get("protocol.name", "all")

    def conditions(self) -> dict[str, str]:
        return dict(self.where) | ({"label": self.label} if self.label else {})

    def chosen(self, tables: Tables, value: Value) -> tuple[list[str], str]:
        """The run ids, and the best value picked (``""`` without ``best``)."""
        runs = select(tables.runs(self.group), self.conditions())
        runs = runs[runs["status"] == "FINISHED"].sort_values("run_id")
        if self.best is None:
            return runs["run_id"].tolist(), ""
        column = runs[self.best.column].astype(str)
        means = {
            v: np.nanmean(value.of(tables, self.group, runs[column == v]["run_id"].tolist()))
            for v in self.best.candidates(column.tolist())
        }
        if not means:
            return [], ""
        pick = max(means, key=lambda v: means[v] if np.isfinite(means[v]) else -np.inf)
        short = self.best.column.rsplit(".", 1)[-1]
        named = label_text(pick) if self.best.column == "label" else f"{short} {pick}"
        return runs[column == pick]["run_id"].tolist(), named

    def values(self, tables: Tables, value: Value) -> tuple[np.ndarray, str]:
        """Each chosen run's ``value``, and how to name the choice (``Runs.title`` and pick)."""
        run_ids, pick = self.chosen(tables, value)
        named = f"{self.title} ({pick})" if pick else self.title
        return value.of(tables, self.group, run_ids), named

    def optimum(self, tables: Tables) -> float:
        """The optimal return of these runs' env (NaN unless it is one number)."""
        values = select(tables.runs(self.group), dict(self.where))["optimal_return"]
        values = values.dropna().unique()
        return float(values[0]) if len(values) == 1 else np.nan


@dataclass(frozen=True)
class Study:
    """The COMPLETE Optuna trials of one study kind: ``panel`` ("Counting" or "ADAPT" with its
    ``objective``) and ``protocol``, pooled over the contour ``figures``."""

    figures: tuple[str, ...]
    panel: str
    objective: str = "-"
    protocol: str = "text"

    @property
    def label(self) -> str:
        return f"adapt-{self.objective.split()[0]}" if self.panel == "ADAPT" else "counting"

    @property
    def title(self) -> str:
        return label_text(self.label)

    def trials(self, tables: Tables) -> pd.DataFrame:
        pooled = pd.concat([tables.trials(f) for f in self.figures])
        pooled = pooled.drop_duplicates(["study", "number"])
        mine = pooled["panel"].str.startswith(self.panel) & (pooled["protocol"] == self.protocol)
        chosen = pooled[mine]
        return chosen[chosen["objective"] == self.objective] if self.panel == "ADAPT" else chosen


# --- statistics: an estimate (and a reference for the rule) from the runs --------------------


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


# --- checks, results, claims ------------------------------------------------------------------


@dataclass(frozen=True)
class Check:
    """``question``, answered by ``rule`` on ``statistic``; with ``each``, one check per value
    of that config key in the runs' table (``{each}`` in the question: the value)."""

    question: str
    statistic: Statistic
    rule: Rule
    each: str | None = None

    def expand(self, tables: Tables) -> list[Check]:
        if self.each is None:
            return [self]
        source = self.statistic.sources()[0]
        values = sorted(set(tables.runs(source.group)[self.each].astype(str)), key=float)
        return [
            Check(
                self.question.replace("{each}", f"{int(float(v)):,}"),
                self.statistic.but({self.each: v}),
                self.rule,
            )
            for v in values
        ]

    @property
    def objective(self) -> str:
        found = {objective_of(s.label) for s in self.statistic.sources()} - {"all"}
        return found.pop() if len(found) == 1 else "all"

    @property
    def protocol(self) -> str:
        found = {s.protocol for s in self.statistic.sources()} - {"all"}
        return protocols()[found.pop()] if len(found) == 1 else "all"

    def decide(self, tables: Tables) -> Decided:
        measured = self.statistic.measure(tables)
        against = self.rule.against(measured.reference)
        text = f"{self.question}? {measured.text}" + (f" {against}" if against else "")
        outcome = self.rule.decide(measured.estimate, measured.reference)
        return Decided(text, outcome, self.objective, self.protocol)


@dataclass
class Decided:
    """A check's text and outcome, and the verdict scopes it counts in."""

    text: str
    outcome: Outcome
    objective: str = "all"  # printed | consistent | all
    protocol: str = "all"  # Deep Sea: a protocol title | all


def scope_name(protocol: str = "all", objective: str = "all") -> str:
    """A verdict's key: "text, printed J", "printed J", "thesis code" or "all"."""
    parts = [protocol] if protocol != "all" else []
    parts += [f"{objective} J"] if objective != "all" else []
    return ", ".join(parts) or "all"


@dataclass
class Result:
    checks: list[Decided] = field(default_factory=list)
    seeds: set[int] = field(default_factory=set)
    trials: str = ""  # contour claims: "<k> trials × <s> seed(s) per study"
    missing: list[str] = field(default_factory=list)

    def add(self, text: str, outcome: Outcome, objective: str = "all", protocol: str = "all"):
        self.checks.append(Decided(text, outcome, objective, protocol))

    def verdicts(self, by_protocol: bool = False, by_objective: bool = True) -> dict[str, str]:
        """Verdict per scope (:func:`scope_name`): per objective by default, e.g. {"printed J":
        ..., "consistent J": ...}; per protocol × objective for Deep Sea."""
        scopes = list(protocols().values()) if by_protocol else ["all"]
        objectives = list(OBJECTIVES) if by_objective else ["all"]
        return {scope_name(p, o): self._verdict(p, o) for p in scopes for o in objectives}

    def _verdict(self, protocol: str, objective: str) -> str:
        def under(check: Decided) -> bool:
            return protocol == "all" or check.protocol in (protocol, "all")

        if protocol != "all" and self.checks:
            if not any(under(c) for c in self.checks):
                return NOT_RUN  # no check under this protocol
            own = [c for c in self.checks if c.objective == objective]
            if own and not any(under(c) for c in own):
                return NOT_RUN  # e.g. claim 6: the thesis code has no consistent-J sweep
        outcomes = [
            c.outcome
            for c in self.checks
            if under(c) and (objective == "all" or c.objective in (objective, "all"))
        ]
        return INCONCLUSIVE if self.missing and not outcomes else verdict(outcomes)


def _spans(values: set[int]) -> str:
    return "–".join(str(v) for v in sorted({min(values), max(values)}))


@dataclass(frozen=True)
class Claim:
    """A thesis claim: its words, the thesis' quote, and its checks. ``note`` adds to the rule
    column what no rule says (budgets, scopes); the thresholds come from the checks' rules."""

    number: int
    figures: str
    words: str
    quote: str
    checks: tuple[Check, ...]
    note: str = ""
    by_protocol: bool = False  # Deep Sea: a verdict per protocol
    by_objective: bool = True  # a verdict per ADAPT objective

    @property
    def rule(self) -> str:
        """The rule column: each (statistic, rule) pair once, then the note."""
        seen: dict[str, None] = {}
        for check in self.checks:
            seen.setdefault(f"{check.statistic.what}: {check.rule.condition}")
        return "; ".join([*seen, *([self.note] if self.note else [])]) + "."

    def verdicts(self, result: Result) -> dict[str, str]:
        return result.verdicts(self.by_protocol, self.by_objective)

    def evaluate(self, tables: Tables) -> Result:
        """Every check decided, if every table it reads exists (else the missing ones named);
        a protocol with no runs or studies at all in those tables is not run."""
        result = Result()
        sources = [s for c in self.checks for s in c.statistic.sources()]
        groups = sorted({s.group for s in sources if isinstance(s, Runs)})
        figures = sorted({f for s in sources if isinstance(s, Study) for f in s.figures})
        result.missing = [f"no table results/{g}/" for g in groups if tables.runs(g) is None]
        result.missing += [
            f"no table results/{f}/trials.csv" for f in figures if tables.trials(f) is None
        ]
        if result.missing:
            return result
        for group in groups:
            result.seeds |= {int(s) for s in tables.runs(group)["seed"]}
        if figures:
            trials = [tables.trials(f) for f in figures]
            counts = {n for t in trials for n in t.groupby("study").size()}
            seeds = {int(s) for t in trials for s in t["seeds"]}
            if counts:
                result.trials = (
                    f"{_spans(counts)} complete trials × {_spans(seeds)} seed(s) per study"
                )
        absent = set(protocols()) - self._protocols_present(tables, groups, figures)
        for check in self.checks:
            skipped = sorted({s.protocol for s in check.statistic.sources()} & absent)
            for name in skipped:
                text = f"no {protocols()[name]} runs or studies in the tables"
                result.missing += [] if text in result.missing else [text]
            if not skipped:
                result.checks += [c.decide(tables) for c in check.expand(tables)]
        return result

    @staticmethod
    def _protocols_present(tables: Tables, groups: list[str], figures: list[str]) -> set[str]:
        found = {p for f in figures for p in tables.trials(f)["protocol"].astype(str)}
        for group in groups:
            runs = tables.runs(group)
            found |= set(runs["protocol.name"].astype(str)) if "protocol.name" in runs else set()
        return found


# --- the claims -----------------------------------------------------------------------------

SAMPLE_GROUPS = {"fig4_03": "FrozenLake-v1", "fig4_04": "CliffWalking-v1", "fig4_05": "Taxi-v4"}
LR_GROUPS = {"fig4_06": "FrozenLake-v1", "fig4_07": "CliffWalking-v1", "fig4_08": "Taxi-v4"}
ONLINE_GROUPS = {"fig4_10": "FrozenLake-v1", "fig4_11": "CliffWalking-v1", "fig4_12": "Taxi-v4"}
OTHERS = ("counting", "ppo", "a2c", "reinforce")
ADAPT_LABELS = tuple(f"adapt-{o}" for o in OBJECTIVES)
DEEP_SEA_GROUPS = {"fig4_27": 9, "fig4_28": 10, "fig4_31": 11, "fig4_32": 12}
#: Deep Sea contour figures: N → (Counting figure, ADAPT figure)
DEEP_SEA_CONTOURS = {
    5: ("fig4_14", "fig4_15"),
    6: ("fig4_16", "fig4_17"),
    7: ("fig4_18", "fig4_22"),
    8: ("fig4_19", "fig4_23"),
    9: ("fig4_20", "fig4_24"),
    10: ("fig4_21", "fig4_25"),
}
#: the studies of each protocol's Deep Sea contour sweeps: (panel, objective); the thesis
#: code's ADAPT is the printed J, so it has no consistent-J study
CONTOUR_STUDIES = {
    "text": (("Counting", "-"), ("ADAPT", "printed J"), ("ADAPT", "consistent J")),
    "thesis_code": (("Counting", "-"), ("ADAPT", "printed J")),
}


def _optimizer_checks() -> list[Check]:
    checks = []
    for group, labels in (("fig4_01", ADAPT_LABELS), ("fig4_02", ("counting",))):
        for env in ENVS:
            for label in labels:
                runs = Runs(group, label, (("env.id", env),))
                adam = runs.but({"optimizer._target_": "torch.optim.Adam"}, "Adam")
                sgd = runs.but({"optimizer._target_": "torch.optim.SGD"}, "SGD")
                exception = label == "counting" and env == "CliffWalking-v1"
                question = "Adam does not beat SGD" if exception else "Adam beats SGD"
                checks.append(
                    Check(
                        f"{label_text(label)}, {env_title(env)}: {question}",
                        Difference(adam, sgd),
                        Not(ABOVE_ZERO) if exception else ABOVE_ZERO,
                    )
                )
    return checks


def _sample_efficiency_checks() -> list[Check]:
    checks = []
    early = OnCurve("mean reward over epochs 0–200", until=200, area=True)
    for group, env in SAMPLE_GROUPS.items():
        counting = Runs(group, "counting")
        for label in ADAPT_LABELS:
            adapt = Runs(group, label)
            where = f"{env_title(env)} {{each}} steps: {label_text(label)}"
            checks.append(
                Check(
                    f"{where} improves faster than Counting",
                    Difference(adapt, counting, early),
                    ABOVE_ZERO,
                    each="total_timesteps",
                )
            )
            if env == "FrozenLake-v1":
                checks.append(
                    Check(
                        f"{where} near-optimal at epoch 200",
                        Mean(adapt, OnCurve("reward at epoch 200", until=200)),
                        NEAR_OPTIMUM,
                        each="total_timesteps",
                    )
                )
    return checks


def _learning_rate_checks() -> list[Check]:
    checks = []
    for group, env in LR_GROUPS.items():
        for label in (*ADAPT_LABELS, "counting"):
            where = f"{env_title(env)}, {label_text(label)}"
            if env == "Taxi-v4":
                near_one = Runs(group, label, best=Best("optimizer.lr", largest=True))
                others = Runs(group, label, best=Best("optimizer.lr", others=True))
                checks.append(
                    Check(
                        f"{where}: the rate near 1 hurts", Difference(near_one, others), BELOW_ZERO
                    )
                )
            else:
                large = Runs(group, label, best=Best("optimizer.lr", at_least=0.1))
                small = Runs(group, label, best=Best("optimizer.lr", below=0.1))
                checks.append(
                    Check(f"{where}: large rates best", Difference(large, small), ABOVE_ZERO)
                )
    return checks


def _online_checks() -> list[Check]:
    checks = []
    for group, env in ONLINE_GROUPS.items():
        best_other = Runs(group, best=Best("label", among=OTHERS), name="best other")
        for label in ADAPT_LABELS:
            checks.append(
                Check(
                    f"{env_title(env)}: {label_text(label)} most sample-efficient",
                    Difference(Runs(group, label), best_other),
                    ABOVE_ZERO,
                )
            )
        checks.append(
            Check(
                f"{env_title(env)}: A2C ends near-optimal", Mean(Runs(group, "a2c")), NEAR_OPTIMUM
            )
        )
        checks.append(
            Check(
                f"{env_title(env)}: PPO not optimal in the budget",
                Mean(Runs(group, "ppo")),
                Not(NEAR_OPTIMUM),
            )
        )
    return checks


def _contour_frozenlake_checks() -> list[Check]:
    counting = Study(("fig4_09",), "Counting")
    checks = []
    for objective in OBJECTIVES:
        adapt = Study(("fig4_09",), "ADAPT", f"{objective} J")
        checks.append(
            Check(
                f"{env_title('FrozenLake-v1')}, 1,000 steps: {adapt.title} {MAJORITY.claim}",
                Share(adapt),
                MAJORITY,
            )
        )
        checks.append(
            Check(
                f"{adapt.title} near-optimal in a larger share of the space than Counting",
                Share(adapt, counting),
                ABOVE_OTHER,
            )
        )
    return checks


def _contour_deep_sea_checks() -> list[Check]:
    pooled = tuple(sorted({f for pair in DEEP_SEA_CONTOURS.values() for f in pair}))
    checks = []
    for protocol, studies in CONTOUR_STUDIES.items():
        name = protocols()[protocol]
        for panel, objective in studies:
            study = Study(pooled, panel, objective, protocol)
            epochs = Split(
                "algorithm.epochs", median=True, name="epochs above − below the study's median"
            )
            batches = Split("algorithm.batch_size", 3000, 4000, name="batch 3,000–4,000 − others")
            checks += [
                Check(
                    f"N=5–10, {name}, {study.title}: more epochs per batch help",
                    TrialDifference(study, epochs),
                    ABOVE_ZERO,
                ),
                Check(
                    f"N=5–10, {name}, {study.title}: batches of 3,000–4,000 preferred",
                    TrialDifference(study, batches),
                    ABOVE_ZERO,
                ),
            ]
        counting10 = Study((DEEP_SEA_CONTOURS[10][0],), "Counting", protocol=protocol)
        checks.append(
            Check(f"N=10, {name}: Counting has no good setting", Share(counting10), RARELY)
        )
        for panel, objective in studies[1:]:
            adapt10 = Study((DEEP_SEA_CONTOURS[10][1],), panel, objective, protocol)
            checks.append(
                Check(
                    f"N=10, {name}: {adapt10.title} declines more gradually (keeps a larger share "
                    "of good settings than Counting)",
                    Share(adapt10, counting10),
                    ABOVE_OTHER,
                )
            )
    return checks


def _deep_sea_checks(
    group: str, rules: list[tuple[str, Rule]], protocol_names: tuple[str, ...] | None = None
) -> list[Check]:
    """One check per protocol × (label, rule) on the runs of ``group``."""
    n = DEEP_SEA_GROUPS[group]
    return [
        Check(
            f"N={n}, {protocols()[protocol]}: {label_text(label)} {rule.claim}",
            Successes(Runs(group, label, (("protocol.name", protocol),))),
            rule,
        )
        for protocol in protocol_names or tuple(protocols())
        for label, rule in rules
    ]


def _river_swim_checks() -> list[Check]:
    asks = {
        label: ("converges to the optimum", NEAR_OPTIMUM) for label in (*ADAPT_LABELS, "counting")
    }
    asks |= {"ppo": ("does not converge", Not(NEAR_OPTIMUM)), "reinforce": ("fails", FAILS)}
    return [
        Check(f"{label_text(label)} {question}", Mean(Runs("fig4_34", label)), rule)
        for label, (question, rule) in asks.items()
    ]


def _temperature_offline_checks() -> list[Check]:
    checks = []
    for label in ADAPT_LABELS:
        for kernel in ("gaussian", "laplace", "cauchy"):
            for sine, suffix in (("False", "1"), ("True", "2")):
                runs = Runs(
                    "fig4_35", label, (("features.kernel", kernel), ("features.sine", sine))
                )
                for metric, what in (("train/objective", "J"), ("eval/return", "reward")):
                    checks.append(
                        Check(
                            f"{kernel}{suffix}, {label_text(label)}: {what} improves",
                            Change(runs, metric, what),
                            ABOVE_ZERO,
                        )
                    )
        base = Runs("fig4_37", label, (("optimizer.lr", "0.01"),), name="lr 0.01")
        for lr in ("0.001", "0.01"):
            checks.append(
                Check(
                    f"lr {lr}, {label_text(label)}: stable (reward improves)",
                    Change(base.but({"optimizer.lr": lr}), "eval/return", "reward"),
                    ABOVE_ZERO,
                )
            )
        for lr in ("0.1", "1.0"):
            other = base.but({"optimizer.lr": lr}, f"lr {lr}")
            checks.append(
                Check(
                    f"lr {lr}, {label_text(label)}: detrimental",
                    Difference(other, base, FINAL),
                    BELOW_ZERO,
                )
            )
    return checks


def _temperature_online_checks() -> list[Check]:
    within = OnCurve("reward at the last evaluation ≤ 10,000 steps", until=10_000)
    checks = [
        Check(
            f"{label_text(label)} near the optimum within 10,000 steps",
            Mean(Runs("fig4_40", label), within),
            NEAR_OPTIMUM,
        )
        for label in ADAPT_LABELS
    ]
    checks += [
        Check(
            f"{label_text(label)} not near the optimum at the end of its budget",
            Mean(Runs("fig4_40", label)),
            Not(NEAR_OPTIMUM),
        )
        for label in ("ppo", "a2c")
    ]
    return checks


def _temperature_contour_checks() -> list[Check]:
    small = Split("algorithm.batch_size", high=3000, name="batch < 3,000 − ≥ 3,000")
    return [
        Check(
            f"{label_text(f'adapt-{o}')}: batches under 3,000 hurt",
            TrialDifference(Study(("fig4_39",), "ADAPT", f"{o} J"), small),
            BELOW_ZERO,  # small − large below 0: small batches hurt
        )
        for o in OBJECTIVES
    ]


#: claim 14: the thesis' words on ADAPT at each N (§4.2.1), as success-count rules
THESIS_CODE_RULES = {
    "fig4_27": MOSTLY,  # "consistently converge … across all 10 runs"
    "fig4_28": MOSTLY,  # "This consistency holds true for ADAPT even when N … 10"
    "fig4_31": INCONSISTENTLY,  # "learn the optimal policy, albeit inconsistently"
    "fig4_32": SIXTY,  # "60% of the time"
}
FAILING = [(label, RARELY) for label in ("a2c", "reinforce", "counting")]

CLAIMS: list[Claim] = [
    Claim(
        1,
        "4.1, 4.2",
        "Adam beats SGD for both algorithms on all three tasks, except Counting on CliffWalking.",
        "Across all tasks, Adam consistently performs significantly better than stochastic "
        "gradient descent (SGD) in each environment. The notable exception to this trend is the "
        "Counting Algorithm in the Cliff Walking environment.",
        tuple(_optimizer_checks()),
        "per algorithm × task; the exception: Counting on CliffWalking",
    ),
    Claim(
        2,
        "4.3–4.5",
        "ADAPT improves faster than Counting at every dataset size; on FrozenLake it is "
        "near-optimal within 200 iterations even from 800 steps.",
        "We observe a significantly faster rate of improvement in the ADAPT algorithm versus the "
        "Counting Algorithm. … ADAPT exhibits rapid convergence to near-optimal performance within "
        "200 iterations, even in short time horizons (800 to 10,000 timesteps)",
        tuple(_sample_efficiency_checks()),
        "per task × dataset size; near-optimal at epoch 200: FrozenLake",
    ),
    Claim(
        3,
        "4.6–4.8",
        "Large learning rates are best on FrozenLake and CliffWalking; rates near 1 hurt a little "
        "on Taxi.",
        "the use of large learning rates may be optimal in the simplest settings. Indeed, this is "
        "what we observe … for the Frozen Lake and Cliff Walking environments. … (such as Taxi) "
        "we observe that using learning rates close to 1 has a marginally detrimental impact",
        tuple(_learning_rate_checks()),
        "the first for FrozenLake and CliffWalking, the second for Taxi; for ADAPT (each "
        "objective) and Counting",
    ),
    Claim(
        4,
        "4.9",
        "On FrozenLake with 1,000 steps ADAPT is optimal over a broad region of batch size × "
        "epochs, Counting only in narrow ones.",
        "ADAPT demonstrates remarkable robustness, achieving optimal policy performance across a "
        "broad range of hyperparameter combinations. In contrast, the counting algorithm exhibits "
        "highly localized areas of high performance",
        tuple(_contour_frozenlake_checks()),
        "Optuna trials (batch size × epochs), a trial's value being its mean final return",
    ),
    Claim(
        5,
        "4.10–4.12",
        "ADAPT is the most sample-efficient of the five on FrozenLake, CliffWalking and Taxi; A2C "
        "learns stably; PPO does not reach the optimum in the budget.",
        "ADAPT learns in the most sample efficient manner across each of the three tasks. … A2C "
        "learns the optimal policy in stable manner whilst PPO is unable to learn the optimal "
        "policy in the allocated time-frame.",
        tuple(_online_checks()),
        "per task; budgets (unstated in the thesis): FrozenLake 10,000, CliffWalking 20,000, "
        "Taxi 75,000 steps (full profile)",
    ),
    Claim(
        6,
        "4.14–4.25",
        "More epochs per batch help; Counting has no good setting at N = 10; ADAPT declines "
        "gradually with N; both prefer batches of 3,000–4,000.",
        "the model tends to perform better with a higher number of epochs per batch. … By N=10, "
        "it reaches a critical point where even increasing the batch size fails to yield good "
        "hyperparameters … ADAPT, while also affected, shows a more gradual decline.",
        tuple(_contour_deep_sea_checks()),
        "Optuna trials, N = 5–10 pooled per algorithm, and N = 10; per protocol (the thesis "
        "code's sweeps are Counting and ADAPT-printed)",
        by_protocol=True,
    ),
    Claim(
        7,
        "4.27, 4.28",
        "At N = 9 ADAPT and PPO end optimal in 10/10 runs; at N = 10 ADAPT still does and "
        "Counting fails.",
        "For N=9, both the ADAPT and PPO algorithms consistently converge to the optimal policy "
        "across all 10 runs … This consistency holds true for ADAPT even when N increases to 10. "
        "… the algorithm [Counting] fails to learn at all when N increases to 10",
        (
            *_deep_sea_checks("fig4_27", [*((a, MOSTLY) for a in ADAPT_LABELS), ("ppo", MOSTLY)]),
            *_deep_sea_checks(
                "fig4_28", [*((a, MOSTLY) for a in ADAPT_LABELS), ("counting", RARELY)]
            ),
        ),
        "'all runs' at N = 9 and 10, 'fails' (Counting) at N = 10; per protocol",
        by_protocol=True,
    ),
    Claim(
        8,
        "4.31, 4.32",
        "At N = 12 ADAPT ends optimal in 6/10 runs and PPO in 4/10; A2C, REINFORCE and Counting "
        "stay near zero.",
        "for N=12 (over 10 runs), the ADAPT algorithm is able to learn the optimal policy 60% of "
        "the time by the end of training whereas PPO learns optimal policy 40% of the time. In "
        "contrast, A2C, REINFORCE, and Counting algorithms fail to show any meaningful improvement",
        (
            *_deep_sea_checks("fig4_31", FAILING),
            *_deep_sea_checks(
                "fig4_32", [*((a, SIXTY) for a in ADAPT_LABELS), ("ppo", FORTY), *FAILING]
            ),
        ),
        "'near zero' at N = 11 and 12; per protocol",
        by_protocol=True,
    ),
    Claim(
        9,
        "4.34",
        "ADAPT and Counting converge to River Swim's optimum in 200,000 steps; PPO does not; "
        "REINFORCE fails.",
        "Both the ADAPT and Counting algorithms converge to the average reward of the optimal "
        "policy. PPO demonstrates rapid improvement but fails to reach optimality within the given "
        "time frame. … REINFORCE consistently fails to learn",
        tuple(_river_swim_checks()),
        "converges: ADAPT and Counting; does not: PPO; fails: REINFORCE",
    ),
    Claim(
        10,
        "4.35–4.38",
        "Every RFF variant improves J and reward; learning rates 0.001–0.01 are stable, 0.1 and 1 "
        "are not.",
        "The resulting curves demonstrate stable learning trajectories across all algorithms, with "
        "consistent improvements over time. … learning rates of 0.001 and 0.01 yield stable "
        "performance, while larger rates of 0.1 and 1 prove detrimental to learning stability.",
        tuple(_temperature_offline_checks()),
        "per RFF variant (J and reward) and per learning rate",
    ),
    Claim(
        11,
        "4.39",
        "On Temperature Control, batches under 3,000 steps hurt.",
        "batch size significantly impacts performance, with a notable drop for batches below 3000 "
        "samples.",
        tuple(_temperature_contour_checks()),
        "Optuna trials",
    ),
    Claim(
        12,
        "4.40",
        "ADAPT is near the optimum (−12.7) within 10,000 steps; PPO and A2C are not by 20,000.",
        "Although these algorithms appear to be on a path toward convergence, ADAPT is able to "
        "achieve near-optimal performance within 10,000 steps.",
        tuple(_temperature_online_checks()),
        "the optimum computed exactly (README)",
    ),
    Claim(
        13,
        "ours",
        "The printed and the consistent ADAPT objectives: where they differ, and which of claims "
        "1–12 hold under each. Testable part: the printed J cannot learn Deep Sea.",
        "(README: on Deep Sea, where no transition returns to the start, the printed J depends "
        "only on the first action's reward.)",
        tuple(c for g in DEEP_SEA_GROUPS for c in _deep_sea_checks(g, [("adapt-printed", RARELY)])),
        "ADAPT-printed on Deep Sea, every N, per protocol (claim 14 states the thesis' opposite "
        "for its code); the per-objective verdicts of claims 1–12 and the per-condition "
        "differences are listed below",
        by_protocol=True,
        by_objective=False,
    ),
    Claim(
        14,
        "ours; 4.27, 4.28, 4.31, 4.32",
        "The thesis' published code — protocol thesis_code: its Deep Sea, its ADAPT with the "
        "printed J — on its own Deep Sea at N = 9–12: ADAPT ends optimal in all runs at N = 9 "
        "and 10, inconsistently at N = 11, in 60% of runs at N = 12.",
        "For N=9, both the ADAPT and PPO algorithms consistently converge to the optimal policy "
        "across all 10 runs … This consistency holds true for ADAPT even when N increases to 10. "
        "… ADAPT and PPO algorithms demonstrate the ability to learn the optimal policy, albeit "
        "inconsistently. … for N=12 (over 10 runs), the ADAPT algorithm is able to learn the "
        "optimal policy 60% of the time",
        tuple(
            c
            for group, rule in THESIS_CODE_RULES.items()
            for c in _deep_sea_checks(group, [("adapt-printed", rule)], ("thesis_code",))
        ),
        "ADAPT-printed runs with protocol.name = thesis_code (Appendix A.5/A.6 settings); "
        "N = 9, 10 'all runs', N = 11 'inconsistently', N = 12 '60%'",
        by_objective=False,
    ),
]


def claim(number: int) -> Claim:
    return next(c for c in CLAIMS if c.number == number)


def rules_text() -> str:
    """Every rule the claims use, once, as it states itself, with the claims that use it."""
    used: dict[Rule, list[int]] = {}
    for c in CLAIMS:
        for check in c.checks:
            numbers = used.setdefault(check.rule, [])
            numbers += [] if c.number in numbers else [c.number]
    lines = []
    for rule, numbers in used.items():
        asks = f"{rule.claim}: " if isinstance(rule, (Bound, Between)) else ""
        which = f"claim{'s' if len(numbers) > 1 else ''} {', '.join(map(str, numbers))}"
        lines.append(f"* {asks}{rule.condition} ({which})")
    return "\n".join(textwrap.fill(line, 96, subsequent_indent="  ") for line in lines)


__doc__ = (__doc__ or "").replace("{rules}", rules_text())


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


__all__ += ["Between", "Bound"]
