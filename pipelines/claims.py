"""The thesis' claims and the rules that decide them, as code (``reports/claims.md``).

Every claim is a list of *checks*. A check compares measured numbers with 95% intervals and
has one of three outcomes: supported (True), contradicted (False) or undecided (None):

* "A beats B" (``better``): the bootstrap CI of mean(A) − mean(B) lies above 0 → True; it
  lies at or below 0 → False; otherwise None.
* "X is near-optimal" (``near_optimal``): the CI of the mean lies at or above the near-optimal
  threshold (optimum − 10%·|optimum|) → True; below it → False. ``not_near_optimal`` is the
  mirror image.
{count_rules}

A verdict is taken per ADAPT objective (printed / consistent J; checks that do not involve
ADAPT count for both) and, for Deep Sea, per protocol (``protocol.name``: *text*, Algorithms 5/6
on bsuite's Deep Sea; *thesis code*, the published code's Deep Sea and algorithms):
**reproduced** if every check is True, **not reproduced** if any is False, **inconclusive**
otherwise (also when data are missing); **not run** for a protocol no check used, and for an
objective none of a protocol's checks used while another protocol's did (claim 6: the thesis
code's ADAPT is the printed J, so it has no consistent-J sweep).
Thresholds are fixed here, before looking at any result; none is tuned to a number.
"""

from __future__ import annotations

import functools
import operator
import textwrap
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from adapt import names
from pipelines.export import RESULTS, primary_metric, read_curves, runs_table
from pipelines.stats import (
    Estimate,
    area_under_curve,
    binomial_ci,
    diff_ci,
    mean_ci,
    near_optimal_threshold,
    paired_diff_ci,
)

Outcome = bool | None
OBJECTIVES = ("printed", "consistent")
#: the gymnasium envs of the thesis' baseline figures (their titles: :func:`env_title`)
ENVS = ("FrozenLake-v1", "CliffWalking-v1", "Taxi-v4")


def protocols() -> dict[str, str]:
    """``protocol.name`` → how checks and verdicts name it (``protocol.title``)."""
    return names.protocol_titles()


def env_title(env_id: str) -> str:
    """``Frozen Lake``: the env config's ``names.env_title``."""
    return names.env_titles()[env_id]


def label_text(label: str) -> str:
    """``ADAPT-printed``, ``Counting (true model)``: how a check names a ``label``."""
    return names.labels()[label].short


def adapt_text(objective: str) -> str:
    """``ADAPT-printed``: how a check names ADAPT with ``objective``."""
    return label_text(f"adapt-{objective}")
REPRODUCED, NOT_REPRODUCED, INCONCLUSIVE = "reproduced", "not reproduced", "inconclusive"
NOT_RUN = "not run"  # a Deep Sea claim with no check under that protocol (or objective)


# --- check primitives (pure functions of numbers) -------------------------------------------


def better_outcome(d: Estimate) -> Outcome:
    if not (np.isfinite(d.low) and np.isfinite(d.high)):
        return None
    if d.low > 0:
        return True
    if d.high <= 0:
        return False
    return None


def worse_outcome(d: Estimate) -> Outcome:
    """The difference is negative (its CI below 0) → True; its CI at or above 0 → False."""
    if np.isfinite(d.high) and d.high < 0:
        return True
    if np.isfinite(d.low) and d.low >= 0:
        return False
    return None


def near_optimal_outcome(m: Estimate, optimum: float) -> Outcome:
    if not (np.isfinite(m.low) and np.isfinite(m.high) and np.isfinite(optimum)):
        return None
    threshold = near_optimal_threshold(optimum)
    if m.low >= threshold:
        return True
    if m.high < threshold:
        return False
    return None


def negate(outcome: Outcome) -> Outcome:
    return None if outcome is None else not outcome


@dataclass(frozen=True)
class RateRule:
    """A rule on a share k/n through its exact binomial CI [lo, hi]: each holds its thresholds
    once and states itself (:attr:`sentence`, in the rules above; :attr:`claim`, in a check)."""

    claim: str  # what a check asks of the runs, e.g. "ends optimal in (nearly) all runs"

    def outcome(self, rate: Estimate) -> Outcome:
        """True, False or None for the share ``rate``; no runs: None."""
        return None if rate.n == 0 else self._decide(rate)

    def _decide(self, rate: Estimate) -> Outcome:
        raise NotImplementedError


_OPS = {"<": operator.lt, ">": operator.gt}


@dataclass(frozen=True)
class Bound(RateRule):
    """Most runs: lo > ``true_at`` → True, hi < ``false_at`` → False; with ``few``, the mirror
    image: hi < ``true_at`` → True, lo > ``false_at`` → False."""

    true_at: float = 0.5
    false_at: float = 0.5
    few: bool = False

    def _sides(self) -> tuple[tuple[str, str], tuple[str, str]]:
        return (("hi", "<"), ("lo", ">")) if self.few else (("lo", ">"), ("hi", "<"))

    def _decide(self, rate: Estimate) -> Outcome:
        ends = {"lo": rate.low, "hi": rate.high}
        (true_end, true_op), (false_end, false_op) = self._sides()
        if _OPS[true_op](ends[true_end], self.true_at):
            return True
        return False if _OPS[false_op](ends[false_end], self.false_at) else None

    @property
    def true_side(self) -> str:
        """``lo > 0.5``: when the rule holds."""
        (end, op), _ = self._sides()
        return f"{end} {op} {self.true_at:g}"

    @property
    def false_side(self) -> str:
        """``hi < 0.9``: when it is contradicted."""
        _, (end, op) = self._sides()
        return f"{end} {op} {self.false_at:g}"

    @property
    def condition(self) -> str:
        """``lo > 0.5 (contradicted if hi < 0.9)``."""
        return f"{self.true_side} (contradicted if {self.false_side})"

    def sentence(self, name: str, thesis: str) -> str:
        return (
            f"``{name}`` (thesis: {thesis}) is True if {self.true_side} and False if "
            f"{self.false_side}"
        )


@dataclass(frozen=True)
class Between(RateRule):
    """Some runs, not all: True if ``floor`` < lo and hi < ``ceiling``; False if the thesis'
    share ``p`` lies outside [lo, hi] or, with no ``p``, if no run or every run succeeds."""

    p: float | None = None
    floor: float = 0.05
    ceiling: float = 0.95

    def _decide(self, rate: Estimate) -> Outcome:
        if (not rate.low <= self.p <= rate.high) if self.p is not None else rate.value in (0, 1):
            return False
        return True if rate.low > self.floor and rate.high < self.ceiling else None

    def band(self, joint: str = " and ") -> str:
        """``0.05 < lo and hi < 0.95``: neither always failing nor always succeeding."""
        return f"{self.floor:g} < lo{joint}hi < {self.ceiling:g}"

    def sentence(self, name: str, thesis: str) -> str:
        false = "p ∉ [lo, hi]" if self.p is not None else "no run or every run ends optimal"
        return (
            f"``{name}`` (thesis: {thesis}) is False if {false} and True if also "
            f"{self.band()} (the runs neither always fail nor always succeed)"
        )


#: the success-count rules of the Deep Sea claims (a run "ends optimal": near-optimal final)
MOSTLY = Bound("ends optimal in (nearly) all runs (thesis 10/10)", 0.5, 0.9)
RARELY = Bound("stays near zero (rarely ends optimal)", 0.5, 0.1, few=True)
INCONSISTENTLY = Between("ends optimal, albeit inconsistently")
#: the contour claims' "broad region": most of the searched space
MAJORITY = Bound("near-optimal over a broad region (most trials)", 0.5, 0.5)


def sometimes(p: float) -> Between:
    """``sometimes`` with the thesis' share ``p`` (6/10: 0.6)."""
    return Between(f"ends optimal in some runs (thesis {p:.0%})", p)


#: the thesis' "60% of the time" (ADAPT at N = 12) and PPO's 40%
SIXTY, FORTY = sometimes(0.6), sometimes(0.4)


def count_rules_text() -> str:
    """The success-count rules as the module's rules state them."""
    return (
        "* Success counts (a run \"ends optimal\" when its final return is near-optimal) use the "
        "exact binomial CI [lo, hi] of k/n: "
        + "; ".join(
            [
                MOSTLY.sentence("mostly", "10/10"),
                SIXTY.sentence("sometimes", "p = 6/10 or 4/10"),
                INCONSISTENTLY.sentence(
                    "inconsistently", '"albeit inconsistently", no share given'
                ),
                RARELY.sentence("rarely", '"fails", "near zero"'),
            ]
        )
        + "."
    )


__doc__ = (__doc__ or "").replace(
    "{count_rules}", textwrap.fill(count_rules_text(), 96, subsequent_indent="  ")
)


def fails_outcome(m: Estimate, optimum: float) -> Outcome:
    """ "Fails to learn": the CI of the mean lies below half the (positive) optimum → True;
    at or above the near-optimal threshold → False."""
    if not (np.isfinite(m.low) and np.isfinite(m.high) and np.isfinite(optimum)):
        return None
    if m.high < 0.5 * optimum:
        return True
    if m.low >= near_optimal_threshold(optimum):
        return False
    return None


def verdict(outcomes: list[Outcome]) -> str:
    if not outcomes:
        return INCONCLUSIVE
    if any(o is False for o in outcomes):
        return NOT_REPRODUCED
    if all(o is True for o in outcomes):
        return REPRODUCED
    return INCONCLUSIVE


# --- checks and claims ----------------------------------------------------------------------


@dataclass
class Check:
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
    checks: list[Check] = field(default_factory=list)
    seeds: set[int] = field(default_factory=set)
    trials: str = ""  # contour claims: "<k> trials × <s> seed(s) per study"
    missing: list[str] = field(default_factory=list)

    def add(self, text: str, outcome: Outcome, objective: str = "all", protocol: str = "all"):
        self.checks.append(Check(text, outcome, objective, protocol))

    def verdicts(self, by_protocol: bool = False, by_objective: bool = True) -> dict[str, str]:
        """Verdict per scope (:func:`scope_name`): per objective by default, e.g. {"printed J":
        ..., "consistent J": ...}; per protocol × objective for Deep Sea."""
        scopes = list(protocols().values()) if by_protocol else ["all"]
        objectives = list(OBJECTIVES) if by_objective else ["all"]
        return {scope_name(p, o): self._verdict(p, o) for p in scopes for o in objectives}

    def _verdict(self, protocol: str, objective: str) -> str:
        def under(check: Check) -> bool:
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


class Tables:
    """The groups' tables under ``results/``, loaded on first use (None when absent)."""

    def __init__(self, root: Path = RESULTS) -> None:
        self.root = root
        self._curves: dict[str, pd.DataFrame | None] = {}
        self._runs: dict[str, pd.DataFrame | None] = {}

    def curves(self, group: str) -> pd.DataFrame | None:
        if group not in self._curves:
            path = self.root / group / "curves.csv"
            self._curves[group] = read_curves(group, self.root) if path.exists() else None
        return self._curves[group]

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

    def runs(self, group: str) -> pd.DataFrame | None:
        if group not in self._runs:
            curves = self.curves(group)
            self._runs[group] = None if curves is None else runs_table(curves)
        return self._runs[group]


def select(table: pd.DataFrame, where: Mapping[str, object]) -> pd.DataFrame:
    """The rows whose ``column`` equals ``value`` for every item of ``where`` (none if the table
    lacks a column: e.g. Deep Sea runs exported before ``protocol.name`` existed)."""
    mask = np.ones(len(table), dtype=bool)
    for column, value in where.items():
        if column not in table:
            return table.iloc[0:0]
        mask &= table[column].astype(str).to_numpy() == str(value)
    return table[mask]


def finished(runs: pd.DataFrame, where: Mapping[str, object]) -> pd.DataFrame:
    chosen = select(runs, where)
    return chosen[chosen["status"] == "FINISHED"]


def per_run(
    curves: pd.DataFrame,
    where: Mapping[str, object],
    value: Callable[[pd.DataFrame, str], float],
    metric: str | None = None,
) -> np.ndarray:
    """``value(run_curve, metric)`` for every FINISHED run matching ``where``."""
    chosen = select(curves, where)
    chosen = chosen[chosen["status"] == "FINISHED"]
    metric = metric or primary_metric(curves)
    return np.array([value(run, metric) for _, run in chosen.groupby("run_id", sort=True)])


def auc_until(max_step: float) -> Callable[[pd.DataFrame, str], float]:
    def value(run: pd.DataFrame, metric: str) -> float:
        series = run[run["step"] <= max_step][["step", metric]].dropna()
        return area_under_curve(series["step"], series[metric])

    return value


def at_step(max_step: float) -> Callable[[pd.DataFrame, str], float]:
    """The value at the last evaluation at or before ``max_step``."""

    def value(run: pd.DataFrame, metric: str) -> float:
        series = run[run["step"] <= max_step][["step", metric]].dropna()
        return float(series[metric].iloc[-1]) if len(series) else np.nan

    return value


def first_value(run: pd.DataFrame, metric: str) -> float:
    series = run[["step", metric]].dropna()
    return float(series[metric].iloc[0]) if len(series) else np.nan


def last_value(run: pd.DataFrame, metric: str) -> float:
    series = run[["step", metric]].dropna()
    return float(series[metric].iloc[-1]) if len(series) else np.nan


def success_rate(runs: pd.DataFrame, where: Mapping[str, object]) -> tuple[int, int, Estimate]:
    chosen = select(runs, where)
    k = int(chosen["near_optimal"].fillna(False).astype(bool).sum())
    return k, len(chosen), binomial_ci(k, len(chosen))


def optimum_of(table: pd.DataFrame, where: Mapping[str, object] | None = None) -> float:
    values = select(table, where or {})["optimal_return"].dropna().unique()
    return float(values[0]) if len(values) == 1 else np.nan


def fmt(value: float) -> str:
    return "n/a" if not np.isfinite(value) else f"{value:.3g}"


def rate_text(k: int, n: int, rate: Estimate) -> str:
    if n == 0:
        return "no runs"
    return f"{k}/{n} end optimal, 95% CI [{fmt(rate.low)}, {fmt(rate.high)}]"




def _objective(label: str) -> str:
    return label.split("-", 1)[1] if label.startswith("adapt-") else "all"


def _need(result: Result, tables: Tables, *groups: str) -> bool:
    ok = True
    for group in groups:
        runs = tables.runs(group)
        if runs is None:
            result.missing.append(f"no table results/{group}/")
            ok = False
        else:
            result.seeds |= set(int(s) for s in runs["seed"])
    return ok


Body = Callable[[Result, Tables], None]


Evaluation = Callable[[Tables], Result]


def _guarded(need: Callable[..., bool], *names_: str) -> Callable[[Body], Evaluation]:
    def wrap(body: Body) -> Evaluation:
        @functools.wraps(body)
        def evaluate(tables: Tables) -> Result:
            result = Result()
            if need(result, tables, *names_):
                body(result, tables)
            return result

        return evaluate

    return wrap


def needs(*groups: str) -> Callable[[Body], Evaluation]:
    """A claim's evaluation from its checks ``body(result, tables)``, run only when the tables
    of every run group in ``groups`` exist (else the result names the missing ones)."""
    return _guarded(_need, *groups)


def needs_trials(*figures: str) -> Callable[[Body], Evaluation]:
    """:func:`needs` for the trials tables of contour ``figures``."""
    return _guarded(lambda *args: _need_trials(*args), *figures)  # defined below


# --- the claims -----------------------------------------------------------------------------


@needs("fig4_01", "fig4_02")
def claim_optimizers(result: Result, tables: Tables) -> None:
    for group, labels in (
        ("fig4_01", ("adapt-printed", "adapt-consistent")),
        ("fig4_02", ("counting",)),
    ):
        runs = tables.runs(group)
        for env in ENVS:
            env_name = env_title(env)
            for label in labels:
                adam = finished(
                    runs, {"label": label, "env.id": env, "optimizer._target_": "torch.optim.Adam"}
                )
                sgd = finished(
                    runs, {"label": label, "env.id": env, "optimizer._target_": "torch.optim.SGD"}
                )
                d = diff_ci(adam["auc"], sgd["auc"])
                exception = label == "counting" and env == "CliffWalking-v1"
                # the exception, "Adam does not beat SGD": True when the CI lies at or below 0
                outcome = negate(better_outcome(d)) if exception else better_outcome(d)
                claim = "Adam does not beat SGD" if exception else "Adam beats SGD"
                result.add(
                    f"{label_text(label)}, {env_name}: {claim}? mean reward over epochs Adam − SGD "
                    "= "
                    f"{d.text()} (Adam {mean_ci(adam['auc']).text()}, SGD "
                    f"{mean_ci(sgd['auc']).text()})",
                    outcome,
                    _objective(label),
                )


SAMPLE_GROUPS = {"fig4_03": "FrozenLake-v1", "fig4_04": "CliffWalking-v1", "fig4_05": "Taxi-v4"}


@needs(*SAMPLE_GROUPS)
def claim_sample_efficiency(result: Result, tables: Tables) -> None:
    for group, env in SAMPLE_GROUPS.items():
        curves = tables.curves(group)
        sizes = sorted(set(curves["total_timesteps"]), key=float)
        for size in sizes:
            counting = per_run(
                curves, {"label": "counting", "total_timesteps": size}, auc_until(200)
            )
            for objective in OBJECTIVES:
                label = f"adapt-{objective}"
                adapt = per_run(curves, {"label": label, "total_timesteps": size}, auc_until(200))
                d = diff_ci(adapt, counting)
                result.add(
                    f"{env_title(env)} {int(float(size)):,} steps: {adapt_text(objective)} "
                    "improves faster "
                    f"than Counting? mean reward over epochs 0–200, difference {d.text()}",
                    better_outcome(d),
                    objective,
                )
                if env == "FrozenLake-v1":
                    value = mean_ci(
                        per_run(curves, {"label": label, "total_timesteps": size}, at_step(200))
                    )
                    optimum = optimum_of(curves)
                    result.add(
                        f"{env_title(env)} {int(float(size)):,} steps: {adapt_text(objective)} "
                        "near-optimal at "
                        f"epoch 200? {value.text()} vs threshold "
                        f"{fmt(near_optimal_threshold(optimum))}",
                        near_optimal_outcome(value, optimum),
                        objective,
                    )


LR_GROUPS = {"fig4_06": "FrozenLake-v1", "fig4_07": "CliffWalking-v1", "fig4_08": "Taxi-v4"}


def _lr_values(runs: pd.DataFrame, label: str, lr: str) -> np.ndarray:
    return finished(runs, {"label": label, "optimizer.lr": lr})["auc"].to_numpy()


@needs(*LR_GROUPS)
def claim_learning_rates(result: Result, tables: Tables) -> None:
    for group, env in LR_GROUPS.items():
        runs = tables.runs(group)
        rates = sorted(set(runs["optimizer.lr"]), key=float)
        large = [r for r in rates if float(r) >= 0.1]
        small = [r for r in rates if float(r) < 0.1]
        for label in ("adapt-printed", "adapt-consistent", "counting"):
            means = {
                r: np.nanmean(_lr_values(runs, label, r))
                if len(_lr_values(runs, label, r))
                else -np.inf
                for r in rates
            }
            if env != "Taxi-v4":
                best_large = max(large, key=lambda r: means[r])
                best_small = max(small, key=lambda r: means[r])
                d = diff_ci(
                    _lr_values(runs, label, best_large), _lr_values(runs, label, best_small)
                )
                result.add(
                    f"{env_title(env)}, {label_text(label)}: large rates best? best of ≥0.1 (lr "
                    f"{best_large}) − "
                    f"best of <0.1 (lr {best_small}), mean reward over epochs: {d.text()}",
                    better_outcome(d),
                    _objective(label),
                )
            else:
                near_one = max(rates, key=float)
                others = [r for r in rates if r != near_one]
                best_other = max(others, key=lambda r: means[r])
                d = diff_ci(_lr_values(runs, label, near_one), _lr_values(runs, label, best_other))
                result.add(
                    f"{env_title(env)}, {label_text(label)}: lr {near_one} hurts? lr {near_one} − "
                    "best other "
                    "(lr "
                    f"{best_other}), mean reward over epochs: {d.text()}",
                    worse_outcome(d),
                    _objective(label),
                )


ONLINE_GROUPS = {"fig4_10": "FrozenLake-v1", "fig4_11": "CliffWalking-v1", "fig4_12": "Taxi-v4"}
OTHERS = ("counting", "ppo", "a2c", "reinforce")


@needs(*ONLINE_GROUPS)
def claim_online(result: Result, tables: Tables) -> None:
    for group, env in ONLINE_GROUPS.items():
        runs = tables.runs(group)
        optimum = optimum_of(runs)
        budget = int(float(runs["total_timesteps"].iloc[0]))
        others = {b: finished(runs, {"label": b})["auc"].to_numpy() for b in OTHERS}
        best = max(OTHERS, key=lambda b: np.nanmean(others[b]) if len(others[b]) else -np.inf)
        for objective in OBJECTIVES:
            adapt = finished(runs, {"label": f"adapt-{objective}"})["auc"].to_numpy()
            d = diff_ci(adapt, others[best])
            result.add(
                f"{env_title(env)} ({budget:,} steps): {adapt_text(objective)} most "
                "sample-efficient? area "
                f"under the curve minus the best other ({label_text(best)}): {d.text()}",
                better_outcome(d),
                objective,
            )
        a2c = mean_ci(finished(runs, {"label": "a2c"})["final"])
        ppo = mean_ci(finished(runs, {"label": "ppo"})["final"])
        threshold = fmt(near_optimal_threshold(optimum))
        result.add(
            f"{env_title(env)}: A2C ends near-optimal? final {a2c.text()} vs threshold {threshold}",
            near_optimal_outcome(a2c, optimum),
        )
        result.add(
            f"{env_title(env)}: PPO not optimal in the budget? final {ppo.text()} vs threshold "
            f"{threshold}",
            negate(near_optimal_outcome(ppo, optimum)),
        )


def _deep_sea_checks(
    result: Result,
    tables: Tables,
    group: str,
    n: int,
    rules: list[tuple[str, RateRule]],
    protocol_names: tuple[str, ...] | None = None,
    objective: str | None = None,
) -> None:
    """One check per protocol × (label, rule); ``objective`` replaces the label's (claims 13,
    14: "all")."""
    runs = tables.runs(group)
    for protocol in protocol_names or tuple(protocols()):
        name = protocols()[protocol]
        for label, rule in rules:
            k, total, rate = success_rate(runs, {"label": label, "protocol.name": protocol})
            result.add(
                f"N={n}, {name}: {label_text(label)} {rule.claim}? {rate_text(k, total, rate)}",
                rule.outcome(rate),
                objective or _objective(label),
                name,
            )


@needs("fig4_27", "fig4_28")
def claim_deep_sea_small(result: Result, tables: Tables) -> None:
    adapt = [(f"adapt-{o}", MOSTLY) for o in OBJECTIVES]
    _deep_sea_checks(result, tables, "fig4_27", 9, [*adapt, ("ppo", MOSTLY)])
    _deep_sea_checks(result, tables, "fig4_28", 10, [*adapt, ("counting", RARELY)])


@needs("fig4_31", "fig4_32")
def claim_deep_sea_large(result: Result, tables: Tables) -> None:
    failing = [(b, RARELY) for b in ("a2c", "reinforce", "counting")]
    _deep_sea_checks(result, tables, "fig4_31", 11, failing)
    adapt = [(f"adapt-{o}", SIXTY) for o in OBJECTIVES]
    _deep_sea_checks(result, tables, "fig4_32", 12, [*adapt, ("ppo", FORTY), *failing])


@needs("fig4_34")
def claim_river_swim(result: Result, tables: Tables) -> None:
    runs = tables.runs("fig4_34")
    optimum = optimum_of(runs)
    threshold = fmt(near_optimal_threshold(optimum))
    budget = int(float(runs["total_timesteps"].iloc[0]))
    for label in ("adapt-printed", "adapt-consistent", "counting", "ppo", "reinforce"):
        final = mean_ci(finished(runs, {"label": label})["final"])
        if label == "ppo":
            outcome, claim = negate(near_optimal_outcome(final, optimum)), "does not converge"
        elif label == "reinforce":
            outcome, claim = fails_outcome(final, optimum), "fails (below half the optimum)"
        else:
            outcome, claim = near_optimal_outcome(final, optimum), "converges to the optimum"
        result.add(
            f"{label_text(label)} {claim} in {budget:,} steps? final {final.text()} vs "
            f"near-optimal threshold {threshold} (optimum {fmt(optimum)})",
            outcome,
            _objective(label),
        )


@needs("fig4_35", "fig4_37")
def claim_temperature_offline(result: Result, tables: Tables) -> None:
    curves = tables.curves("fig4_35")
    for objective in OBJECTIVES:
        label = f"adapt-{objective}"
        for kernel in ("gaussian", "laplace", "cauchy"):
            for sine, suffix in (("False", "1"), ("True", "2")):
                where = {"label": label, "features.kernel": kernel, "features.sine": sine}
                for metric, what in (("train/objective", "J"), ("eval/return", "reward")):
                    first = per_run(curves, where, first_value, metric)
                    last = per_run(curves, where, last_value, metric)
                    d = (
                        paired_diff_ci(last, first)
                        if len(first)
                        else Estimate(np.nan, np.nan, np.nan, 0)
                    )
                    result.add(
                        f"{kernel}{suffix}, {adapt_text(objective)}: {what} improves? last − first "
                        f"epoch {d.text()}",
                        better_outcome(d),
                        objective,
                    )
    curves = tables.curves("fig4_37")
    runs = tables.runs("fig4_37")
    for objective in OBJECTIVES:
        label = f"adapt-{objective}"
        base = finished(runs, {"label": label, "optimizer.lr": "0.01"})["final"]
        for lr in ("0.001", "0.01"):
            where = {"label": label, "optimizer.lr": lr}
            first = per_run(curves, where, first_value, "eval/return")
            last = per_run(curves, where, last_value, "eval/return")
            d = paired_diff_ci(last, first) if len(first) else Estimate(np.nan, np.nan, np.nan, 0)
            result.add(
                f"lr {lr}, {adapt_text(objective)}: stable (reward improves)? last − first epoch "
                f"{d.text()}",
                better_outcome(d),
                objective,
            )
        for lr in ("0.1", "1.0"):
            other = finished(runs, {"label": label, "optimizer.lr": lr})["final"]
            d = diff_ci(other, base)
            result.add(
                f"lr {lr}, {adapt_text(objective)}: detrimental? final reward lr {lr} − lr 0.01 "
                f"{d.text()}",
                worse_outcome(d),
                objective,
            )


@needs("fig4_40")
def claim_temperature_online(result: Result, tables: Tables) -> None:
    curves, runs = tables.curves("fig4_40"), tables.runs("fig4_40")
    optimum = optimum_of(runs)
    threshold = fmt(near_optimal_threshold(optimum))
    for objective in OBJECTIVES:
        values = mean_ci(per_run(curves, {"label": f"adapt-{objective}"}, at_step(10_000)))
        result.add(
            f"{adapt_text(objective)} near the optimum ({fmt(optimum)}) within 10,000 steps? last "
            f"evaluation ≤ 10,000 steps: {values.text()} vs threshold {threshold}",
            near_optimal_outcome(values, optimum),
            objective,
        )
    for label in ("ppo", "a2c"):
        chosen = finished(runs, {"label": label})
        final = mean_ci(chosen["final"])
        step = int(chosen["final_step"].max()) if len(chosen) else 0
        result.add(
            f"{label_text(label)} not near the optimum by {step:,} steps? final {final.text()} vs "
            f"threshold {threshold}",
            negate(near_optimal_outcome(final, optimum)),
        )


DEEP_SEA_GROUPS = {"fig4_27": 9, "fig4_28": 10, "fig4_31": 11, "fig4_32": 12}


def claim_objectives(tables: Tables) -> Result:
    """Ours: the printed J cannot learn Deep Sea (its J depends on the first reward only)."""
    result = Result()
    present = [g for g in DEEP_SEA_GROUPS if tables.runs(g) is not None]
    if not _need(result, tables, *present) or not present:
        result.missing.append("no Deep Sea tables")
        return result
    for group in present:
        rules = [("adapt-printed", RARELY)]
        _deep_sea_checks(result, tables, group, DEEP_SEA_GROUPS[group], rules, objective="all")
    return result


#: claim 14: the thesis' words on ADAPT at each N (§4.2.1), as success-count rules
THESIS_CODE_RULES = {
    "fig4_27": MOSTLY,  # "consistently converge … across all 10 runs"
    "fig4_28": MOSTLY,  # "This consistency holds true for ADAPT even when N … 10"
    "fig4_31": INCONSISTENTLY,  # "learn the optimal policy, albeit inconsistently"
    "fig4_32": SIXTY,  # "60% of the time"
}


def claim_thesis_code(tables: Tables) -> Result:
    """Ours: the thesis' published code (protocol thesis_code, printed J) on its own Deep Sea."""
    result = Result()
    if not _need(result, tables, *THESIS_CODE_RULES):
        return result
    for group, rule in THESIS_CODE_RULES.items():
        rules = [("adapt-printed", rule)]
        _deep_sea_checks(
            result, tables, group, DEEP_SEA_GROUPS[group], rules, ("thesis_code",), "all"
        )
    return result


def objective_differences(tables: Tables, groups: list[str]) -> pd.DataFrame:
    """Per condition run with both ADAPT objectives: mean area under the curve of each and
    consistent − printed with its 95% CI; ``differ`` when that CI excludes 0."""
    rows = []
    for group in groups:
        runs = tables.runs(group)
        if runs is None or not {"adapt-printed", "adapt-consistent"} <= set(runs["label"]):
            continue
        adapt = runs[runs["label"].isin(["adapt-printed", "adapt-consistent"])]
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
                    "differ": better_outcome(d) is True
                    or better_outcome(Estimate(-d.value, -d.high, -d.low, d.n)) is True,
                }
            )
    return pd.DataFrame(rows)


# --- contour claims (Optuna trials of issue 3's sweeps) -----------------------------------


def _need_trials(result: Result, tables: Tables, *figures: str) -> bool:
    ok, counts, seeds = True, set(), set()
    for figure in figures:
        trials = tables.trials(figure)
        if trials is None:
            result.missing.append(f"no table results/{figure}/trials.csv")
            ok = False
            continue
        counts |= set(trials.groupby("study").size())
        seeds |= set(trials["seeds"])
    if counts:
        span = lambda values: "–".join(str(v) for v in sorted({min(values), max(values)}))  # noqa: E731
        result.trials = f"{span(counts)} complete trials × {span(seeds)} seed(s) per study"
    return ok



def share_outcome(a: Estimate, b: Estimate) -> Outcome:
    """Share A > share B with exact binomial CIs: disjoint above → True, disjoint below or
    equal-and-certain → False, overlapping → None."""
    if a.n == 0 or b.n == 0:
        return None
    if a.low > b.high:
        return True
    if a.high < b.low:
        return False
    return None


def _share(trials: pd.DataFrame) -> Estimate:
    return binomial_ci(int(trials["near_optimal"].sum()), len(trials))


def _share_text(trials: pd.DataFrame) -> str:
    rate = _share(trials)
    k = int(trials["near_optimal"].sum())
    return f"{k}/{len(trials)} trials near-optimal, CI [{fmt(rate.low)}, {fmt(rate.high)}]"


def _study(
    trials: pd.DataFrame, panel: str, objective: str, protocol: str = "text"
) -> pd.DataFrame:
    """The trials of one panel kind ("Counting", "ADAPT" with its objective) and protocol."""
    chosen = trials[trials["panel"].str.startswith(panel) & (trials["protocol"] == protocol)]
    return chosen[chosen["objective"] == objective] if panel == "ADAPT" else chosen


@needs_trials("fig4_09")
def claim_contour_frozenlake(result: Result, tables: Tables) -> None:
    trials = tables.trials("fig4_09")
    counting = _study(trials, "Counting", "-")
    for objective in OBJECTIVES:
        adapt = _study(trials, "ADAPT", f"{objective} J")
        result.add(
            f"{env_title('FrozenLake-v1')}, 1,000 steps: {adapt_text(objective)} near-optimal "
            "over a broad region "
            f"(most trials)? {_share_text(adapt)}",
            MAJORITY.outcome(_share(adapt)),
            objective,
        )
        result.add(
            f"{adapt_text(objective)} near-optimal in a larger share of the space than Counting? "
            f"Counting {_share_text(counting)}",
            share_outcome(_share(adapt), _share(counting)),
            objective,
        )


#: Deep Sea contour figures: N → (Counting figure, ADAPT figure)
DEEP_SEA_CONTOURS = {
    5: ("fig4_14", "fig4_15"),
    6: ("fig4_16", "fig4_17"),
    7: ("fig4_18", "fig4_22"),
    8: ("fig4_19", "fig4_23"),
    9: ("fig4_20", "fig4_24"),
    10: ("fig4_21", "fig4_25"),
}


def _upper_half(trials: pd.DataFrame, column: str) -> tuple[np.ndarray, np.ndarray]:
    """Trial values above / at-or-below the study's median of ``column``."""
    above, below = [], []
    for _, study in trials.groupby("study"):
        median = study[column].median()
        above += study[study[column] > median]["value"].tolist()
        below += study[study[column] <= median]["value"].tolist()
    return np.array(above), np.array(below)


#: the studies of each protocol's Deep Sea contour sweeps: (panel, objective); the thesis
#: code's ADAPT is the printed J, so it has no consistent-J study
CONTOUR_STUDIES = {
    "text": (("Counting", "-"), ("ADAPT", "printed J"), ("ADAPT", "consistent J")),
    "thesis_code": (("Counting", "-"), ("ADAPT", "printed J")),
}


def _contour_deep_sea_checks(
    result: Result, pooled: pd.DataFrame, n10: tuple[pd.DataFrame, pd.DataFrame], protocol: str
) -> None:
    """Claim 6's checks on one protocol's trials: ``pooled`` (N = 5–10), ``n10`` (the N = 10
    Counting and ADAPT figures' trials)."""
    name = protocols()[protocol]
    if not (pooled["protocol"] == protocol).any():
        result.missing.append(f"no {name} studies in the trials tables")
        return  # e.g. tables written before the thesis-code studies: that protocol is not run
    for panel, objective in CONTOUR_STUDIES[protocol]:
        trials = _study(pooled, panel, objective, protocol)
        scope = objective.split()[0] if panel == "ADAPT" else "all"
        label = label_text(f"adapt-{scope}" if panel == "ADAPT" else "counting")
        more, fewer = _upper_half(trials, "algorithm.epochs")
        d = diff_ci(more, fewer)
        result.add(
            f"N=5–10, {name}, {label}: more epochs per batch help? mean trial value, epochs "
            f"above − below each study's median: {d.text()}",
            better_outcome(d),
            scope,
            name,
        )
        inside = trials["algorithm.batch_size"].between(3000, 4000)
        d = diff_ci(trials[inside]["value"], trials[~inside]["value"])
        result.add(
            f"N=5–10, {name}, {label}: batches of 3,000–4,000 preferred? mean trial value "
            f"inside − outside: {d.text()} ({int(inside.sum())} trials inside)",
            better_outcome(d),
            scope,
            name,
        )
    counting10 = _study(n10[0], "Counting", "-", protocol)
    result.add(
        f"N=10, {name}: Counting has no good setting? {_share_text(counting10)}",
        RARELY.outcome(_share(counting10)),
        "all",
        name,
    )
    for panel, objective in CONTOUR_STUDIES[protocol]:
        if panel != "ADAPT":
            continue
        adapt = _study(n10[1], "ADAPT", objective, protocol)
        scope = objective.split()[0]
        result.add(
            f"N=10, {name}: {adapt_text(scope)} declines more gradually (keeps a larger share "
            "of good "
            f"settings than Counting)? ADAPT {_share_text(adapt)}",
            share_outcome(_share(adapt), _share(counting10)),
            scope,
            name,
        )


def claim_contour_deep_sea(tables: Tables) -> Result:
    result = Result()
    figures = sorted({f for pair in DEEP_SEA_CONTOURS.values() for f in pair})
    if not _need_trials(result, tables, *figures):
        return result
    pooled = pd.concat([tables.trials(f) for f in figures]).drop_duplicates(["study", "number"])
    n10 = (tables.trials(DEEP_SEA_CONTOURS[10][0]), tables.trials(DEEP_SEA_CONTOURS[10][1]))
    for protocol in protocols():
        _contour_deep_sea_checks(result, pooled, n10, protocol)
    return result


@needs_trials("fig4_39")
def claim_contour_temperature(result: Result, tables: Tables) -> None:
    trials = tables.trials("fig4_39")
    for objective in OBJECTIVES:
        adapt = _study(trials, "ADAPT", f"{objective} J")
        small = adapt["algorithm.batch_size"] < 3000
        d = diff_ci(adapt[small]["value"], adapt[~small]["value"])
        result.add(
            f"{adapt_text(objective)}: batches under 3,000 hurt? mean trial value batch < 3,000 − "
            f"≥ 3,000: {d.text()} ({int(small.sum())}/{len(adapt)} trials below)",
            worse_outcome(d),  # small − large below 0: small batches hurt
            objective,
        )


@dataclass(frozen=True)
class Claim:
    number: int
    figures: str
    words: str
    quote: str
    rule: str
    evaluate: Callable[[Tables], Result] | None
    by_protocol: bool = False  # Deep Sea: a verdict per protocol
    by_objective: bool = True  # a verdict per ADAPT objective
    blocked: str = ""

    def verdicts(self, result: Result) -> dict[str, str]:
        return result.verdicts(self.by_protocol, self.by_objective)


CLAIMS: list[Claim] = [
    Claim(
        1,
        "4.1, 4.2",
        "Adam beats SGD for both algorithms on all three tasks, except Counting on CliffWalking.",
        "Across all tasks, Adam consistently performs significantly better than stochastic "
        "gradient descent (SGD) in each environment. The notable exception to this trend is the "
        "Counting Algorithm in the Cliff Walking environment.",
        "Per algorithm × task: mean reward over all epochs (area under the curve), Adam − SGD, "
        "bootstrap CI > 0 (for Counting on CliffWalking: CI ≤ 0).",
        claim_optimizers,
    ),
    Claim(
        2,
        "4.3–4.5",
        "ADAPT improves faster than Counting at every dataset size; on FrozenLake it is "
        "near-optimal within 200 iterations even from 800 steps.",
        "We observe a significantly faster rate of improvement in the ADAPT algorithm versus the "
        "Counting Algorithm. … ADAPT exhibits rapid convergence to near-optimal performance within "
        "200 iterations, even in short time horizons (800 to 10,000 timesteps)",
        "Per task × dataset size: mean reward over epochs 0–200, ADAPT − Counting, CI > 0; "
        "FrozenLake: CI of the mean reward at epoch 200 ≥ optimum − 10%.",
        claim_sample_efficiency,
    ),
    Claim(
        3,
        "4.6–4.8",
        "Large learning rates are best on FrozenLake and CliffWalking; rates near 1 hurt a little "
        "on Taxi.",
        "the use of large learning rates may be optimal in the simplest settings. Indeed, this is "
        "what we observe … for the Frozen Lake and Cliff Walking environments. … (such as Taxi) "
        "we observe that using learning rates close to 1 has a marginally detrimental impact",
        "Mean reward over epochs. FrozenLake, CliffWalking: best rate ≥ 0.1 − best rate < 0.1, "
        "CI > 0. Taxi: rate 1 − best other rate, CI < 0. For ADAPT (each objective) and Counting.",
        claim_learning_rates,
    ),
    Claim(
        4,
        "4.9",
        "On FrozenLake with 1,000 steps ADAPT is optimal over a broad region of batch size × "
        "epochs, Counting only in narrow ones.",
        "ADAPT demonstrates remarkable robustness, achieving optimal policy performance across a "
        "broad range of hyperparameter combinations. In contrast, the counting algorithm exhibits "
        "highly localized areas of high performance",
        "Share of Optuna trials (batch size × epochs) whose mean final return is near-optimal, "
        f"exact binomial CIs: ADAPT's {MAJORITY.true_side} (broad; contradicted if "
        f"{MAJORITY.false_side}), and ADAPT's "
        "CI above Counting's (contradicted if below; overlapping: undecided).",
        claim_contour_frozenlake,
    ),
    Claim(
        5,
        "4.10–4.12",
        "ADAPT is the most sample-efficient of the five on FrozenLake, CliffWalking and Taxi; A2C "
        "learns stably; PPO does not reach the optimum in the budget.",
        "ADAPT learns in the most sample efficient manner across each of the three tasks. … A2C "
        "learns the optimal policy in stable manner whilst PPO is unable to learn the optimal "
        "policy in the allocated time-frame.",
        "Per task: area under the learning curve (mean reward over env steps), ADAPT − the best "
        "other algorithm, CI > 0; A2C final reward CI ≥ optimum − 10%; PPO final reward CI "
        "below it. Budgets (unstated in the thesis): FrozenLake 10,000, CliffWalking 20,000, "
        "Taxi 75,000 steps (full profile).",
        claim_online,
    ),
    Claim(
        6,
        "4.14–4.25",
        "More epochs per batch help; Counting has no good setting at N = 10; ADAPT declines "
        "gradually with N; both prefer batches of 3,000–4,000.",
        "the model tends to perform better with a higher number of epochs per batch. … By N=10, "
        "it reaches a critical point where even increasing the batch size fails to yield good "
        "hyperparameters … ADAPT, while also affected, shows a more gradual decline.",
        "Optuna trials, N = 5–10 pooled per algorithm: mean value of trials with epochs above "
        "the study's median − below, CI > 0; batch 3,000–4,000 − other batches, CI > 0. N = 10: "
        f"Counting's near-optimal share 'rarely' (binomial CI {RARELY.true_side}); ADAPT's share "
        "CI above "
        "Counting's. Per protocol; the thesis code's sweeps are Counting and ADAPT-printed.",
        claim_contour_deep_sea,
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
        "Runs ending optimal (final greedy return ≥ optimum − 10%), exact binomial CI [lo, hi]: "
        f"'all runs' needs {MOSTLY.condition}; 'fails' needs {RARELY.condition}. Per protocol.",
        claim_deep_sea_small,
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
        "Exact binomial CI [lo, hi] of the runs ending optimal: '60%' / '40%' contradicted if the "
        f"thesis' share lies outside [lo, hi], supported if it lies inside and "
        f"{INCONSISTENTLY.band(', ')}; 'near zero' (N = 11 and 12) needs {RARELY.condition}. "
        "Per protocol.",
        claim_deep_sea_large,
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
        "Final reward CI ≥ optimum − 10% (converges); PPO: CI below that; REINFORCE: CI below "
        "half the optimum.",
        claim_river_swim,
    ),
    Claim(
        10,
        "4.35–4.38",
        "Every RFF variant improves J and reward; learning rates 0.001–0.01 are stable, 0.1 and 1 "
        "are not.",
        "The resulting curves demonstrate stable learning trajectories across all algorithms, with "
        "consistent improvements over time. … learning rates of 0.001 and 0.01 yield stable "
        "performance, while larger rates of 0.1 and 1 prove detrimental to learning stability.",
        "Per RFF variant: J and reward at the last epoch − at epoch 0 (paired per run), CI > 0. "
        "lr 0.001, 0.01: reward last − first, CI > 0; lr 0.1, 1: final reward − lr 0.01's, CI < 0.",
        claim_temperature_offline,
    ),
    Claim(
        11,
        "4.39",
        "On Temperature Control, batches under 3,000 steps hurt.",
        "batch size significantly impacts performance, with a notable drop for batches below 3000 "
        "samples.",
        "Optuna trials: mean value of trials with batch < 3,000 − ≥ 3,000, bootstrap CI < 0.",
        claim_contour_temperature,
    ),
    Claim(
        12,
        "4.40",
        "ADAPT is near the optimum (−12.7) within 10,000 steps; PPO and A2C are not by 20,000.",
        "Although these algorithms appear to be on a path toward convergence, ADAPT is able to "
        "achieve near-optimal performance within 10,000 steps.",
        "ADAPT: CI of the reward at the last evaluation ≤ 10,000 steps ≥ optimum − 10% (our "
        "optimum, computed exactly: see README); PPO, A2C: final reward CI below it.",
        claim_temperature_online,
    ),
    Claim(
        13,
        "ours",
        "The printed and the consistent ADAPT objectives: where they differ, and which of claims "
        "1–12 hold under each. Testable part: the printed J cannot learn Deep Sea.",
        "(README: on Deep Sea, where no transition returns to the start, the printed J depends "
        "only on the first action's reward.)",
        "ADAPT-printed on Deep Sea (every N) 'near zero': runs ending optimal, exact binomial "
        f"CI {RARELY.condition}; per protocol (claim 14 states the thesis' "
        "opposite for its code). The per-objective verdicts of claims 1–12 and the "
        "per-condition differences are listed below.",
        claim_objectives,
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
        "ADAPT-printed runs with protocol.name = thesis_code (Appendix A.5/A.6 settings), runs "
        "ending optimal (final greedy return ≥ its env's optimum − 10%), exact binomial CI "
        f"[lo, hi]: N = 9, 10 'all runs' needs {MOSTLY.condition}; N = 11 "
        f"'inconsistently' needs {INCONSISTENTLY.band()} (contradicted if no run or every run "
        f"ends optimal); N = 12 '60%' contradicted if {SIXTY.p:g} ∉ [lo, hi], supported if "
        f"inside and {SIXTY.band(', ')}.",
        claim_thesis_code,
        by_objective=False,
    ),
]
