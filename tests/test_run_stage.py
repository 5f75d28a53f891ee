"""The run stage (pipelines/spec.py, pipelines/run.py): jobs, matching, planning, signals."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pipelines import run, spec

ROOT = Path(__file__).resolve().parents[1]


# --- specs, matching, planning ----------------------------------------------------------------


def test_sweep_overrides_follow_the_basic_sweeper() -> None:
    jobs = spec.sweep_overrides(
        {"seed": "range(3)", "env": "a,b"}, ["experiment=x", "seed=0,1", "algorithm.lr=0.1"]
    )
    assert len(jobs) == 4  # the command line's seed=0,1 replaces the preset's range(3)
    assert ["seed=0", "env=a", "experiment=x", "algorithm.lr=0.1"] in jobs


def test_sweep_overrides_equal_the_basic_sweepers_old_output() -> None:
    """Literal output of ``BasicSweeper.split_arguments`` (hydra 1.3.8), which spec.py used."""
    jobs = spec.sweep_overrides(
        {"algorithm.batch_size": "choice(100,200)"},
        ["experiment=x", "seed=range(0,4,2)", "+extra=1", "~foo", "n=5,7", "a=1", "a=2,3"],
    )
    first = ["algorithm.batch_size=100", "experiment=x", "seed=0", "+extra=1", "~foo=null"]
    assert jobs[:3] == [[*first, "n=5", "a=2"], [*first, "n=5", "a=3"], [*first, "n=7", "a=2"]]
    assert len(jobs) == 16 and jobs[-1][0] == "algorithm.batch_size=200"
    assert jobs[-1][2:] == ["seed=2", "+extra=1", "~foo=null", "n=7", "a=3"]
    assert spec.sweep_overrides({}, ["a=1", "b=x,y", "a=2,3", "c='q r',\"s\""]) == [
        ["a=2", "b=x", "c='q r'"],
        ["a=2", "b=x", 'c="s"'],
        ["a=2", "b=y", "c='q r'"],
        ["a=2", "b=y", 'c="s"'],
        ["a=3", "b=x", "c='q r'"],
        ["a=3", "b=x", 'c="s"'],
        ["a=3", "b=y", "c='q r'"],
        ["a=3", "b=y", 'c="s"'],
    ]


def test_group_spec_from_params() -> None:
    params = {
        "profile": "smoke",
        "sweeps": {"fig4_03": ["algorithm=adapt algorithm.objective=printed,consistent"]},
        "smoke": {"fig4_03": "seed=0,1 algorithm.epochs=5"},
        "full": {"fig4_03": ""},
    }
    group = spec.GroupSpec.load("fig4_03", params=params)
    assert group.arguments(0) == [
        "experiment=fig4_03",
        "algorithm=adapt",
        "algorithm.objective=printed,consistent",
        "seed=0,1",
        "algorithm.epochs=5",
        "progress=false",
    ]
    assert spec.GroupSpec.load("fig4_03", "full", params).profile_overrides == []
    with pytest.raises(ValueError, match="profile"):
        spec.GroupSpec.load("fig4_03", "huge", params)


def test_expand_jobs_of_a_real_preset() -> None:
    jobs = spec.expand_jobs(
        "fig4_03", [["experiment=fig4_03", "seed=0,1", "total_timesteps=800", "algorithm.epochs=5"]]
    )
    assert len(jobs) == 2 and len({j.key for j in jobs}) == 2
    assert jobs[0].params["total_timesteps"] == "800" and jobs[0].params["algorithm.epochs"] == "5"
    assert jobs[1].seed == "1" and jobs[0].experiment_name == "fig4_03"


def _job(sweep, seed, extra="x=1"):
    params = {"seed": str(seed), "experiment_name": "g", "x": extra}
    return spec.Job(sweep, (f"seed={seed}", extra), params, spec.job_key(params))


def _run(job, status="FINISHED", code="abc", start=10, tags=None):
    tags = {"pipeline.code": code} if tags is None else tags
    return {
        "run_id": f"r{job.key}{status}{start}",
        "status": status,
        "start_time": start,
        "params": job.params,
        "tags": tags,
    }


def test_match_runs_uses_config_code_and_status() -> None:
    jobs = [_job(0, s) for s in range(5)]
    runs = [
        _run(jobs[0]),
        _run(jobs[1], code="old"),  # other code: not this job's result
        _run(jobs[2], status="KILLED"),  # interrupted: to be re-run
        _run(jobs[3], status="FAILED", tags={"pipeline.code": "abc", "error": "NumericalError: x"}),
        _run(jobs[4], tags={}, start=50),  # untagged, started after an attempt with this code
    ]
    attempts = [{"code": "old", "started_ms": 0}, {"code": "abc", "started_ms": 40}]
    chosen = run.match_runs(jobs, runs, "abc", attempts)
    assert set(chosen) == {jobs[0].key, jobs[3].key, jobs[4].key}
    failed_other = _run(jobs[2], status="FAILED", tags={"pipeline.code": "abc", "error": "OSError"})
    assert jobs[2].key not in run.match_runs(jobs, [failed_other], "abc", attempts)
    untagged_early = _run(jobs[4], tags={}, start=20)  # started during the "old" attempt
    assert run.match_runs(jobs, [untagged_early], "abc", attempts) == {}


def test_plan_commands_split_whole_sweeps_and_pin_partial_ones() -> None:
    class Spec:
        sweeps = [["a"], ["b"]]
        jobs = [_job(0, s, "x=1") for s in range(4)] + [_job(1, s, "x=2") for s in range(4)]

        def arguments(self, sweep):
            return ["experiment=g", *self.sweeps[sweep]]

    group = Spec()
    todo = group.jobs[:4] + group.jobs[6:]  # sweep 0 whole, sweep 1 partly done
    commands = run.plan_commands(group, todo, parallel=2)
    covered = sorted(j.key for c in commands for j in c.jobs)
    assert covered == sorted(j.key for j in todo)
    partial = [c for c in commands if c.sweep == 1]
    assert len(partial) == 1 and partial[0].arguments == ["x=2", "seed=2,3"]
    whole = [c for c in commands if c.sweep == 0]
    assert all(c.arguments[:2] == ["experiment=g", "a"] for c in whole)
    assert sum(len(c.jobs) for c in whole) == 4


_SLEEPING_COMMANDS = """
import os, sys, time
from pathlib import Path
from pipelines.run import run_commands

class Sleeper:  # a Command whose process writes its pid and sleeps
    sweep, jobs = 0, []
    def argv(self, output):
        code = f"import os, time; open({str(output) + '.pid'!r}, 'w').write(str(os.getpid()))"
        return [sys.executable, "-c", code + "; time.sleep(120)"]

folder = Path(sys.argv[1])
run_commands([Sleeper(), Sleeper()], 2, folder, print)
"""


def test_sigterm_stops_the_commands_of_a_stage(tmp_path: Path) -> None:
    """dvc, ``kill`` or a CI timeout send SIGTERM to the stage's process only: its commands must
    stop with it, not live on as orphans writing to MLflow and the studies."""
    stage = subprocess.Popen(
        [sys.executable, "-c", _SLEEPING_COMMANDS, str(tmp_path)],
        cwd=spec.PROJECT_ROOT,
        env={**os.environ, "PYTHONPATH": str(spec.PROJECT_ROOT)},
        stderr=subprocess.PIPE,
        text=True,
    )
    pidfiles = [tmp_path / "cmd0.pid", tmp_path / "cmd1.pid"]
    deadline = time.monotonic() + 60
    while not all(f.exists() and f.read_text() for f in pidfiles):
        assert stage.poll() is None and time.monotonic() < deadline, "commands did not start"
        time.sleep(0.1)
    children = [int(f.read_text()) for f in pidfiles]
    stage.terminate()
    _, stderr = stage.communicate(timeout=60)
    orphans = []
    for pid in children:
        try:
            os.kill(pid, signal.SIGKILL)
            orphans.append(pid)
        except ProcessLookupError:
            pass
    assert not orphans, f"commands {orphans} outlived their stage"
    assert "KeyboardInterrupt: signal 15" in stderr


def test_run_commands_restores_the_sigterm_handler(tmp_path: Path) -> None:
    class Quick:
        sweep, jobs = 0, []

        def argv(self, output):
            return [sys.executable, "-c", "pass"]

    before = signal.getsignal(signal.SIGTERM)
    assert run.run_commands([Quick()], 1, tmp_path, lambda message: None) == [0]
    assert signal.getsignal(signal.SIGTERM) is before


def test_code_fingerprint_follows_the_code_that_decides_results(tmp_path: Path) -> None:
    for folder in ("adapt", "hydra_plugins", "pipelines"):
        shutil.copytree(ROOT / folder, tmp_path / folder, ignore=shutil.ignore_patterns("conf"))
    shutil.copy2(ROOT / "pyproject.toml", tmp_path)
    sweep = run.RESULT_CODE + run.SWEEP_CODE
    before, sweep_before = run.code_fingerprint(tmp_path), run.code_fingerprint(tmp_path, sweep)
    for name in (
        "hydra_plugins/adapt_sweeper/_loop.py",
        "adapt/sweeps/contour.py",
        "adapt/run/tracking.py",
        "adapt/run/config.py",
        "pipelines/plot.py",
        "pipelines/claims.py",
    ):
        with (tmp_path / name).open("a") as handle:
            handle.write("# an orchestration edit\n")
    assert run.code_fingerprint(tmp_path) == before  # the runs stay valid
    with (tmp_path / "adapt" / "train.py").open("a") as handle:  # naming, trial loop, CLI
        handle.write("# an orchestration edit\n")
    assert run.code_fingerprint(tmp_path) == before
    assert run.code_fingerprint(tmp_path, sweep) != sweep_before  # new studies
    with (tmp_path / "adapt" / "algorithms" / "adapt.py").open("a") as handle:
        handle.write("# an algorithm edit\n")
    assert run.code_fingerprint(tmp_path) != before
    files = {str(p.relative_to(tmp_path)) for p in run.fingerprint_files(tmp_path)}
    assert "adapt/run/build.py" in files and "adapt/core/algorithms/adapt.py" in files
    assert not {f for f in files if f.startswith(("hydra_plugins", "pipelines"))}


def test_the_fingerprint_covers_every_core_module_a_run_imports() -> None:
    """Each adapt module that building and running every algorithm imports decides results,
    unless it only validates, names or tracks (a module left out would let a stale run pass)."""
    script = (
        "import importlib, sys, adapt.run.build\n"
        "for name in ('adapt', 'counting', 'reinforce', 'sb3'):\n"
        "    importlib.import_module('adapt.core.algorithms.' + name)\n"
        "print('\\n'.join(m.__file__ for n, m in sys.modules.items()\n"
        "                if n.startswith('adapt') and m.__file__))"
    )
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, cwd=ROOT
    ).stdout
    imported = {str(Path(f).resolve().relative_to(ROOT)) for f in out.split()}
    not_results = {
        "adapt/__init__.py",
        "adapt/core/checks.py",
        "adapt/run/config.py",
        "adapt/run/tracking.py",
    }
    covered = {str(p.relative_to(ROOT)) for p in run.fingerprint_files(ROOT)}
    assert "adapt/core/exploration.py" in imported
    assert imported - not_results <= covered, imported - not_results - covered


def test_run_stages_depend_on_the_fingerprinted_code_and_the_configs_only() -> None:
    import yaml

    deps = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]["run"]["do"]["deps"]
    code = [d for d in deps if not d.startswith(("adapt/conf/", "pipelines/"))]
    assert code == list(run.RESULT_CODE)
    assert "adapt" not in deps and "hydra_plugins" not in deps
