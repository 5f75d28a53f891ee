"""Sweeps (hydra/sweeper=adapt_optuna): presets, bad input, resume after kill -9, shared studies,
failing trials, parallel workers, the MLflow server and the cluster launcher configs."""

from __future__ import annotations

import math
import os
import runpy
import signal
import socket
import subprocess
import sys
import time
import urllib.request
import warnings
from collections import Counter
from pathlib import Path

import optuna
import pandas as pd
import pytest
import sqlalchemy.exc
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from mlflow.tracking import MlflowClient
from optuna.trial import TrialState

from adapt.local_servers import wait_for
from adapt.run import cli as train
from adapt.run.config import CONF_DIR
from adapt.run.tracking import PROJECT_ROOT
from adapt.sweeps.studies import open_storage, resolve_storage, sqlite_lock, study_name_for

optuna.logging.set_verbosity(optuna.logging.ERROR)

CONTOUR_PRESETS = {  # figure: (env, algorithm, n, lr)
    "fig4_09": ("frozenlake", "adapt", 4, 0.01),
    "fig4_14": ("deepsea", "counting", 5, 0.01),
    "fig4_15": ("deepsea", "adapt", 5, 0.01),
    "fig4_16": ("deepsea", "counting", 6, 0.01),
    "fig4_17": ("deepsea", "adapt", 6, 0.01),
    "fig4_18": ("deepsea", "counting", 7, 0.01),
    "fig4_19": ("deepsea", "counting", 8, 0.01),
    "fig4_20": ("deepsea", "counting", 9, 0.01),
    "fig4_21": ("deepsea", "counting", 10, 0.0015),
    "fig4_22": ("deepsea", "adapt", 7, 0.01),
    "fig4_23": ("deepsea", "adapt", 8, 0.01),
    "fig4_24": ("deepsea", "adapt", 9, 0.01),
    "fig4_25": ("deepsea", "adapt", 10, 0.0015),
    "fig4_29": ("deepsea", "adapt", 11, 0.0012),
    "fig4_30": ("deepsea", "adapt", 12, 0.001),
    "fig4_39": ("temperature", "adapt", None, 0.01),
}

#: a tiny Deep Sea sweep: ~1 s per seed
TINY = [
    "experiment=fig4_15",
    "n=3",
    "total_timesteps=3000",
    "algorithm.batch_size=int(interval(100,1000))",
    "algorithm.epochs=int(interval(1,10))",
]
#: ~2-4 s per seed, so that a kill lands inside a trial
SLOWER = [
    "experiment=fig4_15",
    "n=4",
    "total_timesteps=20000",
    "algorithm.batch_size=int(interval(300,1000))",
    "algorithm.epochs=int(interval(20,40))",
]


def composed(*overrides: str):
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose("train", overrides=list(overrides), return_hydra_config=True)


#: the study storages of one folder a sweep test may run on: a SQLite file or an Optuna journal
#: file (README, "Studies and storage"); PostgreSQL is tests/test_cluster.py's
STORAGE_FILES = {"sqlite": "optuna.db", "journal": "optuna.log"}


class Sweep:
    """One sweep set-up in a temporary folder: its own study storage (``storage``: a kind of
    :data:`STORAGE_FILES`) and MLflow store."""

    def __init__(self, folder: Path, tracking_uri: str, storage: str = "sqlite") -> None:
        self.folder = folder
        self.experiment = f"sweep-{folder.name}"  # unique in the session's MLflow store
        self.store_file = folder / STORAGE_FILES[storage]
        self.storage = (
            f"sqlite:///{self.store_file}" if storage == "sqlite" else str(self.store_file)
        )
        self.tracking_uri = tracking_uri
        self.env = {
            **os.environ,
            "MLFLOW_TRACKING_URI": self.tracking_uri,
            "ADAPT_SWEEP_STORAGE": self.storage,
            "MLFLOW_DISABLE_TELEMETRY": "true",
        }

    def command(
        self, *overrides: str, n_trials: int, seeds: int = 1, workers: int = 0
    ) -> list[str]:
        """The sweep command; ``n_trials`` and ``seeds`` unless the overrides set them."""
        given = {o.split("=", 1)[0] for o in overrides}
        defaults = {"hydra.sweeper.n_trials": n_trials, "sweep.seeds": seeds}
        extra = [f"{k}={v}" for k, v in defaults.items() if k not in given]
        launcher = ["hydra/launcher=joblib", f"hydra.launcher.n_jobs={workers}"] if workers else []
        return [
            sys.executable,
            "-m",
            "adapt.train",
            "--multirun",
            *overrides,
            f"experiment_name={self.experiment}",
            *extra,
            f"hydra.sweep.dir={self.folder / 'multirun'}",
            "hydra.sweeper.heartbeat_interval=2",
            *launcher,
        ]

    def run(self, *overrides: str, timeout: float = 240, **kwargs) -> subprocess.CompletedProcess:
        return subprocess.run(
            self.command(*overrides, **kwargs),
            cwd=self.folder,
            env=self.env,
            text=True,
            capture_output=True,
            timeout=timeout,
        )

    def start(self, *overrides: str, log: str = "sweep.log", **kwargs) -> subprocess.Popen:
        handle = (self.folder / log).open("w")
        return subprocess.Popen(
            self.command(*overrides, **kwargs),
            cwd=self.folder,
            env=self.env,
            stdout=handle,
            stderr=subprocess.STDOUT,
            start_new_session=True,
            preexec_fn=default_sigint,
        )

    def study(self, env: str = "deepsea-n3") -> optuna.Study:
        name = f"{self.experiment}/adapt-consistent/{env}"
        url = resolve_storage(self.storage)
        with sqlite_lock(url):  # not while a sweep creates the tables
            return optuna.load_study(study_name=name, storage=open_storage(url))

    def runs(self) -> list:
        client = MlflowClient(self.tracking_uri)
        found = client.get_experiment_by_name(self.experiment)
        return [] if found is None else client.search_runs([found.experiment_id], max_results=5000)


def default_sigint() -> None:
    """Ctrl-C must reach the sweep even when pytest runs in the background, where the shell
    ignores SIGINT and children inherit that (Python then installs no KeyboardInterrupt)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def by_role(runs: list, role: str) -> list:
    return [r for r in runs if r.data.tags.get("sweep.role") == role]


def params_of(trials) -> list[tuple]:
    return [tuple(sorted(t.params.items())) for t in trials]


def check_tracking(sweep: Sweep, study: optuna.Study, seeds: int) -> None:
    """One parent; one FINISHED trial run per COMPLETE trial, with its objective and seed runs."""
    runs = sweep.runs()
    (parent,) = by_role(runs, "parent")
    trial_runs = [r for r in by_role(runs, "trial") if r.info.status == "FINISHED"]
    complete = {t.number: t for t in study.get_trials(states=(TrialState.COMPLETE,))}
    assert sorted(int(r.data.tags["optuna.trial"]) for r in trial_runs) == sorted(complete)
    seed_runs = by_role(runs, "seed")
    for run in by_role(runs, "trial"):
        assert run.data.tags["mlflow.parentRunId"] == parent.info.run_id
    for run in trial_runs:
        trial = complete[int(run.data.tags["optuna.trial"])]
        assert run.data.metrics["objective"] == pytest.approx(trial.value)
        assert run.data.params["algorithm.batch_size"] == str(trial.params["algorithm.batch_size"])
        children = [s for s in seed_runs if s.data.tags["mlflow.parentRunId"] == run.info.run_id]
        assert len(children) == seeds and {s.info.status for s in children} == {"FINISHED"}
        finals = [run.data.metrics[f"seed{i}/final"] for i in range(seeds)]
        assert trial.value == pytest.approx(sum(finals) / seeds)
        assert "objective/mean_over_training" in run.data.metrics
        # the seed means a reviewer compares with single runs, beside the objective
        assert run.data.metrics[run.data.tags["objective_metric"]] == trial.value
        children_return = [s.data.metrics["eval/return"] for s in children]
        assert run.data.metrics["eval/return"] == pytest.approx(sum(children_return) / seeds)
        assert (
            run.data.metrics["eval/optimal_return"]
            == children[0].data.metrics["eval/optimal_return"]
        )
    assert parent.data.metrics["trials/complete"] == len(complete)


# --------------------------------------------------------------------------- presets


@pytest.mark.parametrize("preset", sorted(CONTOUR_PRESETS))
def test_every_contour_preset_composes_with_wide_ranges(preset: str) -> None:
    env, algorithm, n, lr = CONTOUR_PRESETS[preset]
    cfg = composed(f"experiment={preset}")
    assert cfg.hydra.runtime.choices.env == env
    assert cfg.hydra.runtime.choices.algorithm == algorithm
    assert cfg.get("n") == n and cfg.optimizer.lr == lr
    assert cfg.experiment_name == preset and cfg.sweep.seeds == 3
    assert cfg.hydra.sweeper._target_.endswith("AdaptOptunaSweeper")
    params = cfg.hydra.sweeper.params
    assert set(params) == {"algorithm.batch_size", "algorithm.epochs"}
    batch_high, epochs_high = (
        int(params[key].split(",")[1].rstrip(") "))
        for key in ("algorithm.batch_size", "algorithm.epochs")
    )
    budget = cfg.total_timesteps
    assert batch_high >= min(5000, budget) and epochs_high >= 80
    if env == "deepsea":
        assert budget == 10_000 * n  # 10,000 episodes of N steps
        again = composed(f"experiment={preset}", "n=7")
        assert again.n == 7 and again.total_timesteps == 70_000
    if algorithm == "adapt":
        consistent = study_name_for(cfg)
        printed = study_name_for(composed(f"experiment={preset}", "algorithm.objective=printed"))
        assert "consistent" in consistent and "printed" in printed and consistent != printed


def test_presets_match_the_thesis_budgets() -> None:
    frozen = composed("experiment=fig4_09")
    assert frozen.total_timesteps == 1000 and frozen.env.is_slippery
    assert list(frozen.sweep.panels) == ["Counting", "ADAPT"]
    temperature = composed("experiment=fig4_39")
    assert temperature.features.num_features == 30 and temperature.features.sine
    assert temperature.features.kernel == "gaussian" and temperature.total_timesteps == 20000
    counting = composed("experiment=fig4_09", "algorithm=counting")
    assert counting.hydra.runtime.choices.algorithm == "counting"
    assert study_name_for(counting) == "fig4_09/counting/frozenlake-n4"


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["hydra.sweeper.n_trials=0"], "error: hydra.sweeper.n_trials=0: must be an integer >= 1"),
        (
            ["algorithm.batch_size=int(interval(0,100))"],
            "error: hydra.sweeper.params.algorithm.batch_size=int(interval(0, 100)): "
            "algorithm.batch_size=0: must be an integer >= 1",
        ),
        (
            ["algorithm.batchsize=int(interval(1,100))"],
            "error: hydra.sweeper.params.algorithm.batchsize: algorithm.batchsize is not a key",
        ),
        (["sweep.seeds=0"], "error: sweep.seeds=0: must be an integer >= 1"),
        (["hydra.sweeper.storage=nonsense"], "error: hydra.sweeper.storage=nonsense: not a"),
        (["hydra.sweeper.direction=up"], "error: hydra.sweeper.direction=up: must be one of"),
    ],
    ids=["n_trials", "bound", "unknown-key", "seeds", "storage", "direction"],
)
def test_bad_sweep_input_is_one_line_before_any_trial(
    overrides, message, monkeypatch, capsys, tmp_path, tracking_uri
) -> None:
    sweep = Sweep(tmp_path, tracking_uri)
    capsys.readouterr()
    with pytest.raises(SystemExit) as stop:
        in_process_sweep(monkeypatch, sweep, *TINY, *overrides, n_trials=2)
    assert stop.value.code == 2
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith(message), lines
    assert not (tmp_path / "optuna.db").exists() and sweep.runs() == []


@pytest.mark.parametrize(
    ("path", "message"),
    [
        ("nosuch/optuna.log", "folder {tmp}/nosuch does not exist"),
        ("folder.log", "cannot open: [Errno 21] Is a directory: '{tmp}/folder.log'"),
    ],
    ids=["journal-folder-missing", "journal-is-a-folder"],
)
def test_a_bad_journal_file_is_one_line_before_any_trial(
    path, message, monkeypatch, capsys, tmp_path, tracking_uri
) -> None:
    (tmp_path / "folder.log").mkdir()
    sweep = Sweep(tmp_path, tracking_uri, "journal")
    sweep.storage = str(tmp_path / path)
    capsys.readouterr()
    with pytest.raises(SystemExit) as stop:
        in_process_sweep(monkeypatch, sweep, *TINY, n_trials=2)
    assert stop.value.code == 2
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    expected = f"error: hydra.sweeper.storage={tmp_path / path}: {message.format(tmp=tmp_path)}"
    assert lines == [expected]
    assert sorted(p.name for p in tmp_path.rglob("*.log*")) == ["folder.log"]  # no journal
    assert sweep.runs() == []


@pytest.mark.slow
def test_a_study_refuses_a_changed_config(tmp_path, tracking_uri) -> None:
    sweep = Sweep(tmp_path, tracking_uri)
    assert sweep.run(*TINY, n_trials=1).returncode == 0
    proc = sweep.run(*[o.replace("3000", "4000") for o in TINY], n_trials=2)
    assert proc.returncode == 2
    assert "was run with total_timesteps=3000 (now 4000)" in proc.stderr
    assert len(sweep.study().trials) == 1


# --------------------------------------------------------------------------- in-process sweep


def in_process_sweep(monkeypatch, sweep: Sweep, *overrides: str, **kwargs) -> None:
    """``python -m adapt.train --multirun ...`` in this process (basic launcher: trials run here,
    so monkeypatches reach them)."""
    monkeypatch.setenv("MLFLOW_TRACKING_URI", sweep.tracking_uri)
    monkeypatch.setenv("ADAPT_SWEEP_STORAGE", sweep.storage)
    monkeypatch.setattr(sys, "argv", ["adapt.train", *sweep.command(*overrides, **kwargs)[3:]])
    GlobalHydra.instance().clear()
    try:  # as __main__, so that hydra.main finds adapt/conf/ next to the file
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # adapt.train already imported
            runpy.run_module("adapt.train", run_name="__main__")
    finally:
        GlobalHydra.instance().clear()


@pytest.mark.slow
def test_sweep_tracks_every_trial_and_draws_the_contour(
    monkeypatch, tmp_path, tracking_uri
) -> None:
    sweep = Sweep(tmp_path, tracking_uri)
    in_process_sweep(monkeypatch, sweep, *TINY, n_trials=4, seeds=2)
    study = sweep.study()
    complete = study.get_trials(states=(TrialState.COMPLETE,))
    assert len(complete) == 4 and len(study.trials) == 4
    assert len(set(params_of(complete))) == 4
    check_tracking(sweep, study, seeds=2)
    (parent,) = by_role(sweep.runs(), "parent")
    assert parent.info.status == "FINISHED"
    assert parent.data.tags["optuna.study"] == study.study_name
    best = study.best_trial
    assert parent.data.metrics["best/value"] == pytest.approx(best.value)
    assert parent.data.metrics["best/algorithm.epochs"] == best.params["algorithm.epochs"]
    artifacts = [
        a.path for a in MlflowClient(sweep.tracking_uri).list_artifacts(parent.info.run_id)
    ]
    stem = f"{sweep.experiment}__adapt-consistent__deepsea-n3"
    assert sorted(artifacts) == [f"{stem}.html", f"{stem}.png"]  # Optuna's plotly contour too
    # the seed runs are complete single runs
    (seed_run, *_) = by_role(sweep.runs(), "seed")
    seed_artifacts = {
        a.path for a in MlflowClient(sweep.tracking_uri).list_artifacts(seed_run.info.run_id)
    }
    assert {"config.yaml", "learning_curve.csv", "learning_curve.png"} <= seed_artifacts
    assert {"eval/exact_return", "train/objective"} <= set(seed_run.data.metrics)
    # a second run of the same command runs nothing: the study is complete
    in_process_sweep(monkeypatch, sweep, *TINY, n_trials=4, seeds=2)
    assert len(sweep.study().trials) == 4 and len(by_role(sweep.runs(), "trial")) == 4
    # more trials continue the same study under the same parent run
    in_process_sweep(monkeypatch, sweep, *TINY, n_trials=5, seeds=2)
    study = sweep.study()
    assert len(study.get_trials(states=(TrialState.COMPLETE,))) == 5
    assert len(set(params_of(study.trials))) == 5
    check_tracking(sweep, study, seeds=2)


@pytest.mark.slow
def test_contour_command_redraws_from_storage_only(monkeypatch, tmp_path, tracking_uri) -> None:
    sweep = Sweep(tmp_path, tracking_uri)
    in_process_sweep(monkeypatch, sweep, *TINY, n_trials=4)
    runs_before = len(sweep.runs())
    out = tmp_path / "contours"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "adapt.sweeps.contour",
            "experiment=fig4_15",
            "n=3",
            "total_timesteps=3000",
            "sweep.seeds=1",
            f"experiment_name={sweep.experiment}",
            "--out",
            str(out),
        ],
        cwd=tmp_path,
        env=sweep.env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    png = out / f"{sweep.experiment}__adapt-consistent__deepsea-n3.png"
    assert png.is_file() and png.stat().st_size > 20_000
    assert str(png) in proc.stdout and "logged to MLflow run" in proc.stdout
    assert len(sweep.runs()) == runs_before  # nothing was run
    assert len(sweep.study().trials) == 4
    from matplotlib.image import imread

    height, width = imread(png).shape[:2]
    # the preset's own study, one panel (a figure's Counting beside it is pipelines/contour.py's)
    assert width < 1.5 * height
    bad = subprocess.run(
        [sys.executable, "-m", "adapt.sweeps.contour", "experiment=nosuch"],
        cwd=tmp_path,
        env=sweep.env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert bad.returncode == 2 and bad.stderr.startswith("error: experiment=nosuch: unknown")


def test_failing_trials_are_recorded_and_the_sweep_goes_on(
    monkeypatch, tmp_path, tracking_uri
) -> None:
    from adapt.core.algorithms.fits import TabularRidgeFit

    real_run, real_objective = train.run_tracked, TabularRidgeFit.consistent

    def flaky(cfg, **kwargs):
        if cfg.sweep.trial == 1:  # a genuine NaN objective inside training
            nan = lambda self, policy: real_objective(self, policy) * math.nan  # noqa: E731
            with pytest.MonkeyPatch.context() as patch:
                patch.setattr(TabularRidgeFit, "consistent", nan)
                return real_run(cfg, **kwargs)
        if cfg.sweep.trial == 2:
            raise RuntimeError("boom in trial 2")
        return real_run(cfg, **kwargs)

    monkeypatch.setattr(train, "run_tracked", flaky)
    sweep = Sweep(tmp_path, tracking_uri)
    in_process_sweep(monkeypatch, sweep, *TINY, n_trials=4)
    study = sweep.study()
    states = {t.number: t.state for t in study.trials}
    assert states == {
        0: TrialState.COMPLETE,
        1: TrialState.FAIL,
        2: TrialState.FAIL,
        3: TrialState.COMPLETE,
    }
    assert "NumericalError: objective is nan" in study.trials[1].user_attrs["error"]
    assert study.trials[2].user_attrs["error"] == "RuntimeError: boom in trial 2"
    trial_runs = {int(r.data.tags["optuna.trial"]): r for r in by_role(sweep.runs(), "trial")}
    assert (
        trial_runs[1].info.status == "FAILED"
        and "objective is nan" in trial_runs[1].data.tags["error"]
    )
    assert trial_runs[2].info.status == "FAILED" and "boom" in trial_runs[2].data.tags["error"]
    assert {trial_runs[n].info.status for n in (0, 3)} == {"FINISHED"}
    # re-running fills the two missing trials
    monkeypatch.setattr(train, "run_tracked", real_run)
    in_process_sweep(monkeypatch, sweep, *TINY, n_trials=4)
    assert len(sweep.study().get_trials(states=(TrialState.COMPLETE,))) == 4


def test_max_failure_rate_stops_the_sweep(monkeypatch, capsys, tmp_path, tracking_uri) -> None:
    def broken(cfg, **kwargs):
        raise RuntimeError(f"boom in trial {cfg.sweep.trial}")

    monkeypatch.setattr(train, "run_tracked", broken)
    sweep = Sweep(tmp_path, tracking_uri)
    capsys.readouterr()
    with pytest.raises(SystemExit) as stop:
        in_process_sweep(
            monkeypatch, sweep, *TINY, "hydra.sweeper.max_failure_rate=0.5", n_trials=3
        )
    assert stop.value.code == 1
    assert "error: 1 of 1 trials failed (hydra.sweeper.max_failure_rate=0.5)" in (
        capsys.readouterr().err
    )
    (trial,) = sweep.study().trials
    assert (
        trial.state == TrialState.FAIL
        and trial.user_attrs["error"] == "RuntimeError: boom in trial 0"
    )


@pytest.mark.parametrize("storage", sorted(STORAGE_FILES))
def test_stale_trials_are_told_fail_or_their_finished_value(
    storage, tmp_path, tracking_uri
) -> None:
    """A dead sweep's RUNNING trials: FAIL with ``fail_reason`` (their MLflow runs KILLED), or
    COMPLETE with the objective of their FINISHED trial run (``recovered``); a trial of another
    host fails once its heartbeat is older than the grace period."""
    from adapt.run.tracking import TrackedRun
    from adapt.sweeps.studies import SLOT_ATTR, free_slot, held_slot
    from hydra_plugins.adapt_sweeper._owners import HEARTBEAT_ATTR, OWNER_ATTR, current_owner
    from hydra_plugins.adapt_sweeper._study import Settler

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    gone = {**current_owner(), "pid": dead.pid}
    url = resolve_storage(Sweep(tmp_path, tracking_uri, storage).storage)
    study = optuna.create_study(study_name="s", storage=open_storage(url), direction="maximize")
    trials = [study.ask() for _ in range(4)]
    for trial in trials[:2]:
        trial.set_user_attr(OWNER_ATTR, gone)
    elsewhere = {"host": "another-host", "pid": 1, "started": 0.0}
    trials[2].set_user_attr(OWNER_ATTR, elsewhere)
    trials[2].set_user_attr(HEARTBEAT_ATTR, time.time() - 100)
    trials[3].set_user_attr(OWNER_ATTR, elsewhere)
    trials[3].set_user_attr(HEARTBEAT_ATTR, time.time())  # alive over there
    tags = {"optuna.study": "s", "sweep.role": "trial"}
    with TrackedRun("stale", "finished", tags={**tags, "optuna.trial": "0"}) as run:
        run.log_metric("objective", 0.25, 0)
    killed = TrackedRun("stale", "killed", tags={**tags, "optuna.trial": "1"})
    settling = open_storage(url)  # as another sweep process opens it
    Settler(settling, "stale", grace=30).settle_stale(
        optuna.load_study(study_name="s", storage=settling)
    )
    after = optuna.load_study(study_name="s", storage=open_storage(url)).get_trials()
    states = [t.state for t in after]
    assert states == [TrialState.COMPLETE, TrialState.FAIL, TrialState.FAIL, TrialState.RUNNING]
    first, second, third, _ = after
    assert first.value == 0.25 and first.user_attrs["recovered"] == run.run_id
    assert f"its sweep process {dead.pid}" in second.user_attrs["fail_reason"]
    assert "is gone" in second.user_attrs["fail_reason"]
    assert "no heartbeat for over 30" in third.user_attrs["fail_reason"]
    assert MlflowClient(tracking_uri).get_run(killed.run_id).info.status == "KILLED"
    # asked before slots, each FAIL trial frees its number: the next trial is proposed as trial 1
    assert [t.user_attrs.get(SLOT_ATTR) for t in after] == [None, 1, 2, None]
    assert [held_slot(t) for t in after] == [0, None, None, 3] and free_slot(after, 4) == 1


def test_no_repeated_proposal_and_trial_k_has_its_own_seed() -> None:
    from optuna.distributions import IntDistribution
    from optuna.samplers import RandomSampler

    from hydra_plugins.adapt_sweeper._sampler import TrialSeededSampler

    space = {"a": IntDistribution(0, 9), "b": IntDistribution(0, 9)}

    def proposals(n: int, seed: int = 0) -> list[tuple]:
        sampler = TrialSeededSampler(lambda s: RandomSampler(seed=s), list(space), seed)
        study = optuna.create_study(sampler=sampler)
        for _ in range(n):
            trial = study.ask(fixed_distributions=space)
            study.tell(trial, 0.0)
        return params_of(study.trials)

    many = proposals(40)  # 100 points: 40 independent draws would repeat some (p > 0.999)
    assert len(set(many)) == 40
    assert proposals(5) == many[:5] and proposals(5, seed=1) != many[:5]


def test_a_trial_of_another_process_told_here_builds_no_sampler(tmp_path) -> None:
    """The settler tells another process's trial in this one: no delegate is built for it (no
    seed, no slot lookup); a trial asked here is passed to its own delegate once."""
    from optuna.distributions import IntDistribution
    from optuna.samplers import RandomSampler

    from hydra_plugins.adapt_sweeper._sampler import TrialSeededSampler

    space = {"a": IntDistribution(0, 9)}
    built: list[int | None] = []
    told: list[int] = []

    class Counted(RandomSampler):
        def after_trial(self, study, trial, state, values) -> None:
            told.append(trial.number)

    def factory(seed: int | None) -> RandomSampler:
        built.append(seed)
        return Counted(seed=seed)

    storage = f"sqlite:///{tmp_path / 'optuna.db'}"
    other = optuna.create_study(study_name="s", storage=storage)
    foreign = other.ask(fixed_distributions=space)
    sampler = TrialSeededSampler(factory, list(space), seed=0)
    here = optuna.load_study(study_name="s", storage=storage, sampler=sampler)
    before = len(built)  # the sampler's class name, read once at construction
    here.tell(foreign.number, state=TrialState.FAIL)
    assert len(built) == before and told == []
    own = here.ask(fixed_distributions=space)
    here.tell(own, 0.0)
    assert len(built) == before + 1 and told == [own.number]


def test_two_processes_asking_at_once_never_take_one_freed_slot(tmp_path) -> None:
    """Trial 3 is asked by another sweep process while trial 4 is asked here; slot 1 is free
    (trial 1 was cut off). Trial 4 waits until trial 3 has stored its slot, so only trial 3
    takes slot 1 and trial 4 takes the next (3): no two trials share a slot."""
    import threading

    from optuna.samplers import RandomSampler

    from adapt.sweeps.studies import SLOT_ATTR, held_slot
    from hydra_plugins.adapt_sweeper._sampler import TrialSeededSampler

    storage = f"sqlite:///{tmp_path / 'optuna.db'}"
    study = optuna.create_study(study_name="s", storage=storage)
    for number in range(3):
        trial = study.ask()
        trial.set_user_attr(SLOT_ATTR, number)
        if number == 1:
            trial.set_user_attr("fail_reason", "its sweep is gone")
            study.tell(trial, state=TrialState.FAIL)
        else:
            study.tell(trial, 0.0)
    elsewhere = optuna.load_study(study_name="s", storage=storage)  # as the other process opens it
    other = elsewhere.ask()  # trial 3: its slot is not stored yet
    mine = study.ask()  # trial 4
    sampler = TrialSeededSampler(lambda s: RandomSampler(seed=s), ["a"], seed=0)
    took: list[int] = []
    asking = threading.Thread(target=lambda: took.append(sampler.slot(study, mine.number)))
    asking.start()
    time.sleep(0.5)
    assert asking.is_alive()  # waiting for trial 3
    other.set_user_attr(SLOT_ATTR, 1)  # as the other process's sampler chose
    asking.join(timeout=30)
    assert took == [3]
    mine.set_user_attr(SLOT_ATTR, took[0])
    slots = [held_slot(t) for t in study.get_trials()]
    assert slots == [0, None, 2, 1, 3]


def test_a_study_continued_after_a_cut_off_trial_is_the_uninterrupted_study() -> None:
    """A trial cut off (FAIL with ``fail_reason``, as the sweeper's settler marks a trial of a
    killed or interrupted sweep) frees its slot: the trials asked after it are the uninterrupted
    study's, trial for trial, TPE's proposals (from the 11th trial on) included. A trial whose
    objective failed keeps its slot: the next trial is proposed as the next one."""
    from optuna.distributions import IntDistribution
    from optuna.samplers import TPESampler

    from hydra_plugins.adapt_sweeper import _space
    from hydra_plugins.adapt_sweeper._sampler import TrialSeededSampler

    optuna.logging.set_verbosity(optuna.logging.ERROR)
    space = {"a": IntDistribution(0, 99), "b": IntDistribution(0, 99)}

    def complete_trials(cut: int | None = None, failed: int | None = None) -> list[tuple]:
        sampler = TrialSeededSampler(lambda s: TPESampler(seed=s), list(space), 3)
        study = optuna.create_study(direction="maximize", sampler=sampler)
        while len(study.get_trials(states=(TrialState.COMPLETE,))) < 14:
            trial = study.ask()
            sampler.record_slot(study, trial)  # as the sweep does (_loop._ask)
            a, b = (_space.suggest(trial, n, d) for n, d in space.items())
            if trial.number in (cut, failed):
                attr = "fail_reason" if trial.number == cut else "error"
                trial.set_user_attr(attr, "its sweep is gone" if attr == "fail_reason" else "nan")
                study.tell(trial, state=TrialState.FAIL)
            else:
                study.tell(trial, -float((a - 37) ** 2 + (b - 61) ** 2))
        done = study.get_trials(states=(TrialState.COMPLETE,))
        return [(t.params["a"], t.params["b"], t.value) for t in done]

    straight = complete_trials()
    assert len(set(straight)) == 14
    assert complete_trials(cut=5) == straight  # cut in the random start-up phase
    assert complete_trials(cut=11) == straight  # cut among TPE's proposals
    failed = complete_trials(failed=5)
    assert failed[:5] == straight[:5] and failed[5:9] == straight[6:10]  # random start-up


@pytest.mark.slow
def test_a_sweep_killed_mid_trial_then_continued_is_the_uninterrupted_sweep(
    tmp_path, tracking_uri
) -> None:
    """``kill -9`` of a sweep (one job at a time, as the pipeline runs a study) in a trial, then
    the same command: the study's COMPLETE trials are the uninterrupted sweep's, parameters and
    values, TPE's proposals included (12 trials)."""
    straight, cut = (Sweep(tmp_path / k, tracking_uri) for k in ("straight", "cut"))
    for sweep in (straight, cut):
        sweep.folder.mkdir()
    proc = cut.start(*SLOWER, n_trials=12)

    def killable() -> bool:
        assert proc.poll() is None, (cut.folder / "sweep.log").read_text()[-3000:]
        trials = by_role(cut.runs(), "trial")
        done = sum(r.info.status == "FINISHED" for r in trials)
        now = time.time() * 1000  # a trial 0.5 s into its 2-4 s: the kill lands inside it
        started = [
            r for r in trials if r.info.status == "RUNNING" and now - r.info.start_time > 500
        ]
        return done >= 2 and bool(started)

    wait_for(killable, 200, "two finished trials and one running")
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    wait_for(lambda: not group_alive(proc.pid), 30, "the sweep to die")
    again = cut.run(*SLOWER, n_trials=12, timeout=400)
    assert again.returncode == 0, again.stderr[-3000:]
    uninterrupted = straight.run(*SLOWER, n_trials=12, timeout=400)
    assert uninterrupted.returncode == 0, uninterrupted.stderr[-3000:]

    def complete(sweep: Sweep) -> list[tuple]:
        trials = sweep.study("deepsea-n4").get_trials(states=(TrialState.COMPLETE,))
        return [(tuple(sorted(t.params.items())), t.value) for t in trials]

    resumed = cut.study("deepsea-n4")
    assert [t.state for t in resumed.trials].count(TrialState.FAIL) == 1, resumed.trials
    assert complete(cut) == complete(straight) and len(complete(cut)) == 12

    def table(sweep: Sweep):  # the study's exported table (the sweep@ stages' trials.csv)
        from adapt.sweeps.contour import Panel, trials_table

        name = f"{sweep.experiment}/adapt-consistent/deepsea-n4"
        storage = resolve_storage(sweep.storage)
        arguments = tuple(o for o in SLOWER if "interval" not in o)
        panel = Panel("p", name, storage, "", 1, True, "consistent J", "text", arguments)
        return trials_table("f", [panel]).drop(columns=["study", "wall_seconds"])

    pd.testing.assert_frame_equal(table(cut), table(straight))  # the cut trial has no row


@pytest.mark.slow
def test_a_fixed_sampler_seed_proposes_new_points_after_resume(
    monkeypatch, tmp_path, tracking_uri
) -> None:
    one, two, batched = (Sweep(tmp_path / k, tracking_uri) for k in ("one", "two", "batched"))
    for sweep in (one, two, batched):
        sweep.folder.mkdir()
    in_process_sweep(monkeypatch, one, *TINY, n_trials=4)
    for n_trials in (2, 4):  # the same study in two steps
        in_process_sweep(monkeypatch, two, *TINY, n_trials=n_trials)
    in_process_sweep(monkeypatch, batched, *TINY, "hydra.sweeper.n_jobs=2", n_trials=4)
    straight, resumed = params_of(one.study().trials), params_of(two.study().trials)
    assert straight == resumed == params_of(batched.study().trials)  # trial k: its own seed
    assert len(set(resumed)) == 4


# --------------------------------------------------------------------------- kill, share, parallel


def group_alive(pgid: int) -> bool:
    out = subprocess.run(["ps", "-o", "pid=", "-g", str(pgid)], capture_output=True, text=True)
    return bool(out.stdout.strip())


@pytest.mark.slow
@pytest.mark.parametrize("storage", sorted(STORAGE_FILES))
def test_resume_after_kill_9_of_the_sweep_and_its_workers(storage, tmp_path, tracking_uri) -> None:
    sweep = Sweep(tmp_path, tracking_uri, storage)
    name = "deepsea-n4"
    proc = sweep.start(*SLOWER, n_trials=6, workers=2)

    def killable() -> bool:
        assert proc.poll() is None, (tmp_path / "sweep.log").read_text()[-3000:]
        if not sweep.store_file.exists():
            return False
        try:
            trials = sweep.study(name).trials
        except (KeyError, sqlalchemy.exc.SQLAlchemyError):
            return False  # the sweep is still creating the study's tables
        done = sum(t.state == TrialState.COMPLETE for t in trials)
        running = [r for r in by_role(sweep.runs(), "trial") if r.info.status == "RUNNING"]
        return done >= 2 and len(running) >= 1

    wait_for(killable, 150, "two COMPLETE trials and one running")
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    wait_for(lambda: not group_alive(proc.pid), 30, "the workers to die")
    before = sweep.study(name).trials
    killed = [t.number for t in before if t.state == TrialState.RUNNING]
    assert killed and sum(t.state == TrialState.COMPLETE for t in before) >= 2

    again = sweep.run(*SLOWER, n_trials=6, workers=2, timeout=200)
    assert again.returncode == 0, again.stderr[-3000:]
    study = sweep.study(name)
    complete = study.get_trials(states=(TrialState.COMPLETE,))
    assert len(complete) == 6
    assert len(set(params_of(complete))) == 6  # no repeated parameter set
    assert not study.get_trials(states=(TrialState.RUNNING,))
    runs = sweep.runs()
    assert {r.info.status for r in runs} <= {"FINISHED", "KILLED"}  # none left RUNNING
    killed_runs = {
        int(r.data.tags["optuna.trial"])
        for r in by_role(runs, "trial")
        if r.info.status == "KILLED"
    }
    assert killed_runs, "the kill landed inside a trial's MLflow run"
    for number in killed:
        trial = study.trials[number]
        if trial.state == TrialState.FAIL:  # killed mid-run (or before its run started)
            assert "is gone" in trial.user_attrs["fail_reason"]
        else:  # it had finished in its worker; the kill only stopped the report
            assert trial.state == TrialState.COMPLETE and "recovered" in trial.user_attrs
    assert killed_runs <= {n for n in killed if study.trials[n].state == TrialState.FAIL}
    assert len(by_role(sweep.runs(), "parent")) == 1
    check_tracking(sweep, study, seeds=1)


@pytest.mark.slow
def test_ctrl_c_keeps_the_study_and_the_same_command_continues(tmp_path, tracking_uri) -> None:
    sweep = Sweep(tmp_path, tracking_uri)
    longer = [o.replace("interval(20,40)", "interval(60,80)") for o in SLOWER]  # 4-8 s a trial
    proc = sweep.start(*longer, n_trials=6, workers=2)

    def interruptible() -> bool:
        assert proc.poll() is None, (tmp_path / "sweep.log").read_text()[-3000:]
        trials = by_role(sweep.runs(), "trial")
        done = sum(r.info.status == "FINISHED" for r in trials)
        now = time.time() * 1000
        started = [
            r for r in trials if r.info.status == "RUNNING" and now - r.info.start_time > 500
        ]
        return 1 <= done <= 3 and bool(started)

    wait_for(interruptible, 150, "a finished and a running trial")
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C reaches the sweep and its workers
    assert proc.wait(timeout=60) == 130
    log = (tmp_path / "sweep.log").read_text()
    assert "interrupted: completed trials are stored; re-run the same command" in log
    wait_for(lambda: not group_alive(proc.pid), 30, "the workers to stop")
    study = sweep.study("deepsea-n4")
    assert not study.get_trials(states=(TrialState.RUNNING,))
    stopped = study.get_trials(states=(TrialState.FAIL,))
    assert stopped and all("interrupted" in t.user_attrs["fail_reason"] for t in stopped)
    assert {r.info.status for r in sweep.runs()} <= {"FINISHED", "KILLED"}
    again = sweep.run(*longer, n_trials=6, workers=2, timeout=200)
    assert again.returncode == 0, again.stderr[-3000:]
    study = sweep.study("deepsea-n4")
    complete = study.get_trials(states=(TrialState.COMPLETE,))
    assert len(complete) == 6 and len(set(params_of(complete))) == 6
    check_tracking(sweep, study, seeds=1)


@pytest.mark.slow
@pytest.mark.parametrize("storage", sorted(STORAGE_FILES))
def test_two_processes_share_one_study(storage, tmp_path, tracking_uri) -> None:
    """Two sweep processes started together on one new study (a SQLite file; a journal file,
    as on a shared file system without a database server) reach n_trials COMPLETE trials
    together, none run twice."""
    sweep = Sweep(tmp_path, tracking_uri, storage)
    procs = [sweep.start(*TINY, n_trials=6, log=f"sweep{i}.log") for i in range(2)]
    for proc in procs:
        assert proc.wait(timeout=200) == 0, (tmp_path / "sweep0.log").read_text()[-3000:]
    study = sweep.study()
    complete = study.get_trials(states=(TrialState.COMPLETE,))
    assert len(complete) == 6
    assert len(set(params_of(complete))) == 6
    others = [t for t in study.trials if t.state != TrialState.COMPLETE]
    assert all("skipped" in t.user_attrs and not t.params for t in others)  # unrun claims only
    owners = Counter(t.user_attrs["adapt:owner"]["pid"] for t in complete)
    assert set(owners) == {p.pid for p in procs}  # both processes ran trials
    check_tracking(sweep, study, seeds=1)


def run_four_workers(sweep: Sweep) -> None:
    proc = sweep.run(*TINY, n_trials=8, workers=4, timeout=240)
    assert proc.returncode == 0, proc.stderr[-3000:]
    study = sweep.study()
    assert len(study.get_trials(states=(TrialState.COMPLETE,))) == 8
    check_tracking(sweep, study, seeds=1)
    trial_runs = by_role(sweep.runs(), "trial")
    assert {r.data.tags["torch_threads"] for r in trial_runs} == {"1"}
    assert len({r.data.tags["worker_pid"] for r in trial_runs}) > 1


@pytest.mark.slow
def test_four_parallel_workers_lose_no_run_on_the_sqlite_store(tmp_path, tracking_uri) -> None:
    run_four_workers(Sweep(tmp_path, tracking_uri))


# --------------------------------------------------------------------------- MLflow server


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def mlflow_server(tmp_path_factory):
    """A real ``mlflow server`` (SQLite backend, artifact folder) on a free port."""
    folder = tmp_path_factory.mktemp("mlflow-server")
    port = free_port()
    mlflow = Path(sys.executable).with_name("mlflow")
    log = (folder / "server.log").open("w")
    proc = subprocess.Popen(
        [
            str(mlflow),
            "server",
            "--host",
            "127.0.0.1",
            "--port",
            str(port),
            "--backend-store-uri",
            f"sqlite:///{folder / 'mlflow.db'}",
            "--artifacts-destination",
            str(folder / "artifacts"),
            "--workers",
            "2",
        ],
        stdout=log,
        stderr=subprocess.STDOUT,
        start_new_session=True,
        env={**os.environ, "MLFLOW_DISABLE_TELEMETRY": "true"},
    )
    uri = f"http://127.0.0.1:{port}"

    def healthy() -> bool:
        try:
            with urllib.request.urlopen(f"{uri}/health", timeout=2) as response:
                return response.status == 200
        except OSError:
            assert proc.poll() is None, (folder / "server.log").read_text()[-2000:]
            return False

    try:
        wait_for(healthy, 90, "mlflow server /health")
        yield uri, folder
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=20)


@pytest.mark.slow
def test_mlflow_server_round_trip(mlflow_server, tmp_path) -> None:
    uri, folder = mlflow_server
    env = {**os.environ, "MLFLOW_TRACKING_URI": uri, "MLFLOW_DISABLE_TELEMETRY": "true"}
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "adapt.train",
            "env=deepsea",
            "n=3",
            "total_timesteps=2000",
            "algorithm.batch_size=500",
            "algorithm.epochs=3",
            "experiment_name=server-round-trip",
            "progress=false",
        ],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    client = MlflowClient(uri)
    (run,) = client.search_runs([client.get_experiment_by_name("server-round-trip").experiment_id])
    assert run.info.status == "FINISHED" and run.data.metrics[
        "eval/optimal_return"
    ] == pytest.approx(0.99)
    history = client.get_metric_history(run.info.run_id, "eval/exact_return")
    assert {500, 1000, 1500, 2000} <= {m.step for m in history}
    local = client.download_artifacts(run.info.run_id, "config.yaml", str(tmp_path))
    assert "total_timesteps: 2000" in Path(local).read_text()
    stored = list((folder / "artifacts").rglob("learning_curve.png"))
    assert stored, "artifacts go through the server into its artifact folder"


@pytest.mark.slow
def test_four_parallel_workers_lose_no_run_on_the_server(mlflow_server, tmp_path) -> None:
    uri, folder = mlflow_server
    sweep = Sweep(tmp_path, tracking_uri=uri)
    run_four_workers(sweep)
    (parent,) = by_role(sweep.runs(), "parent")
    artifacts = [a.path for a in MlflowClient(uri).list_artifacts(parent.info.run_id)]
    stem = f"{sweep.experiment}__adapt-consistent__deepsea-n3"
    assert sorted(artifacts) == [f"{stem}.html", f"{stem}.png"]  # Optuna's plotly contour too


# --------------------------------------------------------------------------- cluster launchers


def test_slurm_launcher_configs_compose() -> None:
    from hydra.utils import get_class

    for launcher in ("submitit_slurm", "slurm"):
        cfg = composed(
            "experiment=fig4_15", f"hydra/launcher={launcher}", "hydra.sweeper.n_jobs=16"
        )
        target = cfg.hydra.launcher._target_
        assert target == "hydra_plugins.hydra_submitit_launcher.submitit_launcher.SlurmLauncher"
        assert get_class(target).__name__ == "SlurmLauncher"
        assert cfg.hydra.sweeper.n_jobs == 16
    preset = composed("experiment=fig4_15", "hydra/launcher=slurm").hydra.launcher
    assert preset.cpus_per_task == 1 and preset.timeout_min >= 60
    assert "MLFLOW_DISABLE_TELEMETRY=true" in " ".join(preset.setup)


def test_ray_launcher_presets_compose_with_the_join_fixes() -> None:
    """The cluster extra (Makefile's venv) installs hydra-ray-launcher: ``ray`` is its own config
    (a Ray on this machine), ``ray_cluster`` joins $RAY_ADDRESS with the fixes of issue 13."""
    local = composed("experiment=fig4_15", "hydra/launcher=ray").hydra.launcher
    assert local._target_ == "hydra_plugins.hydra_ray_launcher.ray_launcher.RayLauncher"
    assert local.ray.init.address is None
    cfg = composed("experiment=fig4_15", "hydra/launcher=ray_cluster")
    init = cfg.hydra.launcher.ray.init
    assert cfg.hydra.launcher._target_ == local._target_ and init.address
    assert "object_store_memory" in init and init.object_store_memory is None  # Hydra #2893
    env_vars = init.runtime_env.env_vars
    assert env_vars.MLFLOW_TRACKING_URI == os.environ["MLFLOW_TRACKING_URI"]
    assert env_vars.OMP_NUM_THREADS == "1" and cfg.threads == 1
    assert not {k for k in env_vars if "PASSWORD" in k or "USERNAME" in k}  # never via Ray
    assert cfg.hydra.launcher.ray.remote.num_cpus == 1
    # a Ray worker loads numpy before adapt: it starts with the driver's CPU pins instead
    from adapt.cpu_dispatch import PINS

    assert {k: env_vars[k] for k in PINS} == {k: os.environ.get(k, v) for k, v in PINS.items()}


def test_storage_urls_become_absolute(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert resolve_storage("sqlite:///rel.db") == f"sqlite:///{tmp_path / 'rel.db'}"
    assert resolve_storage("rel.log") == str(tmp_path / "rel.log")  # a journal file
    assert resolve_storage("postgresql://u:secret@db/optuna").startswith("postgresql://")
    monkeypatch.setenv("ADAPT_SWEEP_STORAGE", f"sqlite:///{tmp_path / 'env.db'}")
    assert resolve_storage(None) == f"sqlite:///{tmp_path / 'env.db'}"


# --------------------------------------------------------------------------- public API only

#: private uses of optuna, hydra and the Optuna sweeper plugin the sweeper must not make
PRIVATE_API = {
    "the plugin's _impl": r"hydra_optuna_sweeper\._impl|\b_impl\b",
    "hydra._internal": r"hydra\._internal",
    "a study's storage": r"\._storage\b",
    "a trial's id": r"\._trial_id\b",
    "system attrs": r"system_attr",
    "optuna's private helpers": r"\._get_\w+\(",
}
#: and in the sweeper's own code: no swapping of a sampler's random state
SWEEPER_PRIVATE_API = {"a sampler's RandomState": r"RandomState\(|setattr\("}


def test_no_private_optuna_or_hydra_api_in_the_tree() -> None:
    import re

    code = [
        *(PROJECT_ROOT / "hydra_plugins").rglob("*.py"),
        *(PROJECT_ROOT / "adapt").rglob("*.py"),
        *(PROJECT_ROOT / "pipelines").rglob("*.py"),
    ]
    sweeper = PROJECT_ROOT / "hydra_plugins" / "adapt_sweeper"
    found = [
        f"{path.relative_to(PROJECT_ROOT)}:{number}: {what}: {line.strip()}"
        for path in code
        for number, line in enumerate(path.read_text().splitlines(), 1)
        for what, pattern in (
            {**PRIVATE_API, **SWEEPER_PRIVATE_API} if sweeper in path.parents else PRIVATE_API
        ).items()
        if re.search(pattern, line)
    ]
    assert not found, "\n".join(found)


def test_sweep_syntax_becomes_optuna_distributions() -> None:
    from optuna.distributions import CategoricalDistribution, FloatDistribution, IntDistribution

    from hydra_plugins.adapt_sweeper import _space

    space, fixed = _space.parse(
        [
            "a=int(interval(1, 100))",
            "b=interval(0.5, 1.5)",
            "c=tag(log, interval(1e-4, 1e-1))",
            "d=tag(log, int(interval(2, 64)))",
            "e=range(10, 50, 10)",
            "f=range(0, 1, 0.25)",
            "g=choice(adam, sgd)",
            "h=x,y",
            "experiment=fig4_15",
            "i=int(interval(1, 5))",
            "i=3",
        ]
    )
    assert space == {
        "a": IntDistribution(1, 100),
        "b": FloatDistribution(0.5, 1.5),
        "c": FloatDistribution(1e-4, 1e-1, log=True),
        "d": IntDistribution(2, 64, log=True),
        "e": IntDistribution(10, 50, step=10),
        "f": FloatDistribution(0, 1, step=0.25),
        "g": CategoricalDistribution(["adam", "sgd"]),
        "h": CategoricalDistribution(["x", "y"]),
    }
    assert fixed == {"experiment": "fig4_15", "i": "3"}
    assert _space.describe(space["a"]) == "int(interval(1, 100))"
    assert _space.describe(space["c"]) == "tag(log, float(interval(0.0001, 0.1)))"
    assert _space.describe(space["d"]) == "tag(log, int(interval(2, 64)))"
    assert _space.describe(space["e"]) == "range(10, 50, step=10)"
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    trial = study.ask()
    for name, dist in space.items():
        _space.suggest(trial, name, dist)
    assert study.trials[0].distributions == space  # suggest_* records the same distributions
