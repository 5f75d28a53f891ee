"""``python -m pipelines.makespan``: how long the experiments of the committed tables take on k
CPUs, replaying each job's measured wall time through the cluster's scheduling (issue 34).

A job is what one CPU runs from start to end (docs/guide/parallel.md, "The DVC pipeline on the
cluster"):

* a run of a run group (``run@<group>``): its ``wall_seconds`` in
  ``results/<group>/curves.csv.gz`` (MLflow's start to end), or, in a table written before that
  column, in the group's episode table (``results/episodes/<group>.csv.gz``: bsuite's groups);
* a study of a contour figure (``sweep@<figure>``): its trials run one after another, each on
  one CPU, so the study is one job of its trials' summed ``wall_seconds``
  (``results/<figure>/trials.csv``; a figure pair's shared studies once).

Every job is ready at once (``pipelines.cluster`` starts every stale stage side by side), and a
free CPU takes the next one: in the order the index lists the stages (``fifo``), or the longest
first (``longest``: Graham's LPT list scheduling, within 4/3 of the best schedule). No schedule
beats the lower bound: the longest job (the critical path) or the total over k, whichever is
more. A job without a measured time is counted, never guessed: the output says how many.

    python -m pipelines.makespan                     # 2, 8, 32, 128 CPUs: a Markdown table
    python -m pipelines.makespan --cpus 4 16
"""

from __future__ import annotations

import argparse
import heapq
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from pipelines.episodes import RUN
from pipelines.index import load_index

RESULTS = Path(__file__).resolve().parents[1] / "results"
CPUS = (2, 8, 32, 128)


@dataclass(frozen=True)
class Job:
    """One job of an experiment stage and its measured wall time."""

    stage: str  # run@<group> or sweep@<figure>
    name: str  # the run's id, or the study's name
    seconds: float


def list_schedule(seconds: Iterable[float], cpus: int) -> float:
    """The makespan of jobs all ready at time 0, each taken in turn by the CPU that frees first
    (greedy list scheduling); ``cpus`` ≥ 1."""
    if cpus < 1:
        raise ValueError(f"cpus={cpus}: at least 1")
    free = [0.0] * cpus
    for duration in seconds:
        heapq.heapreplace(free, free[0] + duration)
    return max(free)


def lower_bound(seconds: Sequence[float], cpus: int) -> float:
    """No schedule on ``cpus`` CPUs ends sooner: the longest job, or the total over ``cpus``."""
    return max(max(seconds, default=0.0), sum(seconds) / cpus)


def makespans(jobs: Sequence[Job], cpus: Iterable[int] = CPUS) -> pd.DataFrame:
    """Per CPU count: the makespan in index order (``fifo_s``), longest first (``longest_s``),
    and the lower bound (``bound_s``)."""
    seconds = [job.seconds for job in jobs]
    longest = sorted(seconds, reverse=True)
    return pd.DataFrame(
        [
            {
                "cpus": k,
                "fifo_s": list_schedule(seconds, k),
                "longest_s": list_schedule(longest, k),
                "bound_s": lower_bound(seconds, k),
            }
            for k in cpus
        ]
    )


def _run_walls(group: str, results: Path) -> pd.Series:
    """The measured wall seconds of ``group``'s runs: its curves' ``wall_seconds``, else its
    episode table's (one per run); empty where neither has them."""
    curves = results / group / "curves.csv.gz"
    if curves.exists():
        table = pd.read_csv(curves, usecols=lambda c: c in ("run_id", "wall_seconds"))
        if "wall_seconds" in table and table["wall_seconds"].notna().any():
            return table.groupby("run_id", sort=False)["wall_seconds"].first().dropna()
    episodes = results / "episodes" / f"{group}.csv.gz"
    if episodes.exists():
        # one wall time per run, on each of its rows: the compact table is enough (no expand)
        table = pd.read_csv(episodes, usecols=[*RUN, "wall_seconds"])
        walls = table.groupby(RUN, sort=False)["wall_seconds"].first()
        walls.index = [f"{agent} seed={seed} n={size}" for agent, seed, size in walls.index]
        return walls.dropna()
    return pd.Series(dtype=float)


def measured_jobs(
    index: dict, results: Path = RESULTS
) -> tuple[list[Job], dict[str, int]]:
    """The jobs of the index's experiment stages with a measured wall time, in index order,
    and per stage how many of its jobs have none."""
    jobs: list[Job] = []
    unmeasured: dict[str, int] = {}
    for group in index["run_groups"]:
        stage = f"run@{group}"
        walls = _run_walls(group, results)
        jobs.extend(Job(stage, str(name), float(s)) for name, s in walls.items())
        missing = int(index["run"][group]["count"]) - len(walls)
        if missing > 0:
            unmeasured[stage] = missing
    seen: set[str] = set()
    for figure in index["contours"]:
        stage = f"sweep@{figure}"
        table = results / figure / "trials.csv"
        trials = pd.read_csv(table) if table.exists() else pd.DataFrame(columns=["study"])
        studies = [s for s in dict.fromkeys(trials["study"]) if s not in seen]
        if not studies and trials["study"].isin(seen).any():
            continue  # the second figure of a pair: its studies are counted
        walls = trials.get("wall_seconds", pd.Series(index=trials.index, dtype=float))
        measured = 0
        for study in studies:
            seen.add(study)
            own = walls[trials["study"] == study]
            if len(own) and own.notna().all():
                jobs.append(Job(stage, study, float(own.sum())))
                measured += 1
        missing = int(index["sweep"][figure]["count"]) - measured
        if missing > 0:
            unmeasured[stage] = missing
    return jobs, unmeasured


def _hours(seconds: float) -> str:
    return f"{seconds / 3600:.2f} h"


def markdown(jobs: Sequence[Job], unmeasured: dict[str, int], cpus: Iterable[int]) -> str:
    """The makespan table, the critical path and the coverage, as Markdown."""
    lines = [
        "| CPUs | index order | longest first | lower bound |",
        "|---|---|---|---|",
    ]
    for row in makespans(jobs, cpus).itertuples():
        lines.append(
            f"| {row.cpus} | {_hours(row.fifo_s)} | {_hours(row.longest_s)} | "
            f"{_hours(row.bound_s)} |"
        )
    longest = sorted(jobs, key=lambda job: -job.seconds)[:5]
    lines += [
        "",
        f"{len(jobs)} jobs measured, {sum(j.seconds for j in jobs) / 3600:.2f} h of CPU. "
        "Critical path (the longest jobs): "
        + ", ".join(f"{j.stage} {j.name} {j.seconds:,.0f} s" for j in longest)
        + ".",
    ]
    if unmeasured:
        lines.append(
            f"Not measured (no wall time in the committed tables): {sum(unmeasured.values())} "
            f"jobs of {len(unmeasured)} stages: "
            + ", ".join(f"{stage} ({count})" for stage, count in unmeasured.items())
            + "."
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m pipelines.makespan", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--cpus", type=int, nargs="+", default=list(CPUS))
    args = parser.parse_args(argv)
    if any(k < 1 for k in args.cpus):
        parser.error(f"--cpus {' '.join(map(str, args.cpus))}: each at least 1")
    jobs, unmeasured = measured_jobs(load_index())
    if not jobs:
        parser.exit(1, "no job of the committed tables has a wall time\n")
    print(markdown(jobs, unmeasured, args.cpus))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
