"""Which runs a claim's check reads and which value of each: the tables under ``results/``
(:class:`Tables`), a run group's runs (:class:`Runs`), a contour figure's Optuna trials
(:class:`Study`) and a number per run (:class:`Value`). Nothing here knows a thesis figure."""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from adapt.run import names
from pipelines.export import PACKED, RESULTS, primary_metric, read_curves, runs_table
from pipelines.stats import area_under_curve, near_optimal_threshold

#: the ADAPT objectives (``algorithm.objective``) and their labels
OBJECTIVES = ("printed", "consistent")
ADAPT_LABELS = tuple(f"adapt-{o}" for o in OBJECTIVES)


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

