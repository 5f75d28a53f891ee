"""``python -m pipelines.cluster``: every stale experiment stage of ``dvc repro`` at once on a
cluster, then ``dvc repro`` itself.

DVC runs its stages one after another, so on a cluster a plain ``dvc repro`` would keep one run
group or one figure's studies in flight at a time. With ``ADAPT_PIPELINE_LAUNCHER=<launcher>``
(``ray_cluster``: Hydra's Ray launcher on ``$RAY_ADDRESS``; pipelines/spec.py) this driver

1. brings the index up to date (``dvc repro index``: it decides which stages are stale);
2. starts, side by side, every stale stage's jobs without writing its table: ``pipelines.run
   <group> --no-export`` for each ``run@<group>``, ``pipelines.contour <figure> --sweeps-only``
   for each ``sweep@<figure>`` (once per set of studies: a figure pair's second figure finds
   its studies complete). Each of these only waits on the cluster, whose scheduler overlaps all
   their jobs;
3. runs ``dvc repro``: its stages find their jobs done in MLflow and their studies complete, and
   write the same tables and the same ``dvc.lock`` as a run on one machine.

Why one driver and not DVC's queue (``dvc exp run --queue``, ``dvc queue start -j``): the queue
runs whole experiments in workspaces of its own and keeps their results as experiment refs, not
this checkout's ``dvc.lock``, and it does not split a stage's jobs. Stopped (Ctrl-C, SIGTERM,
kill), nothing is lost: the finished runs and trials are in MLflow and the studies, and the next
call starts only what is missing.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from pipelines.run import LAUNCHER_ENV, STATE, launcher_overrides, run_commands
from pipelines.spec import PROJECT_ROOT

DVC = [sys.executable, "-m", "dvc"]


@dataclass
class StageJobs:
    """The command that runs one experiment stage's jobs, writing no table."""

    stage: str  # run@<group> or sweep@<figure>

    @property
    def label(self) -> str:
        return self.stage

    def argv(self, output: Path) -> list[str]:
        kind, name = self.stage.split("@", 1)
        if kind == "run":
            return [sys.executable, "-m", "pipelines.run", name, "--no-export"]
        return [sys.executable, "-m", "pipelines.contour", name, "--sweeps-only"]


def stale_stages(status: dict) -> list[str]:
    """The experiment stages (``run@``, ``sweep@``) among ``dvc status --json``'s."""
    return sorted(s for s in status if s.split("@", 1)[0] in ("run", "sweep") and "@" in s)


def one_per_study_set(stages: list[str], contours: dict) -> list[str]:
    """``stages`` without the ``sweep@`` stages whose studies an earlier one runs (a figure
    pair's panels are the same presets: results/index.yaml ``contours``)."""
    kept, seen = [], set()
    for stage in stages:
        kind, name = stage.split("@", 1)
        if kind == "sweep":
            panels = frozenset(contours[name]["panels"])
            overlapping = [s for s in seen if s & panels]
            if panels in seen:
                continue
            if overlapping:
                raise ValueError(
                    f"{stage}: shares some studies with another figure's: run it alone after "
                    "(dvc repro -s)"
                )
            seen.add(panels)
        kept.append(stage)
    return kept


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m pipelines.cluster", description=__doc__.split("\n")[0]
    )
    parser.add_argument(
        "targets", nargs="*", help="stages to bring up to date, as dvc repro takes them (all)"
    )
    parser.add_argument("--dry-run", action="store_true", help="list the stages, run nothing")
    args = parser.parse_args(argv)
    log = lambda message: print(f"[cluster] {message}", flush=True)  # noqa: E731
    try:
        launcher = launcher_overrides()
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    if not launcher:
        print(
            f"error: {LAUNCHER_ENV} is not set: name the Hydra launcher of the cluster "
            f"(e.g. {LAUNCHER_ENV}=ray_cluster with RAY_ADDRESS; docs/guide/parallel.md)",
            file=sys.stderr,
        )
        return 2
    if subprocess.run([*DVC, "repro", "index"], cwd=PROJECT_ROOT).returncode:
        return 1
    from pipelines.index import load_index

    status = subprocess.run(
        [*DVC, "status", "--json", *args.targets],
        cwd=PROJECT_ROOT,
        capture_output=True,
        text=True,
    )
    if status.returncode:
        print(f"error: dvc status: {status.stderr.strip()}", file=sys.stderr)
        return 1
    try:
        stages = one_per_study_set(
            stale_stages(json.loads(status.stdout or "{}")), load_index()["contours"]
        )
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    log(f"{len(stages)} stages to run through {launcher[0]}: {' '.join(stages) or '-'}")
    if args.dry_run:
        return 0
    started = time.time()
    folder = STATE / "cluster" / time.strftime("%Y%m%d-%H%M%S")
    try:
        codes = run_commands([StageJobs(s) for s in stages], max(1, len(stages)), folder, log)
    except KeyboardInterrupt:
        log("interrupted: finished runs and trials are kept; run again to resume")
        return 130
    failed = [s for s, code in zip(stages, codes, strict=True) if code]
    log(f"jobs done in {time.time() - started:.0f} s; failed: {' '.join(failed) or 'none'}")
    return subprocess.run([*DVC, "repro", *args.targets], cwd=PROJECT_ROOT).returncode


if __name__ == "__main__":
    sys.exit(main())
