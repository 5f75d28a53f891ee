"""MLflow runs of a run group → the tidy tables DVC tracks (``results/<group>/``).

* ``curves.csv.gz`` — one row per run × evaluation step (gzip'd CSV, committed: the figures
  and the report are drawn from it on a fresh clone, without the MLflow store): ``run_id``,
  the run's label, seed and every config key that varies within the group, then the metrics
  logged at that step (``eval/exact_return``, ``eval/return``, ``train/episode_return`` and,
  for exploitation-only runs, where the step is the epoch, ``train/objective``), the run's
  ``optimal_return`` and its ``wall_seconds`` (MLflow's start to end; empty for a run that has
  not ended, and in the tables written before it was exported).
* ``runs.csv`` — one row per run: its condition, status, final value and area under the curve
  of the primary metric, and whether it ended near-optimal.
* ``summary.csv`` — one row per condition: seeds, means with 95% bootstrap intervals, and the
  near-optimal count with its exact binomial interval.

The primary metric is ``eval/exact_return`` (the greedy policy's expected return on the true
model) where the env has one, else ``eval/return`` (the mean of the sampled greedy episodes).
Everything below ``export_group`` is a pure function of tables, tested on synthetic data.
The run stage writes ``curves.csv.gz`` (:func:`export_group`); ``python -m pipelines.export
<group>`` (the ``tables`` stage) writes ``runs.csv`` and ``summary.csv`` from it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from adapt.run.names import Label
from pipelines.stats import (
    area_under_curve,
    binomial_ci,
    mean_ci,
    near_optimal_threshold,
)

RESULTS = Path(__file__).resolve().parents[1] / "results"
#: the curves table of a group as committed, ``results/<group>/curves.csv.gz``
PACKED = "curves.csv.gz"
#: gzip without a time stamp: the same table is the same bytes (DVC hashes, git diffs)
GZIP = {"method": "gzip", "mtime": 0, "compresslevel": 9}
HISTORY_KEYS = (
    "eval/exact_return",
    "eval/return",
    "train/episode_return",
    "train/objective",
    "eval/optimal_return",
)
CURVE_METRICS = ("eval/exact_return", "eval/return", "train/episode_return", "train/objective")
ID_COLUMNS = ("group", "run_id", "label", "algorithm", "objective", "seed", "status")
#: config keys that are columns of every table even when they do not vary
ALWAYS = ("env.id", "n", "total_timesteps", "eval.episodes")
#: never columns: constant by construction, the seed itself, or what the label already says
#: (``names.*``, and ``env_sized``, which follows ``env.id``)
NEVER = ("seed", "experiment_name", "env_sized")
NEVER_PREFIXES = ("names.",)


def algorithm_label(params: Mapping[str, str], tags: Mapping[str, str]) -> str:
    """``adapt-printed``, ``adapt-consistent``, ``counting``, ``counting-truemodel``, ``ppo``…:
    the run's ``label`` tag (:mod:`adapt.run.names`); runs logged before it had one are named by
    their ``algorithm`` tag, objective and ``perfect_model``, as then."""
    if tags.get("label"):
        return tags["label"]
    objective = params.get("algorithm.objective")
    return Label(
        algorithm=tags["algorithm"],
        title=tags["algorithm"],
        objective=objective if objective not in (None, "", "None") else None,
        truemodel=params.get("algorithm.perfect_model") == "True",
    ).key


def varying_keys(param_sets: Sequence[Mapping[str, str]]) -> list[str]:
    """Config keys whose value (or presence) differs between the runs, plus :data:`ALWAYS`."""
    keys = sorted({k for params in param_sets for k in params})
    varying = [
        k
        for k in keys
        if k not in NEVER
        and not k.startswith(NEVER_PREFIXES)
        and len({params.get(k) for params in param_sets}) > 1
    ]
    return sorted(set(varying) | {k for k in ALWAYS if k in keys})


def curves_table(
    group: str, records: Sequence[Mapping], histories: Mapping[str, Mapping[str, Sequence]]
) -> pd.DataFrame:
    """The tidy curves of ``records`` (dicts with run_id, status, params, tags) from their
    metric ``histories`` ({run_id: {key: [(step, value), …]}})."""
    config_columns = varying_keys([r["params"] for r in records])
    rows: list[dict] = []
    for record in records:
        params, tags = record["params"], record["tags"]
        history = histories.get(record["run_id"], {})
        offline = params.get("algorithm.offline") == "True"
        metrics = [m for m in CURVE_METRICS if offline or m != "train/objective"]
        series = {m: dict(history.get(m, ())) for m in metrics}
        optimal = history.get("eval/optimal_return") or ()
        base = {
            "group": group,
            "run_id": record["run_id"],
            "label": algorithm_label(params, tags),
            "algorithm": tags.get("algorithm", ""),
            "objective": params.get("algorithm.objective", ""),
            "seed": int(params["seed"]),
            "status": record["status"],
            **{k: params.get(k, "") for k in config_columns},
            "optimal_return": optimal[0][1] if optimal else np.nan,
            "wall_seconds": wall_seconds(record),
        }
        steps = sorted({s for values in series.values() for s in values})
        for step in steps:
            rows.append(
                {
                    **base,
                    "step": int(step),
                    **{m: series.get(m, {}).get(step, np.nan) for m in CURVE_METRICS},
                }
            )
    columns = [
        *ID_COLUMNS,
        *config_columns,
        "optimal_return",
        "wall_seconds",
        "step",
        *CURVE_METRICS,
    ]
    table = pd.DataFrame(rows, columns=columns)
    return table.sort_values(["label", *config_columns, "seed", "step"], kind="stable").reset_index(
        drop=True
    )


def wall_seconds(record: Mapping) -> float:
    """A run's wall time in seconds: MLflow's ``end_time`` − ``start_time`` (ms); NaN for a run
    that has not ended or a record without them."""
    start, end = record.get("start_time"), record.get("end_time")
    return (end - start) / 1000.0 if start is not None and end is not None else np.nan


def config_columns(table: pd.DataFrame) -> list[str]:
    """The config columns of a curves/runs table (those between the ids and the metrics)."""
    start = len(ID_COLUMNS)
    end = list(table.columns).index("optimal_return")
    return list(table.columns[start:end])


def condition_columns(table: pd.DataFrame) -> list[str]:
    """What defines a condition (a curve): the label and the config columns, except those
    that merely repeat the seed (e.g. ``features.seed: ${seed}``)."""
    seeds = table["seed"].astype(str)
    columns = ["label"]
    for column in config_columns(table):
        if not (table[column].astype(str) == seeds).all():
            columns.append(column)
    return columns


def primary_metric(table: pd.DataFrame) -> str:
    """``eval/exact_return`` if the table has any, else ``eval/return``."""
    if "eval/exact_return" in table and table["eval/exact_return"].notna().any():
        return "eval/exact_return"
    return "eval/return"


def _groupby(table: pd.DataFrame, columns: Sequence[str]):
    return table.groupby(list(columns), sort=False, dropna=False)


def runs_table(curves: pd.DataFrame) -> pd.DataFrame:
    """One row per run: final value, area under the curve, near-optimal or not."""
    conditions = condition_columns(curves)
    rows = []
    for run_id, run in _groupby(curves, ["run_id"]):
        metric = primary_metric(run)
        series = run[["step", metric]].dropna()
        first = run.iloc[0]
        optimal = float(first["optimal_return"])
        final = float(series[metric].iloc[-1]) if len(series) else np.nan
        finished = first["status"] == "FINISHED"
        near = bool(finished and np.isfinite(optimal) and final >= near_optimal_threshold(optimal))
        rows.append(
            {
                "group": first["group"],
                "run_id": run_id[0] if isinstance(run_id, tuple) else run_id,
                **{c: first[c] for c in conditions},
                "seed": int(first["seed"]),
                "status": first["status"],
                "metric": metric,
                "final_step": int(series["step"].iloc[-1]) if len(series) else -1,
                "final": final if finished else np.nan,
                "auc": area_under_curve(series["step"], series[metric]) if finished else np.nan,
                "optimal_return": optimal,
                "near_optimal": near if np.isfinite(optimal) else np.nan,
            }
        )
    return pd.DataFrame(rows)


def summary_table(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per condition: seeds, final and AUC means with 95% CIs, near-optimal counts."""
    conditions = [c for c in runs.columns if c not in _RUN_FIELDS]
    rows = []
    for key, cell in _groupby(runs, conditions):
        key = key if isinstance(key, tuple) else (key,)
        finished = cell[cell["status"] == "FINISHED"]
        final, auc = mean_ci(finished["final"]), mean_ci(finished["auc"])
        optimal = float(cell["optimal_return"].iloc[0])
        row = {
            **dict(zip(conditions, key, strict=True)),
            "runs": len(cell),
            "failed": int((cell["status"] != "FINISHED").sum()),
            "seeds": " ".join(str(s) for s in sorted(cell["seed"])),
            "metric": cell["metric"].iloc[0],
            "final_step": int(cell["final_step"].max()),
            "final_mean": final.value,
            "final_low": final.low,
            "final_high": final.high,
            "auc_mean": auc.value,
            "auc_low": auc.low,
            "auc_high": auc.high,
            "optimal_return": optimal,
        }
        if np.isfinite(optimal):
            k = int(cell["near_optimal"].fillna(False).astype(bool).sum())
            rate = binomial_ci(k, len(cell))
            row.update(
                near_optimal_threshold=near_optimal_threshold(optimal),
                near_optimal=k,
                near_optimal_low=rate.low,
                near_optimal_high=rate.high,
            )
        rows.append(row)
    return pd.DataFrame(rows)


_RUN_FIELDS = {
    "group",
    "run_id",
    "seed",
    "status",
    "metric",
    "final_step",
    "final",
    "auc",
    "optimal_return",
    "near_optimal",
}


def write_curves(curves: pd.DataFrame, folder: Path) -> Path:
    """``curves.csv.gz`` of one group into ``folder`` (values to 10 significant digits)."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / PACKED
    curves.to_csv(path, index=False, float_format="%.10g", compression=GZIP)
    return path


def write_summaries(curves: pd.DataFrame, folder: Path) -> dict[str, Path]:
    """``runs.csv`` and ``summary.csv`` of one group's curves into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    runs = runs_table(curves)
    summary = summary_table(runs)
    paths = {"runs": folder / "runs.csv", "summary": folder / "summary.csv"}
    runs.to_csv(paths["runs"], index=False, float_format="%.10g")
    summary.to_csv(paths["summary"], index=False, float_format="%.6g")
    return paths


def write_tables(curves: pd.DataFrame, folder: Path) -> dict[str, Path]:
    """``curves.csv.gz``, ``runs.csv`` and ``summary.csv`` of one group into ``folder`` (what
    the run and the tables stages write, in one call)."""
    return {"packed": write_curves(curves, folder), **write_summaries(curves, folder)}


def read_curves(group: str, root: Path | None = None) -> pd.DataFrame:
    """``results/<group>/curves.csv.gz`` with config values as strings (as logged)."""
    path = (root or RESULTS) / group / PACKED
    table = pd.read_csv(path, dtype=str, keep_default_na=False, na_values=[""])
    for column in ("seed", "step"):
        table[column] = table[column].astype(int)
    for column in ("optimal_return", "wall_seconds", *CURVE_METRICS):
        if column in table:  # wall_seconds: absent from the tables written before it
            table[column] = pd.to_numeric(table[column], errors="coerce")
    for column in config_columns(table):
        table[column] = table[column].fillna("")
    return table


def export_group(group: str, runs: Iterable[Mapping], folder: Path | None = None) -> Path:
    """Read the metric series of ``runs`` (dicts from ``adapt.run.tracking.experiment_runs``: each
    run's ``metrics.csv`` artifact, one file, not a query per metric) and write the group's
    curves table, ``results/<group>/curves.csv.gz``."""
    from adapt.run.tracking import client, run_series

    mlflow_client = client()
    records = list(runs)
    histories = {r["run_id"]: run_series(r, HISTORY_KEYS, mlflow_client) for r in records}
    curves = curves_table(group, records, histories)
    return write_curves(curves, folder or RESULTS / group)


def main(argv: list[str] | None = None) -> int:
    """``python -m pipelines.export <group>``: ``runs.csv`` and ``summary.csv`` from the group's
    ``curves.csv.gz`` (the ``tables`` stage; reads no MLflow)."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m pipelines.export", description=main.__doc__)
    parser.add_argument("group", help="run group: a preset with pipeline.sweeps")
    parser.add_argument("--results", type=Path, default=RESULTS)
    args = parser.parse_args(argv)
    paths = write_summaries(read_curves(args.group, args.results), args.results / args.group)
    print(f"[{args.group}] wrote " + ", ".join(str(p) for p in paths.values()))
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main())
