"""Names are data, never syntax (issue 35): a study name with quotes, backslashes, an
interpolation, SQL and path pieces runs a sweep as it is, through each sink it enters — Hydra
overrides (the trial jobs' ``sweep.study``), MLflow search filters, the SQL of the study and
MLflow stores, and file names (the contour PNG/HTML); one that cannot name a study is refused
in one line before anything starts."""

from __future__ import annotations

import sqlite3
import subprocess
from pathlib import Path

import optuna
import pytest
from hydra import compose, initialize_config_dir
from mlflow.tracking import MlflowClient
from omegaconf import OmegaConf
from optuna.trial import TrialState

from adapt.run.config import CONF_DIR
from adapt.sweeps.contour import file_name
from adapt.sweeps.studies import hydra_quoted
from tests.test_sweep import TINY, Sweep, by_role, in_process_sweep

optuna.logging.set_verbosity(optuna.logging.ERROR)

#: the issue's probe, then every character class that is syntax somewhere downstream (no
#: ``${``: Hydra's ``instantiate`` of ``hydra.sweeper`` resolves an escaped interpolation twice,
#: before the sweeper runs; :data:`NAMES` has them, as a job config passes them)
HOSTILE = "x' OR '1'='1\"; DROP TABLE studies; -- \\ $x {y} ,]=[ ../é"
#: names each quoting or escaping rule must pass unchanged
NAMES = [
    "x' OR '1'='1",
    'a"b',
    "a'b\"c",
    "a\\b",
    "a\\",
    "a\\'b",
    "a''b",
    "'",
    "\\",
    "${oops}",
    "\\${oops}",
    "a\\\\${x}",
    "${x:'y'}",
    "a,b]=[c",
    "  spaced  ",
    "é 日本",
    "x/../y",
    "50%_x",
    HOSTILE,
]


def _env(sweep: Sweep, home: Path) -> None:
    sweep.env["ADAPT_HOME"] = str(home)


@pytest.fixture(scope="module")
def hostile_sweep(tmp_path_factory: pytest.TempPathFactory):
    """One finished 2-trial sweep of study :data:`HOSTILE` in its own ADAPT_HOME: its own
    SQLite study storage and SQLite MLflow store."""
    folder = tmp_path_factory.mktemp("hostile")
    sweep = Sweep(folder, f"sqlite:///{folder / 'mlflow.db'}")
    _env(sweep, folder)
    proc = sweep.run(*TINY, f"hydra.sweeper.study_name={hydra_quoted(HOSTILE)}", n_trials=2)
    return sweep, proc


def _study(sweep: Sweep) -> optuna.Study:
    return optuna.load_study(study_name=HOSTILE, storage=sweep.storage)


@pytest.mark.slow
def test_the_sweep_runs_with_the_hostile_name_and_leaves_nothing_running(hostile_sweep) -> None:
    sweep, proc = hostile_sweep
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Traceback" not in proc.stdout + proc.stderr
    assert "contour plot failed" not in proc.stdout + proc.stderr
    study = _study(sweep)
    assert [t.state for t in study.trials] == [TrialState.COMPLETE] * 2
    runs = sweep.runs()
    assert len(runs) == 1 + 2 + 2  # parent, 2 trials, 1 seed each
    assert {r.info.status for r in runs} == {"FINISHED"}


# --------------------------------------------------------------------------- Hydra overrides


def test_override_values_are_quoted_as_data() -> None:
    """Every name reaches a job's config unchanged through ``++sweep.study=<hydra_quoted>``:
    never parsed as a list, a sweep or a second override, never resolved as an interpolation."""
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        for name in NAMES:
            override = f"++sweep.study={hydra_quoted(name)}"
            cfg = compose("train", overrides=["experiment=fig4_15", override])
            assert OmegaConf.select(cfg, "sweep.study") == name, override


@pytest.mark.slow
def test_the_trial_jobs_receive_the_study_name_exactly(hostile_sweep) -> None:
    sweep, _ = hostile_sweep
    jobs = [r for r in sweep.runs() if r.data.tags.get("sweep.role") in ("trial", "seed")]
    assert len(jobs) == 4
    assert {r.data.tags["optuna.study"] for r in jobs} == {HOSTILE}  # from ++sweep.study
    saved = sorted((sweep.folder / "multirun").rglob(".hydra/config.yaml"))
    assert len(saved) == 2
    assert {OmegaConf.load(p).sweep.study for p in saved} == {HOSTILE}


# --------------------------------------------------------------------------- MLflow filters


def test_study_runs_finds_each_study_by_its_exact_name(tmp_path, monkeypatch) -> None:
    """Names one quote apart are told apart; a name with both quotes (no MLflow string literal
    holds it) is found too; the trial number narrows."""
    from adapt.run import tracking

    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{tmp_path / 'mlflow.db'}")
    experiment = tracking.ensure_experiment("names")
    client = MlflowClient(tracking.tracking_uri())
    ids = {}
    for name in [*NAMES, "x OR 1=1", "a''b'", "a\\\\"]:
        for trial in (0, 1):
            tags = {"optuna.study": name, "optuna.trial": str(trial)}
            ids[name, trial] = client.create_run(experiment, tags=tags).info.run_id
    for name in NAMES:
        found = {r.info.run_id for r in tracking.study_runs("names", name)}
        assert found == {ids[name, 0], ids[name, 1]}, name
        (one,) = tracking.study_runs("names", name, 1)
        assert one.info.run_id == ids[name, 1]
    assert tracking.study_runs("names", "x' OR '1'='1 ") == []
    assert tracking.study_runs("no such experiment", HOSTILE) == []


def test_stale_trials_of_a_hostile_study_are_settled(tmp_path, monkeypatch) -> None:
    """The Settler (the path that crashed in the issue's probe) finds a dead trial's MLflow run
    by the study's name: it marks the trial FAIL and its RUNNING run KILLED."""
    from adapt.run.tracking import TrackedRun
    from hydra_plugins.adapt_sweeper._owners import OWNER_ATTR, current_owner
    from hydra_plugins.adapt_sweeper._study import Settler, open_storage

    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    monkeypatch.setenv("MLFLOW_TRACKING_URI", uri)
    dead = subprocess.Popen(["true"])
    dead.wait()
    storage = open_storage(f"sqlite:///{tmp_path / 'optuna.db'}")
    study = optuna.create_study(study_name=HOSTILE, storage=storage, direction="maximize")
    trial = study.ask()
    trial.set_user_attr(OWNER_ATTR, {**current_owner(), "pid": dead.pid})
    tags = {"optuna.study": HOSTILE, "optuna.trial": str(trial.number), "sweep.role": "trial"}
    running = TrackedRun("stale", "dead trial", tags=tags)
    other = TrackedRun("stale", "another study", tags={**tags, "optuna.study": "x"})
    Settler(storage, "stale", grace=30).settle_stale(study)
    assert study.trials[trial.number].state == TrialState.FAIL
    assert MlflowClient(uri).get_run(running.run_id).info.status == "KILLED"
    assert MlflowClient(uri).get_run(other.run_id).info.status == "RUNNING"


# --------------------------------------------------------------------------- SQL


@pytest.mark.slow
def test_the_stores_hold_the_name_as_a_value(hostile_sweep) -> None:
    """The study storage and the MLflow store, read with sqlite3 itself: the name is one value
    (bound parameters), every table is still there."""
    sweep, _ = hostile_sweep
    with sqlite3.connect(sweep.folder / "optuna.db") as db:
        assert db.execute("SELECT study_name FROM studies").fetchall() == [(HOSTILE,)]
        tables = {t for (t,) in db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        assert {"studies", "trials", "trial_params", "trial_values"} <= tables
        assert db.execute("SELECT count(*) FROM trials").fetchone() == (2,)
    with sqlite3.connect(sweep.folder / "mlflow.db") as db:
        (parent,) = by_role(sweep.runs(), "parent")
        row = db.execute("SELECT name FROM runs WHERE run_uuid = ?", (parent.info.run_id,))
        assert row.fetchall() == [(HOSTILE,)]
        tagged = db.execute(
            "SELECT count(*) FROM tags WHERE key = 'optuna.study' AND value = ?", (HOSTILE,)
        )
        assert tagged.fetchone() == (5,)  # the parent, 2 trial runs and 2 seed runs


# --------------------------------------------------------------------------- file names


def test_contour_file_names_are_plain_names_in_their_folder(tmp_path) -> None:
    assert file_name("e/adapt-consistent/deepsea-n5") == "e__adapt-consistent__deepsea-n5.png"
    made = {n: file_name(n) for n in [*NAMES, "", ".", "..", ".hidden", "-rf", "a" * 400]}
    assert len(set(made.values())) == len(made)  # two names never share a file
    for name, made_name in made.items():
        assert "/" not in made_name and not made_name.startswith((".", "-")), name
        assert len(made_name.encode()) <= 200
        path = tmp_path / made_name
        path.write_text(name)  # a name the file system takes
        assert path.parent == tmp_path


@pytest.mark.slow
def test_the_sweep_draws_its_contour_under_a_plain_name(hostile_sweep) -> None:
    sweep, proc = hostile_sweep
    run_dir = sweep.folder / "multirun"  # hydra.sweep.dir
    drawn = sorted(p.name for p in run_dir.iterdir() if p.suffix in (".png", ".html"))
    assert drawn == [file_name(HOSTILE, ".html"), file_name(HOSTILE)]
    assert f"Contour plot: {run_dir / file_name(HOSTILE)}" in proc.stderr + proc.stdout
    (parent,) = by_role(sweep.runs(), "parent")
    artifacts = {
        a.path for a in MlflowClient(sweep.tracking_uri).list_artifacts(parent.info.run_id)
    }
    assert artifacts == {file_name(HOSTILE), file_name(HOSTILE, ".html")}


# --------------------------------------------------------------------------- refused names


@pytest.mark.parametrize(
    ("name", "reason"),
    [
        ("two\nlines", "control characters"),
        ("x" * 251, "251 characters; at most 250"),
    ],
)
def test_a_name_that_cannot_name_a_study_is_refused_before_anything_starts(
    name, reason, monkeypatch, capsys, tmp_path
) -> None:
    sweep = Sweep(tmp_path, f"sqlite:///{tmp_path / 'mlflow.db'}")
    capsys.readouterr()
    with pytest.raises(SystemExit) as stop:
        overrides = (*TINY, f"hydra.sweeper.study_name={hydra_quoted(name)}")
        in_process_sweep(monkeypatch, sweep, *overrides, n_trials=1)
    assert stop.value.code == 2
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: hydra.sweeper.study_name"), lines
    assert reason in lines[0]
    assert not (tmp_path / "optuna.db").exists() and not (tmp_path / "mlflow.db").exists()
