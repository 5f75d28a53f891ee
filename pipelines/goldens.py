"""Golden runs: committed runs re-run for their first checkpoints, guarding the results version.

A golden (``tests/goldens/<name>.yaml``) names one committed run of a run group by the values of
its table columns (``where``: label, seed and what else tells it apart in
``results/<group>/curves.csv.gz``), and holds its resolved config and the metrics its first
``checkpoints`` evaluation points logged (YAML floats: Python's shortest repr, which reads back
as the same float). Re-running it
(:func:`replay`) must give

1. the recorded floats, bit for bit, and
2. the committed table's rows of that run at those steps (written to 10 significant digits).

A difference is a change of behaviour: bump :data:`adapt.version.RESULTS_VERSION`, regenerate
the stages it makes stale, then record the goldens again (CONTRIBUTING.md):

    python -m pipelines.goldens record tests/goldens/*.yaml
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd
import yaml
from omegaconf import OmegaConf

from adapt.run.build import build
from adapt.run.tracking import flatten
from adapt.version import job_version
from pipelines.export import CURVE_METRICS, RESULTS
from pipelines.index import INDEX, components, load_index, stages_using

#: metrics compared: the curves' and, per epoch, the objective of online runs too
REPLAYED = (*CURVE_METRICS, "eval/optimal_return")
Series = dict[str, dict[int, float]]


class EnoughCheckpoints(Exception):
    """Raised by the replay's monitor once it has seen the checkpoints asked for."""


@dataclass
class Golden:
    """One golden run, as committed."""

    path: Path
    group: str
    where: dict[str, str]
    checkpoints: int
    config: dict[str, Any]
    values: dict[str, dict[int, float]]  # metric → step → value
    results_version: str

    @classmethod
    def load(cls, path: Path) -> Golden:
        data = yaml.safe_load(path.read_text())
        values = {
            k: {int(s): float(v) for s, v in steps.items()} for k, steps in data["values"].items()
        }
        return cls(
            path,
            data["group"],
            {str(k): str(v) for k, v in data["where"].items()},
            int(data["checkpoints"]),
            data["config"],
            values,
            str(data["results_version"]),
        )

    @property
    def name(self) -> str:
        return self.path.stem

    def write(self) -> None:
        data = {
            "group": self.group,
            "where": self.where,
            "checkpoints": self.checkpoints,
            "results_version": self.results_version,
            "values": {k: dict(sorted(v.items())) for k, v in sorted(self.values.items())},
            "config": self.config,
        }
        header = (
            f"# Golden run {self.name} (pipelines/goldens.py): the run of results/{self.group}/"
            "curves.csv.gz where the columns equal `where`,\n# re-run for its first "
            "`checkpoints` evaluation points. Written by `python -m pipelines.goldens record`.\n"
        )
        self.path.write_text(header + yaml.safe_dump(data, sort_keys=False, width=100))


def replay(config: Mapping[str, Any], checkpoints: int) -> Series:
    """Build ``config`` (:func:`adapt.run.build.build`) and train it until its ``checkpoints``-th
    evaluation point (the initial policy's is the first); every metric logged until then, the
    last value of each (metric, step) kept, as the MLflow run's ``metrics.csv`` keeps it."""

    cfg = OmegaConf.create(dict(config))
    cfg.progress = False
    run = build(cfg)
    series: Series = {}

    def log(key: str, value: float, step: int) -> None:
        series.setdefault(key, {})[int(step)] = float(value)

    monitor = run.monitor(log)
    checkpoint = monitor.on_checkpoint

    def counted(step: int, final: bool = False) -> None:
        checkpoint(step, final)
        if len(monitor.history) >= checkpoints:
            raise EnoughCheckpoints

    monitor.on_checkpoint = counted  # type: ignore[method-assign]
    try:
        run.learn(monitor)
    except EnoughCheckpoints:
        pass
    finally:
        monitor.close()
    last = int(monitor.history[-1]["step"])
    return {
        k: {s: v for s, v in steps.items() if s <= last}
        for k, steps in series.items()
        if k in REPLAYED
    }


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a.hex() == b.hex()


def bit_differences(golden: Golden, series: Series) -> list[str]:
    """Where the replay's floats differ from the recorded ones (any bit)."""
    recorded = golden.values
    out = []
    for key in sorted(set(recorded) | set(series)):
        want, got = recorded.get(key, {}), series.get(key, {})
        for step in sorted(set(want) | set(got)):
            if step not in want or step not in got or not _same(want[step], got[step]):
                out.append(
                    f"{key} at step {step}: recorded {want.get(step)!r}, now {got.get(step)!r}"
                )
    return out


def committed_rows(golden: Golden, results: Path = RESULTS) -> pd.DataFrame:
    """The committed curve rows of the golden's run (exactly one run must match ``where``)."""
    table = pd.read_csv(results / golden.group / "curves.csv.gz", dtype=str, keep_default_na=False)
    rows = table
    for column, value in golden.where.items():
        rows = rows[rows[column] == value]
    runs = rows["run_id"].unique()
    if len(runs) != 1:
        raise ValueError(f"{golden.name}: {len(runs)} runs of {golden.group} match {golden.where}")
    return rows


def table_differences(golden: Golden, series: Series, results: Path = RESULTS) -> list[str]:
    """Where the replay differs from the committed table (its 10 significant digits), at every
    step up to the last the replay logged of each metric."""
    rows = committed_rows(golden, results)
    out = []
    for metric in CURVE_METRICS:
        replayed = series.get(metric, {})
        if metric not in rows or not replayed or not (rows[metric] != "").any():
            continue  # e.g. online runs' per-epoch objective: not a column of the table
        last = max(replayed)
        for _, row in rows[rows["step"].astype(int) <= last].iterrows():
            step = int(row["step"])
            value = replayed.get(step)
            got = "" if value is None else f"{value:.10g}"
            if got != row[metric]:
                out.append(
                    f"{metric} at step {step}: committed {row[metric] or '-'}, now {got or '-'}"
                )
    if not any(
        metric in rows and series.get(metric) and (rows[metric] != "").any()
        for metric in CURVE_METRICS
    ):
        out.append("no metric of the table was replayed")
    return out


def bump_message(golden: Golden, problems: list[str]) -> str:
    """The one message of a golden that changed: what changed, and what to do about it."""

    used = sorted(components(flatten(golden.config)))
    lines = [
        f"golden run {golden.name} ({golden.group}, {golden.where}) changed: "
        + "; ".join(problems[:3])
        + (f" (+{len(problems) - 3} more)" if len(problems) > 3 else ""),
        "A change of behaviour: bump RESULTS_VERSION in adapt/version.py — '*' for the core, or "
        "the entry of the one component you changed — then `dvc repro` the stages it makes "
        "stale and `python -m pipelines.goldens record tests/goldens/*.yaml` (CONTRIBUTING.md).",
    ]
    if INDEX.exists():
        index = load_index()
        every = [f"run@{g}" for g in index["run"]] + [f"sweep@{f}" for f in index["sweep"]]
        lines.append(f"Bumping '*' makes all {len(every)} experiment stages stale.")
        for component in used:
            stale = stages_using(index, component)
            lines.append(f"Bumping '{component}' makes {len(stale)} stale: {' '.join(stale)}")
    return "\n".join(lines)


def record(golden: Golden) -> Golden:
    """Re-run the golden's config and keep what it logs now, under the current version."""

    series = replay(golden.config, golden.checkpoints)
    golden.values = series
    golden.results_version = job_version(flatten(golden.config))
    return golden


def main(argv: Iterable[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pipelines.goldens", description=__doc__)
    parser.add_argument("command", choices=("check", "record"))
    parser.add_argument("goldens", nargs="+", type=Path)
    args = parser.parse_args(list(argv) if argv is not None else None)
    failed = 0
    for path in args.goldens:
        golden = Golden.load(path)
        if args.command == "record":
            record(golden).write()
            print(f"{golden.name}: recorded {sum(map(len, golden.values.values()))} values")
            continue
        series = replay(golden.config, golden.checkpoints)
        problems = bit_differences(golden, series) + table_differences(golden, series)
        failed += bool(problems)
        print(f"{golden.name}: " + ("ok" if not problems else "; ".join(problems[:3])))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
