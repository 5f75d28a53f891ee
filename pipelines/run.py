"""``python -m pipelines.run <group>``: the run stage of one run group of dvc.yaml.

1. Expands the group's jobs (``pipelines.spec``) for the profile of ``params.yaml``.
2. Looks them up in MLflow: a job is done when a FINISHED run of experiment ``<group>`` has
   exactly the job's resolved config *and* was produced by the current code (fingerprint of
   :data:`RESULT_CODE`: the core, ``adapt/runner.py`` and ``pyproject.toml``; tag
   ``pipeline.code``). A run that FAILED with a
   ``NumericalError`` (a diverging configuration) is a result too and is not retried.
3. Runs the missing jobs through the Hydra CLI — ``python -m adapt.train --multirun
   experiment=<group> <sweep> <profile overrides>`` — split by seed into up to ``--jobs``
   commands running side by side (default: the number of CPUs). Output of each command goes
   to ``multirun/pipeline/<group>/<attempt>/``.
4. Tags the runs (``pipeline.group``, ``pipeline.job``, ``pipeline.code``) and exports them to
   ``results/<group>/curves.csv.gz`` (``pipelines.export``; the ``tables`` stage summarises it).

Interrupting (Ctrl-C, SIGTERM) stops the commands (their current runs end KILLED); the next
invocation — e.g. ``dvc repro run@<group>`` — runs only what is still missing.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

from pipelines.spec import PROJECT_ROOT, GroupSpec, Job, job_key

STATE = PROJECT_ROOT / "multirun" / "pipeline"
TERMINAL_FAILURES = ("NumericalError",)


#: the code that decides a run's results: the core, the run path (adapt/runner.py) and the
#: pinned dependencies; dvc.yaml's run stages depend on exactly these (and on adapt/conf/).
#: Not in it: naming, the trial loop and the CLI (adapt/train.py), config validation
#: (adapt/config.py: its resolvers' values are in the resolved config every job is matched on),
#: tracking, sweeps, contours and pipelines/ (plotting, claims, export).
RESULT_CODE = (
    "adapt/envs",
    "adapt/features",
    "adapt/algorithms",
    "adapt/data.py",
    "adapt/evaluation.py",
    "adapt/exploration.py",
    "adapt/objectives.py",
    "adapt/policies.py",
    "adapt/runner.py",
    "adapt/sparse.py",
    "adapt/tabular.py",
    "pyproject.toml",
)
#: what else decides a sweep's trials and values (the contour stages' studies)
SWEEP_CODE = ("adapt/studies.py", "adapt/train.py", "hydra_plugins/adapt_sweeper")


def fingerprint_files(
    root: Path = PROJECT_ROOT, paths: tuple[str, ...] = RESULT_CODE
) -> list[Path]:
    """The files of ``paths`` (folders: their ``*.py``), sorted."""
    files: set[Path] = set()
    for name in paths:
        path = root / name
        files.update(path.rglob("*.py") if path.is_dir() else [path])
    return sorted(files)


def code_fingerprint(root: Path = PROJECT_ROOT, paths: tuple[str, ...] = RESULT_CODE) -> str:
    """sha1 of the code that produces runs (:data:`RESULT_CODE`, or ``paths``)."""
    digest = hashlib.sha1()
    for path in fingerprint_files(root, paths):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


# --- attempts: when each invocation started, with which code (finds runs of killed drivers) ---


def _state_file(group: str) -> Path:
    return STATE / group / "attempts.json"


def load_attempts(group: str) -> list[dict]:
    path = _state_file(group)
    return json.loads(path.read_text()) if path.exists() else []


def record_attempt(group: str, fingerprint: str, started_ms: int) -> None:
    path = _state_file(group)
    path.parent.mkdir(parents=True, exist_ok=True)
    attempts = [*load_attempts(group), {"code": fingerprint, "started_ms": started_ms}][-50:]
    path.write_text(json.dumps(attempts, indent=1))


def produced_by(run: dict, fingerprint: str, attempts: list[dict]) -> bool:
    """Whether ``run`` comes from the code ``fingerprint``: its tag, or — for a run left untagged
    by an interrupted driver — the code of the latest attempt started before it."""
    tagged = run["tags"].get("pipeline.code")
    if tagged is not None:
        return tagged == fingerprint
    before = [a for a in attempts if a["started_ms"] <= (run["start_time"] or 0)]
    return bool(before) and max(before, key=lambda a: a["started_ms"])["code"] == fingerprint


def is_terminal_failure(run: dict) -> bool:
    return run["status"] == "FAILED" and run["tags"].get("error", "").startswith(TERMINAL_FAILURES)


def match_runs(
    jobs: list[Job], runs: list[dict], fingerprint: str, attempts: list[dict]
) -> dict[str, dict]:
    """job key → its run: the latest FINISHED one, else the latest terminal failure."""
    wanted = {job.key for job in jobs}
    chosen: dict[str, dict] = {}
    for run in runs:  # oldest first: later ones win
        if run["status"] not in ("FINISHED", "FAILED") or not produced_by(
            run, fingerprint, attempts
        ):
            continue
        if run["status"] == "FAILED" and not is_terminal_failure(run):
            continue
        key = job_key(run["params"])
        if key not in wanted:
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


def plan_commands(spec: GroupSpec, todo: list[Job], parallel: int) -> list[Command]:
    """Commands that run exactly the ``todo`` jobs, costliest first.

    A sweep none of whose jobs is done runs as its own multirun, split by seed into up to
    ``parallel`` commands of about :data:`TARGET_SECONDS` (and into at least ``parallel``
    commands over the group, so that every CPU works). A partly done sweep runs one multirun
    per remaining combination, its overrides pinned and its missing seeds swept.
    """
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


def run_commands(commands: list[Command], parallel: int, folder: Path, log) -> list[int]:
    """Run the commands, at most ``parallel`` at a time (longest first); their exit codes.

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
                        f"  command {index + 1}/{len(commands)} ({len(command.jobs)} runs, sweep "
                        f"{command.sweep}) {status} in {time.monotonic() - started:.0f} s"
                    )
                    if process.returncode != 0:
                        tail = (folder / f"cmd{index}.log").read_text().splitlines()[-15:]
                        log("    " + "\n    ".join(tail))
        except KeyboardInterrupt:
            _terminate([p for p, _, _ in running.values()])
            raise
    return [codes[i] for i in range(len(commands))]


# --- the stage ------------------------------------------------------------------------------


def reconcile(spec: GroupSpec, fingerprint: str) -> dict[str, dict]:
    """Match the group's MLflow runs to its jobs and tag the matched runs."""
    from adapt.tracking import client, experiment_runs, set_run_tags

    mlflow_client = client()
    runs = experiment_runs(spec.group, mlflow_client)
    chosen = match_runs(spec.jobs, runs, fingerprint, load_attempts(spec.group))
    for key, run in chosen.items():
        tags = {"pipeline.group": spec.group, "pipeline.job": key, "pipeline.code": fingerprint}
        if any(run["tags"].get(k) != v for k, v in tags.items()):
            set_run_tags(run["run_id"], tags, mlflow_client)
            run["tags"].update(tags)
    return chosen


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m pipelines.run", description=__doc__.split("\n")[0]
    )
    parser.add_argument("group", help="run group, e.g. fig4_01 (a key of sweeps: in params.yaml)")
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

    spec = GroupSpec.load(args.group, args.profile)
    if args.dry_run:
        for sweep in range(len(spec.sweeps)):
            print(" ".join(spec.command(sweep)))
        return 0
    started = time.time()
    jobs = spec.jobs
    fingerprint = code_fingerprint()
    record_attempt(spec.group, fingerprint, int(time.time() * 1000))
    attempt = time.strftime("%Y%m%d-%H%M%S")
    chosen = reconcile(spec, fingerprint)
    log(
        f"profile {spec.profile}: {len(jobs)} runs, {len(chosen)} already done (code {fingerprint})"
    )
    try:
        for round_ in range(1, 4):
            todo = [job for job in jobs if job.key not in chosen]
            if not todo:
                break
            commands = plan_commands(spec, todo, args.jobs)
            estimate = sum(c.cost for c in commands) / max(1, min(args.jobs, len(commands)))
            log(
                f"round {round_}: {len(todo)} runs in {len(commands)} commands, "
                f"~{estimate / 60:.1f} min"
            )
            run_commands(commands, args.jobs, STATE / spec.group / f"{attempt}-{round_}", log)
            before = len(chosen)
            chosen = reconcile(spec, fingerprint)
            if len(chosen) == before:
                break  # no progress: the same commands would fail again
    except KeyboardInterrupt:
        chosen = reconcile(spec, fingerprint)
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
