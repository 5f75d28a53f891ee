"""``python -m pipelines.run <group>``: the run stage of one run group of dvc.yaml.

1. Expands the group's jobs (``pipelines.spec``: its preset's ``pipeline.sweeps``) for the
   profile of ``params.yaml``.
2. Looks them up in MLflow: a job is done when a FINISHED run of experiment ``<group>`` has
   exactly the job's resolved config *and* the job's results version (tag ``results.version``,
   :func:`adapt.version.job_version`, which every run gets when it starts). A run that FAILED
   with a ``NumericalError`` (a diverging configuration) is a result too and is not retried.
3. Runs the missing jobs through the Hydra CLI — ``python -m adapt.train --multirun
   experiment=<group> <sweep> <profile overrides>`` — split by seed into up to ``--jobs``
   commands running side by side (default: the number of CPUs). Output of each command goes
   to ``multirun/pipeline/<group>/<attempt>/``.
4. Tags the runs (``pipeline.group``, ``pipeline.job``) and exports them to
   ``results/<group>/curves.csv.gz`` (``pipelines.export``; the ``tables`` stage summarises it).

Interrupting (Ctrl-C, SIGTERM) stops the commands (their current runs end KILLED); the next
invocation — e.g. ``dvc repro run@<group>`` — runs only what is still missing.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import signal
import subprocess
import sys
import threading
import time
from collections import defaultdict
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from hydra import compose, initialize_config_dir

from adapt.run.cli import SKIP_FINISHED_ENV
from adapt.run.config import CONF_DIR
from adapt.version import job_key, job_version
from pipelines.spec import PROJECT_ROOT, GroupSpec, Job

STATE = PROJECT_ROOT / "multirun" / "pipeline"
TERMINAL_FAILURES = ("NumericalError",)
#: the tag of every run: its job's results version (adapt.run.cli.describe)
VERSION_TAG = "results.version"
#: a Hydra launcher (``hydra/launcher=<name>``: ``ray_cluster``, ``ray``, ``joblib``, ``slurm``)
#: that runs the experiment stages' jobs; unset, each stage runs them as local processes
LAUNCHER_ENV = "ADAPT_PIPELINE_LAUNCHER"


def launcher_overrides(environ: Mapping[str, str] = os.environ) -> list[str]:
    """``["hydra/launcher=<name>"]`` for ``$ADAPT_PIPELINE_LAUNCHER=<name>``, ``[]`` when unset.
    A name that is no option of Hydra's ``hydra/launcher`` group is a ValueError naming the
    options, before any job starts."""
    name = environ.get(LAUNCHER_ENV, "")
    if not name:
        return []
    override = f"hydra/launcher={name}"
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        try:
            compose("train", overrides=[override], return_hydra_config=True)
        except Exception as error:  # Hydra's MissingConfigException lists the options
            text = str(error).split("Available options in 'hydra/launcher':", 1)
            listed = text[1].split("Config search path", 1)[0] if len(text) == 2 else ""
            options = listed.split()
            known = f"not a Hydra launcher (one of: {', '.join(options)})" if options else error
            raise ValueError(f"{LAUNCHER_ENV}={name}: {known}") from None
    return [override]


def is_terminal_failure(run: dict) -> bool:
    return run["status"] == "FAILED" and run["tags"].get("error", "").startswith(TERMINAL_FAILURES)


def match_runs(jobs: list[Job], runs: list[dict]) -> dict[str, dict]:
    """job key → its run: the latest FINISHED one of the job's config and results version,
    else the latest terminal failure."""
    wanted = {job.key: job_version(job.params) for job in jobs}
    chosen: dict[str, dict] = {}
    for run in runs:  # oldest first: later ones win
        if run["status"] not in ("FINISHED", "FAILED"):
            continue
        if run["status"] == "FAILED" and not is_terminal_failure(run):
            continue
        key = job_key(run["params"])
        if key not in wanted or run["tags"].get(VERSION_TAG) != wanted[key]:
            continue
        previous = chosen.get(key)
        if previous is None or run["status"] == "FINISHED" or previous["status"] != "FINISHED":
            chosen[key] = run
    return chosen


# --- commands -------------------------------------------------------------------------------


@dataclass
class Command:
    sweep: int
    arguments: list[str]
    jobs: list[Job]
    #: ``hydra/launcher=<name>`` ($ADAPT_PIPELINE_LAUNCHER): the launcher runs the jobs
    launcher: list[str] = field(default_factory=list)

    @property
    def label(self) -> str:
        return f"{len(self.jobs)} runs, sweep {self.sweep}"

    @property
    def cost(self) -> float:
        return sum(estimate_seconds(job) for job in self.jobs)

    def argv(self, output: Path) -> list[str]:
        return [
            sys.executable,
            "-m",
            "adapt.train",
            "--multirun",
            *self.arguments,
            *self.launcher,
            # a job a launcher retries after its run FINISHED (a lost worker) ends at once
            f"+hydra.job.env_set.{SKIP_FINISHED_ENV}=1",
            f"hydra.sweep.dir={output}",
        ]


def estimate_seconds(job: Job) -> float:
    """A rough cost model (this machine, one core) used to order commands and print ETAs."""
    p = job.params
    steps = float(p.get("total_timesteps", 0))
    target = p.get("algorithm._target_", "")
    if "StableBaselines" in target:
        evals = steps / float(p.get("eval.every", 1000))
        return 2 + steps / 900 + evals * 0.5
    if "Reinforce" in target:
        return 2 + steps / 7000
    epochs = float(p.get("algorithm.epochs", 1))
    if p.get("algorithm.offline") == "True":
        return 2 + epochs * 0.015 + steps / 40000
    batches = steps / float(p.get("algorithm.batch_size", 1000))
    return 2 + batches * epochs * 0.002 + steps / 40000


def _chunks(items: list, parts: int) -> list[list]:
    parts = max(1, min(parts, len(items)))
    size, extra = divmod(len(items), parts)
    out, start = [], 0
    for i in range(parts):
        end = start + size + (1 if i < extra else 0)
        out.append(items[start:end])
        start = end
    return out


#: a sweep is split by seed into commands of about this many (estimated) seconds: a command
#: costs ~6 s of start-up (imports, the MLflow store), so cheap sweeps stay one command
TARGET_SECONDS = 40.0


def plan_commands(
    spec: GroupSpec, todo: list[Job], parallel: int, launcher: list[str] | None = None
) -> list[Command]:
    """Commands that run exactly the ``todo`` jobs, costliest first.

    A sweep none of whose jobs is done runs as its own multirun, split by seed into up to
    ``parallel`` commands of about :data:`TARGET_SECONDS` (and into at least ``parallel``
    commands over the group, so that every CPU works). A partly done sweep runs one multirun
    per remaining combination, its overrides pinned and its missing seeds swept. With a
    ``launcher`` (:func:`pipelines.spec.launcher_overrides`) a whole sweep is one command: the
    launcher spreads its jobs over the cluster.
    """
    if launcher:
        commands = plan_commands(spec, todo, 1)
        for command in commands:
            command.launcher = list(launcher)
        return commands
    todo_keys = {job.key for job in todo}
    commands: list[Command] = []
    whole: dict[int, list[Job]] = {}
    for sweep in range(len(spec.sweeps)):
        jobs = [job for job in spec.jobs if job.sweep == sweep]
        missing = [job for job in jobs if job.key in todo_keys]
        if not missing:
            continue
        if len(missing) == len(jobs):
            whole[sweep] = jobs
            continue
        by_rest: dict[tuple[str, ...], list[Job]] = defaultdict(list)
        for job in missing:
            by_rest[job.overrides_without_seed()].append(job)
        for rest, group_jobs in by_rest.items():
            seeds = sorted({job.seed for job in group_jobs}, key=int)
            commands.append(Command(sweep, [*rest, f"seed={','.join(seeds)}"], group_jobs))
    seeds = {s: sorted({job.seed for job in jobs}, key=int) for s, jobs in whole.items()}
    cost = {s: sum(estimate_seconds(job) for job in jobs) for s, jobs in whole.items()}
    pieces = {
        s: max(1, min(parallel, len(seeds[s]), math.ceil(cost[s] / TARGET_SECONDS))) for s in whole
    }
    while len(commands) + sum(pieces.values()) < parallel:
        splittable = [s for s in whole if pieces[s] < len(seeds[s])]
        if not splittable:
            break
        pieces[max(splittable, key=lambda s: cost[s] / pieces[s])] += 1
    for sweep, jobs in whole.items():
        for chunk in _chunks(seeds[sweep], pieces[sweep]):
            commands.append(
                Command(
                    sweep,
                    [*spec.arguments(sweep), f"seed={','.join(chunk)}"],
                    [job for job in jobs if job.seed in chunk],
                )
            )
    return sorted(commands, key=lambda c: -c.cost)


def _terminate(processes: list[subprocess.Popen], grace: float = 30.0) -> None:
    for process in processes:
        if process.poll() is None:
            process.send_signal(signal.SIGTERM)
    deadline = time.monotonic() + grace
    for process in processes:
        try:
            process.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            process.kill()


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


@contextlib.contextmanager
def _terminate_as_interrupt():
    """SIGTERM (``kill``, dvc, a CI timeout) raises KeyboardInterrupt inside the block, as
    Ctrl-C does, so the children started there are stopped too instead of orphaned."""
    if threading.current_thread() is not threading.main_thread():
        yield  # only the main thread may set handlers; its own handler then applies
        return
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def run_commands(commands: list, parallel: int, folder: Path, log) -> list[int]:
    """Run the commands (:class:`Command`, or anything with its ``argv(output)`` and ``label``),
    at most ``parallel`` at a time, in order; their exit codes.

    Ctrl-C or SIGTERM stops the running commands (SIGTERM to each, then SIGKILL after a grace
    period) and re-raises KeyboardInterrupt."""
    folder.mkdir(parents=True, exist_ok=True)
    queue = list(enumerate(commands))
    running: dict[int, tuple[subprocess.Popen, float, object]] = {}
    codes: dict[int, int] = {}
    with _terminate_as_interrupt():
        try:
            while queue or running:
                while queue and len(running) < parallel:
                    index, command = queue.pop(0)
                    logfile = (folder / f"cmd{index}.log").open("w")
                    logfile.write(" ".join(command.argv(folder / f"cmd{index}")) + "\n")
                    logfile.flush()
                    process = subprocess.Popen(
                        command.argv(folder / f"cmd{index}"),
                        cwd=PROJECT_ROOT,
                        stdout=logfile,
                        stderr=subprocess.STDOUT,
                    )
                    running[index] = (process, time.monotonic(), logfile)
                time.sleep(0.2)
                for index, (process, started, logfile) in list(running.items()):
                    if process.poll() is None:
                        continue
                    logfile.close()
                    codes[index] = process.returncode
                    del running[index]
                    command = commands[index]
                    status = "ok" if process.returncode == 0 else f"exit {process.returncode}"
                    log(
                        f"  command {index + 1}/{len(commands)} ({command.label}) {status} in "
                        f"{time.monotonic() - started:.0f} s"
                    )
                    if process.returncode != 0:
                        tail = (folder / f"cmd{index}.log").read_text().splitlines()[-15:]
                        log("    " + "\n    ".join(tail))
        except KeyboardInterrupt:
            _terminate([p for p, _, _ in running.values()])
            raise
    return [codes[i] for i in range(len(commands))]


# --- the stage ------------------------------------------------------------------------------


def reconcile(spec: GroupSpec) -> dict[str, dict]:
    """Match the group's MLflow runs to its jobs and tag the matched runs (after ending KILLED
    the runs a killed process left RUNNING: :func:`adapt.run.tracking.reap_dead_runs`)."""
    from adapt.run.tracking import client, experiment_runs, reap_dead_runs, set_run_tags

    mlflow_client = client()
    reap_dead_runs(mlflow_client)
    runs = experiment_runs(spec.group, mlflow_client)
    chosen = match_runs(spec.jobs, runs)
    for key, run in chosen.items():
        tags = {"pipeline.group": spec.group, "pipeline.job": key}
        if any(run["tags"].get(k) != v for k, v in tags.items()):
            set_run_tags(run["run_id"], tags, mlflow_client)
            run["tags"].update(tags)
    return chosen


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m pipelines.run", description=__doc__.split("\n")[0]
    )
    parser.add_argument("group", help="run group: a preset with pipeline.sweeps")
    parser.add_argument("--profile", choices=("smoke", "full"), help="default: params.yaml's")
    parser.add_argument(
        "--jobs",
        type=int,
        default=int(os.environ.get("ADAPT_PIPELINE_JOBS", os.cpu_count() or 1)),
        help="commands run side by side (env ADAPT_PIPELINE_JOBS; default: CPUs)",
    )
    parser.add_argument("--dry-run", action="store_true", help="print the commands, run nothing")
    parser.add_argument("--no-export", action="store_true", help="run, but write no tables")
    args = parser.parse_args(argv)

    def log(message: str) -> None:
        print(f"[{args.group}] {message}", flush=True)

    try:
        spec = GroupSpec.load(args.group, args.profile)
        launcher = launcher_overrides()
    except ValueError as error:  # params.yaml (ParamsError), the group, the profile: one line
        print(f"error: {error}", file=sys.stderr)
        return 2
    if args.dry_run:
        for sweep in range(len(spec.sweeps)):
            print(" ".join([*spec.command(sweep), *launcher]))
        return 0
    started = time.time()
    jobs = spec.jobs
    attempt = time.strftime("%Y%m%d-%H%M%S")
    chosen = reconcile(spec)
    versions = " ".join(sorted({job_version(job.params) for job in jobs}))
    log(f"profile {spec.profile}: {len(jobs)} runs, {len(chosen)} done (results {versions})")
    try:
        for round_ in range(1, 4):
            todo = [job for job in jobs if job.key not in chosen]
            if not todo:
                break
            commands = plan_commands(spec, todo, args.jobs, launcher)
            # a launcher's commands only wait on its cluster: all of them at once
            parallel = len(commands) if launcher else args.jobs
            estimate = sum(c.cost for c in commands) / max(1, min(parallel, len(commands)))
            where = f" through {launcher[0]}" if launcher else f", ~{estimate / 60:.1f} min"
            log(f"round {round_}: {len(todo)} runs in {len(commands)} commands{where}")
            run_commands(commands, parallel, STATE / spec.group / f"{attempt}-{round_}", log)
            before = len(chosen)
            chosen = reconcile(spec)
            if len(chosen) == before:
                break  # no progress: the same commands would fail again
    except KeyboardInterrupt:
        chosen = reconcile(spec)
        log(f"interrupted: {len(chosen)}/{len(jobs)} runs done; run again to resume")
        return 130
    missing = [job for job in jobs if job.key not in chosen]
    if missing:
        log(f"{len(missing)} runs have no result, e.g.: {' '.join(missing[0].overrides)}")
        return 1
    failed = [run for run in chosen.values() if run["status"] != "FINISHED"]
    if failed:
        log(f"{len(failed)} runs FAILED (kept as results): {failed[0]['tags'].get('error', '')}")
    if not args.no_export:
        from pipelines.export import export_group

        ordered = [chosen[job.key] for job in jobs]
        started_export = time.time()
        path = export_group(spec.group, ordered)
        log(f"wrote {path.relative_to(PROJECT_ROOT)} in {time.time() - started_export:.0f} s")
    log(f"done in {time.time() - started:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
