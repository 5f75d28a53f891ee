"""The run stage (pipelines/spec.py, pipelines/run.py): jobs, matching, planning, signals."""

from __future__ import annotations

import os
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


def test_group_spec_from_its_preset_file() -> None:
    file = spec.GroupFile(
        "fig4_03",
        {
            "sweeps": ["algorithm=adapt algorithm.objective=printed,consistent"],
            "smoke": "seed=0,1 algorithm.epochs=5",
            "full": "",
        },
        "FrozenLake-v1",
        4,
        "adapt",
    )
    group = spec.GroupSpec.load("fig4_03", "smoke", file)
    assert group.arguments(0) == [
        "experiment=fig4_03",
        "algorithm=adapt",
        "algorithm.objective=printed,consistent",
        "seed=0,1",
        "algorithm.epochs=5",
        "progress=false",
    ]
    assert spec.GroupSpec.load("fig4_03", "full", file).profile_overrides == []
    with pytest.raises(ValueError, match="profile"):
        spec.GroupSpec.load("fig4_03", "huge", file)
    with pytest.raises(ValueError, match="not a run group"):
        spec.GroupSpec.load("fig4_09", "smoke", spec.GroupFile("fig4_09", {}, "x", 5, "adapt"))


def test_group_files_are_read_from_the_presets_pipeline_blocks() -> None:
    """The preset's ``pipeline`` block, composed (a base's settings count), and nothing else:
    the block is never part of a run's config."""
    from adapt.run.config import run_config
    from tests.helpers import compose_train

    files = spec.load_group_files(["fig4_03", "fig4_14"])
    fig4_03 = files["fig4_03"]
    assert fig4_03.sweeps == [
        ["algorithm=adapt", "algorithm.objective=printed,consistent"],
        ["algorithm=counting"],
    ]
    assert fig4_03.profile_overrides("smoke")[:1] == ["seed=0,1"]
    assert fig4_03.profile_overrides("full") == [] and "fig4_03" in fig4_03.figures
    assert (fig4_03.env_id, fig4_03.n, fig4_03.algorithm) == ("FrozenLake-v1", 4, "adapt")
    fig4_14 = files["fig4_14"]  # a contour preset: its smoke overrides come from its base
    assert not fig4_14.is_run_group and fig4_14.contour["title"].startswith("Figure 4.14")
    assert "hydra.sweeper.n_trials=3" in fig4_14.profile_overrides("smoke")
    presets = spec.preset_names()
    assert "fig4_09" in presets and not [name for name in presets if name.startswith("_")]
    assert "pipeline" not in run_config(compose_train("experiment=fig4_03"))
    job = spec.GroupSpec.load("fig4_03", "smoke", fig4_03).jobs[0]
    assert not any(key.startswith("pipeline.") for key in job.params)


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


def _run(job, status="FINISHED", version="1", start=10, tags=None, params=None):
    tags = {run.VERSION_TAG: version} if tags is None else tags
    return {
        "run_id": f"r{job.key}{status}{start}",
        "status": status,
        "start_time": start,
        "params": job.params if params is None else params,
        "tags": tags,
    }


def test_match_runs_uses_config_results_version_and_status(monkeypatch) -> None:
    from adapt import version

    jobs = [_job(0, s) for s in range(6)]
    assert {version.job_version(job.params) for job in jobs} == {"1"}
    runs = [
        _run(jobs[0]),
        _run(jobs[1], version="0"),  # another results version: not this job's result
        _run(jobs[2], status="KILLED"),  # interrupted: to be re-run
        _run(jobs[3], status="FAILED", tags={run.VERSION_TAG: "1", "error": "NumericalError: x"}),
        _run(jobs[4], tags={}),  # no version tag: not a result of any version
        _run(jobs[5], params={**jobs[5].params, "x": "2"}),  # another config
    ]
    chosen = run.match_runs(jobs, runs)
    assert set(chosen) == {jobs[0].key, jobs[3].key}
    failed_other = _run(jobs[2], status="FAILED", tags={run.VERSION_TAG: "1", "error": "OSError"})
    assert run.match_runs(jobs, [failed_other]) == {}
    finished = _run(jobs[3], start=20)  # a later FINISHED run beats the failure, not vice versa
    assert run.match_runs(jobs, [runs[3], finished])[jobs[3].key] is finished
    assert run.match_runs(jobs, [finished, runs[3]])[jobs[3].key] is finished
    later = _run(jobs[0], start=30)
    assert run.match_runs(jobs, [runs[0], later])[jobs[0].key] is later

    # a job naming a component: bumping that component's entry orphans its runs, only its own
    counting = "adapt.core.algorithms.counting.Counting"
    named = _job(0, 0, counting)
    before = [_run(named), _run(jobs[0])]
    assert set(run.match_runs([named, jobs[0]], before)) == {named.key, jobs[0].key}
    monkeypatch.setitem(version.RESULTS_VERSION, counting, 2)
    assert set(run.match_runs([named, jobs[0]], before)) == {jobs[0].key}
    bumped = _run(named, version=f"1+{counting}=2", start=40)
    assert run.match_runs([named], [*before, bumped]) == {named.key: bumped}
    monkeypatch.setitem(version.RESULTS_VERSION, "*", 2)  # the core's: every job re-runs
    assert run.match_runs([named, jobs[0]], [*before, bumped]) == {}


def test_a_jobs_run_through_the_cli_config_is_matched_to_it(tracking_uri, monkeypatch) -> None:
    """The run ``adapt.train`` makes of a job carries the job's resolved config as params and
    its results version as a tag: ``match_runs`` finds it, until a component it uses is bumped."""
    from adapt import version
    from adapt.run import cli
    from adapt.run.config import run_config
    from adapt.run.tracking import experiment_runs
    from tests.helpers import compose_train

    jobs = spec.expand_jobs(
        "fig4_03",
        [
            [
                "experiment=fig4_03",
                "algorithm=counting",
                "seed=3",
                "total_timesteps=800",
                "algorithm.epochs=5",
                "progress=false",
            ]
        ],
    )
    (job,) = jobs
    _, _, run_id = cli.run_tracked(run_config(compose_train(*job.overrides)))
    (tracked,) = [r for r in experiment_runs("fig4_03") if r["run_id"] == run_id]
    assert tracked["tags"][run.VERSION_TAG] == version.job_version(job.params) == "1"
    assert run.match_runs(jobs, [tracked]) == {job.key: tracked}
    monkeypatch.setitem(version.RESULTS_VERSION, "adapt.core.features.rff.RandomFourierFeatures", 2)
    assert run.match_runs(jobs, [tracked]) == {job.key: tracked}  # a component it does not use
    monkeypatch.setitem(version.RESULTS_VERSION, "adapt.core.algorithms.counting.Counting", 2)
    assert run.match_runs(jobs, [tracked]) == {}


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


def test_a_launcher_runs_each_whole_sweep_as_one_command() -> None:
    """With $ADAPT_PIPELINE_LAUNCHER the launcher spreads a sweep's jobs: no split by seed."""

    class Spec:
        sweeps = [["a"]]
        jobs = [_job(0, s, "x=1") for s in range(4)]

        def arguments(self, sweep):
            return ["experiment=g", *self.sweeps[sweep]]

    launcher = ["hydra/launcher=ray_cluster"]
    (command,) = run.plan_commands(Spec(), Spec.jobs, parallel=2, launcher=launcher)
    assert command.arguments == ["experiment=g", "a", "seed=0,1,2,3"] and len(command.jobs) == 4
    assert command.argv(Path("out"))[-3:] == [
        "hydra/launcher=ray_cluster",
        "+hydra.job.env_set.ADAPT_SKIP_FINISHED=1",
        "hydra.sweep.dir=out",
    ]
    assert len(run.plan_commands(Spec(), Spec.jobs, parallel=2)) == 2  # locally: two commands


def test_the_pipeline_launcher_is_a_hydra_launcher_or_one_line() -> None:
    assert run.launcher_overrides({}) == []
    chosen = run.launcher_overrides({run.LAUNCHER_ENV: "ray_cluster"})
    assert chosen == ["hydra/launcher=ray_cluster"]
    with pytest.raises(ValueError) as error:
        run.launcher_overrides({run.LAUNCHER_ENV: "rai"})
    assert str(error.value).startswith("ADAPT_PIPELINE_LAUNCHER=rai: not a Hydra launcher (one of:")
    assert "ray_cluster" in str(error.value) and "\n" not in str(error.value)


def test_the_cluster_driver_runs_each_set_of_studies_once() -> None:
    from pipelines import cluster

    status = {
        "run@fig4_03": [],
        "sweep@fig4_21": [],
        "sweep@fig4_25": [],
        "plot@fig4_03": [],
        "index": [],
        "sweep@fig4_09": [],
    }
    stages = cluster.stale_stages(status)
    assert stages == ["run@fig4_03", "sweep@fig4_09", "sweep@fig4_21", "sweep@fig4_25"]
    contours = {
        "fig4_09": {"panels": ["fig4_09"]},
        "fig4_21": {"panels": ["fig4_21", "fig4_25"]},
        "fig4_25": {"panels": ["fig4_21", "fig4_25"]},
    }
    kept = cluster.one_per_study_set(stages, contours)
    assert kept == ["run@fig4_03", "sweep@fig4_09", "sweep@fig4_21"]  # 4.25's are 4.21's studies
    contours["fig4_25"] = {"panels": ["fig4_25", "fig4_09"]}
    with pytest.raises(ValueError, match="sweep@fig4_25: shares some studies"):
        cluster.one_per_study_set(stages, contours)
    argv = cluster.StageJobs("sweep@fig4_21").argv(Path("out"))
    assert argv[1:] == ["-m", "pipelines.contour", "fig4_21", "--sweeps-only"]
    assert cluster.StageJobs("run@fig4_03").argv(Path("out"))[3:] == ["fig4_03", "--no-export"]


def test_the_cluster_driver_without_a_launcher_says_so_in_one_line() -> None:
    env = {k: v for k, v in os.environ.items() if k != run.LAUNCHER_ENV}
    done = subprocess.run(
        [sys.executable, "-m", "pipelines.cluster", "--dry-run"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.count("\n") == 1 and "ADAPT_PIPELINE_LAUNCHER is not set" in done.stderr


_SLEEPING_COMMANDS = """
import os, sys, time
from pathlib import Path
from pipelines.run import run_commands

class Sleeper:  # a Command whose process writes its pid and sleeps
    label = "sleeper"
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
        label = "quick"

        def argv(self, output):
            return [sys.executable, "-c", "pass"]

    before = signal.getsignal(signal.SIGTERM)
    assert run.run_commands([Quick()], 1, tmp_path, lambda message: None) == [0]
    assert signal.getsignal(signal.SIGTERM) is before


# --- what a run stage depends on: its jobs' configs and results version, not the code ---------


def test_the_experiment_stages_depend_on_their_index_entries_only() -> None:
    """run@ and sweep@ re-run when their entry of results/index.yaml changes, never because a
    file of the code changed (a change of behaviour bumps the results version instead)."""
    import yaml

    stages = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    for name, entry in (("run", "run.${item}"), ("sweep", "sweep.${key}")):
        stage = stages[name]["do"]
        assert "deps" not in stage, f"{name}@ depends on files: {stage.get('deps')}"
        assert stage["params"] == [{"results/index.yaml": [entry]}]
    index = yaml.safe_load((ROOT / "results" / "index.yaml").read_text())
    assert set(index["run"]) == set(index["run_groups"])
    assert set(index["sweep"]) == set(index["contours"])
    for entry in [*index["run"].values(), *index["sweep"].values()]:
        assert entry["count"] > 0 and entry["version"] and entry["components"]
    deps = stages["index"]["deps"]  # what decides the entries: configs, versions, their reading
    assert {"adapt/conf", "adapt/version.py", "pipelines/index.py", "pipelines/spec.py"} <= set(
        deps
    )
    assert not [d for d in deps if d.startswith("adapt/core")]


def test_a_groups_index_entry_follows_its_jobs_and_their_results_version(monkeypatch) -> None:
    """The run stage's entry: a hash of its jobs' resolved configs, their results version and
    the components they use; a bump of a component changes only the entries of groups using
    it."""
    from adapt import version
    from pipelines import index

    files = spec.load_group_files(["fig4_03"])
    group = spec.GroupSpec.load("fig4_03", "smoke", files["fig4_03"])
    entry = index._run_entry(group)
    assert entry["count"] == len(group.jobs) == 2 * 2 * 3  # sizes x seeds x (2 ADAPT + Counting)
    assert entry["version"] == "1"
    assert entry["components"] == [
        "adapt.core.algorithms.adapt.ADAPT",
        "adapt.core.algorithms.counting.Counting",
        "adapt.core.exploration.NoExploration",
        "adapt.core.features.onehot.OneHotFeatures",
        "torch.optim.Adam",
    ]
    fewer = spec.GroupFile(
        "fig4_03", {**files["fig4_03"].pipeline, "smoke": "seed=0 total_timesteps=800"}, "", 4, ""
    )
    other = index._run_entry(spec.GroupSpec.load("fig4_03", "smoke", fewer))
    assert other["jobs"] != entry["jobs"] and other["count"] == 3
    monkeypatch.setitem(version.RESULTS_VERSION, "adapt.core.features.rff.RandomFourierFeatures", 2)
    assert index._run_entry(group) == entry  # the version is read anew, the jobs are the same
    monkeypatch.setitem(version.RESULTS_VERSION, "adapt.core.algorithms.counting.Counting", 2)
    bumped = index._run_entry(group)
    assert bumped["version"] == "1 1+adapt.core.algorithms.counting.Counting=2"
    assert {k: v for k, v in bumped.items() if k != "version"} == {
        k: v for k, v in entry.items() if k != "version"
    }


#: a configured callable that is not a component: the env it makes is named by ``env.id``
NOT_COMPONENTS = {"gymnasium.make"}


def _configured_targets() -> dict[str, str]:
    """Every ``_target_`` and ``*_class`` value of the config groups (file → value)."""
    import yaml

    found = {}

    def walk(node, where):
        if isinstance(node, dict):
            for key, value in node.items():
                if isinstance(value, str) and (key == "_target_" or str(key).endswith("_class")):
                    found[f"{where}:{key}"] = value
                walk(value, where)
        elif isinstance(node, list):
            for value in node:
                walk(value, where)

    conf = ROOT / "adapt" / "conf"
    for path in sorted(conf.rglob("*.yaml")):
        walk(yaml.safe_load(path.read_text()), str(path.relative_to(ROOT)))
    return found


def test_every_configured_class_is_a_component_a_version_entry_can_name() -> None:
    """What the old code fingerprint covered, a component entry covers: each class a config
    builds (``_target_``, ``algorithm_class``) is a component of the jobs naming it (so that
    ``RESULTS_VERSION`` can bump it alone) and exists under that name."""
    from hydra.utils import get_class

    from adapt.version import job_version
    from pipelines.index import components

    targets = _configured_targets()
    named = set(targets.values())
    assert {
        "adapt.core.algorithms.adapt.ADAPT",
        "adapt.core.algorithms.counting.Counting",
        "adapt.core.algorithms.reinforce.Reinforce",
        "adapt.core.algorithms.sb3.StableBaselinesAgent",
        "stable_baselines3.PPO",
        "stable_baselines3.A2C",
        "adapt.core.features.rff.RandomFourierFeatures",
    } <= named
    for where, target in targets.items():
        if target in NOT_COMPONENTS:
            continue
        assert components({"x": target}) == {target}, f"{where}: {target} is not a component"
        assert isinstance(get_class(target), type), where
        params = {"algorithm._target_": target, "seed": "0"}
        assert job_version(params, {"*": 1, target: 2}) == f"1+{target}=2"
        assert job_version(params, {"*": 1, "adapt.core.Other": 2}) == "1"


def test_a_job_whose_run_finished_ends_at_once_when_the_pipeline_retries_it(tmp_path) -> None:
    """ADAPT_SKIP_FINISHED=1 (the run stages' ``hydra.job.env_set``): a job run again — as Ray
    re-runs the task of a killed worker whose run had finished — logs no second run; another
    seed still runs, and without the variable the job runs again."""
    from mlflow.tracking import MlflowClient

    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    env = {**os.environ, "MLFLOW_TRACKING_URI": uri, "ADAPT_HOME": str(tmp_path)}

    def train(*overrides: str) -> str:
        command = [
            sys.executable,
            "-m",
            "adapt.train",
            "env=deepsea",
            "n=3",
            "total_timesteps=2000",
            "hydra.run.dir=" + str(tmp_path / "out"),
            *overrides,
        ]
        done = subprocess.run(
            command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300
        )
        assert done.returncode == 0, done.stderr[-2000:]
        return done.stdout

    skip = "+hydra.job.env_set.ADAPT_SKIP_FINISHED=1"
    first = train(skip)
    again = train(skip)
    run_id = first.split("tracked  MLflow run ", 1)[1].split(",", 1)[0]
    assert again.strip() == f"done     MLflow run {run_id} is this job's, FINISHED: not run again"
    train(skip, "seed=1")
    train()
    client = MlflowClient(uri)
    runs = client.search_runs([e.experiment_id for e in client.search_experiments()])
    seeds = sorted(r.data.tags["seed"] for r in runs if r.info.status == "FINISHED")
    assert seeds == ["0", "0", "1"]
