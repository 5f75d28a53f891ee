"""Stores written by the old pins (Optuna 2.10.1, SQLAlchemy 1.4, MLflow 3.16) upgraded in place by
their own libraries' migrations: tests/data/old_stores (make_old_stores.sh wrote them).

MLflow 3.18's SQL store would migrate the 3.16 schema on its own as it opens it (the release
adds tables), Optuna 4.9 refuses the 2.10 schema: adapt refuses both, in one line naming the
command that upgrades the store; after those commands adapt reads what the old stack wrote and
adds to it.
"""

from __future__ import annotations

import gzip
import hashlib
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import mlflow
import optuna
import pytest

from adapt.run.tracking import TrackedRun, TrackingError, check_schema, experiment_runs, program
from adapt.sweeps.studies import SweepError, storage_outdated
from hydra_plugins.adapt_sweeper._study import open_storage

OLD = Path(__file__).parent / "data" / "old_stores"
EXPECTED = json.loads((OLD / "expected.json").read_text())
_spec = importlib.util.spec_from_file_location("old_stores_snapshot", OLD / "snapshot.py")
snapshot = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(snapshot)
BIN = Path(sys.executable).parent
TRAIN_RUN = "old-train/adapt-consistent/deepsea-n3/seed0"
#: the sweep of make_old_stores.sh, resumed for one more trial
SWEEP = [
    "experiment=fig4_15",
    "n=3",
    "total_timesteps=3000",
    "algorithm.batch_size=int(interval(100,1000))",
    "algorithm.epochs=int(interval(1,10))",
    "sweep.seeds=1",
    "experiment_name=old-sweep",
]


@pytest.fixture
def old(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A folder holding copies of the old stores, the default stores of this process."""
    for name in ("mlflow.db", "optuna.db"):
        (tmp_path / name).write_bytes(gzip.decompress((OLD / f"{name}.gz").read_bytes()))
    monkeypatch.setenv("ADAPT_HOME", str(tmp_path))
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{tmp_path / 'mlflow.db'}")
    monkeypatch.setenv("ADAPT_SWEEP_STORAGE", f"sqlite:///{tmp_path / 'optuna.db'}")
    return tmp_path


def digests(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.glob("*.db")}


def adapt_train(*args: str, env: dict[str, str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "adapt.train", *args],
        env={**os.environ, **env},
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_old_stores_refused_in_one_line_and_left_as_they_are(old: Path) -> None:
    uri, url = f"sqlite:///{old / 'mlflow.db'}", f"sqlite:///{old / 'optuna.db'}"
    before = digests(old)
    with pytest.raises(TrackingError) as mlflow_error:
        check_schema(uri)
    assert str(mlflow_error.value).startswith(
        f"{uri}: schema revision b7e2c1a4d9f3 is of an older MLflow (MLflow {mlflow.__version__}"
        " needs "
    )
    assert str(mlflow_error.value).endswith(
        f"back it up, then upgrade it in place: {program('mlflow')} db upgrade {uri}"
    )
    with pytest.raises(SweepError) as optuna_error:
        open_storage(url)
    assert str(optuna_error.value).startswith(
        f"hydra.sweeper.storage={url}: schema revision v2.6.0.a is of an older Optuna "
        f"(Optuna {optuna.__version__} needs "
    )
    assert str(optuna_error.value).endswith(
        f"upgrade it in place: {program('optuna')} storage upgrade --storage {url}"
    )
    assert digests(old) == before  # neither migrated nor touched


def test_a_store_another_process_is_creating_is_waited_for_not_refused(old: Path) -> None:
    """A store mid-creation passes through its migrations' older revisions: while its creator
    holds the store's lock (here: upgrading the old store), a client waits for it, then reads
    the store at its head revision (CI once saw a sweep refuse a store its peer was creating)."""
    from adapt.run import tracking

    uri = f"sqlite:///{old / 'mlflow.db'}"
    code = (
        "import subprocess, sys, time\n"
        "from adapt.run.tracking import sqlite_lock\n"
        "with sqlite_lock(sys.argv[1]):\n"
        "    print('held', flush=True)\n"
        "    time.sleep(3)\n"
        "    subprocess.run([sys.argv[2], 'db', 'upgrade', sys.argv[1]], check=True,"
        " capture_output=True)\n"
    )
    holder = subprocess.Popen(
        [sys.executable, "-c", code, uri, program("mlflow")], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline() == "held\n"
        tracking._check_schema.cache_clear()
        store = tracking._client_for(uri)
        assert holder.wait(timeout=300) == 0
    finally:
        holder.kill()
        holder.wait()
    assert "Default" in [e.name for e in store.search_experiments()]


@pytest.mark.slow
def test_the_cli_ends_with_the_upgrade_line(old: Path) -> None:
    """A run refused by the old MLflow store; a sweep (on a new MLflow store) by the old study."""
    uri, url = f"sqlite:///{old / 'mlflow.db'}", f"sqlite:///{old / 'optuna.db'}"
    before = digests(old)
    run = adapt_train(
        "env=deepsea", "n=3", "total_timesteps=300", "progress=false", env={}, cwd=old
    )
    line = run.stderr.strip().splitlines()[-1]
    assert run.returncode == 2, run.stderr[-2000:]
    assert line.startswith(f"error: {uri}: schema revision b7e2c1a4d9f3 is of an older MLflow")
    assert line.endswith(f" db upgrade {uri}")
    (old / "fresh").mkdir()
    fresh = f"sqlite:///{old / 'fresh' / 'mlflow.db'}"
    sweep = adapt_train(
        "--multirun", *SWEEP, "hydra.sweeper.n_trials=3", f"hydra.sweep.dir={old / 'multirun'}",
        env={"MLFLOW_TRACKING_URI": fresh}, cwd=old,
    )  # fmt: skip
    line = sweep.stderr.strip().splitlines()[-1]
    assert sweep.returncode == 2, sweep.stderr[-2000:]
    assert line.startswith(f"error: hydra.sweeper.storage={url}: schema revision v2.6.0.a is")
    assert line.endswith(f" storage upgrade --storage {url}")
    assert digests(old) == before


def test_the_upgrade_line_masks_the_password() -> None:
    line = str(
        storage_outdated("postgresql://adapt:s3cret@db/optuna", "v2.6.0.a", "v3.2.0.a", True)
    )
    assert "s3cret" not in line
    assert line.endswith("storage upgrade --storage 'postgresql://adapt:***@db/optuna'")
    unknown = str(storage_outdated("sqlite:///x.db", "v9.9.9.a", "v3.2.0.a", False))
    assert "unknown to Optuna" in unknown and "storage upgrade" not in unknown


@pytest.mark.slow
def test_upgraded_in_place_by_their_own_migrations(old: Path) -> None:
    uri, url = f"sqlite:///{old / 'mlflow.db'}", f"sqlite:///{old / 'optuna.db'}"
    for command in (
        [BIN / "mlflow", "db", "upgrade", uri],
        [BIN / "optuna", "storage", "upgrade", "--storage", url],
    ):
        done = subprocess.run(command, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
    check_schema(uri)  # current now
    storage = open_storage(url)
    assert storage.get_current_version() == storage.get_head_version()

    # what the old stack read of them (expected.json), read the same by adapt now
    read = json.loads(
        json.dumps({"runs": snapshot.read_runs(old), "study": snapshot.read_study(old)})
    )
    assert read == EXPECTED
    train = read["runs"][TRAIN_RUN]
    assert train["status"] == "FINISHED"
    assert (train["params"]["seed"], train["params"]["total_timesteps"]) == ("0", "3000")
    assert train["metrics"]["eval/exact_return"] == pytest.approx(0.99, abs=1e-12)
    trials = read["study"]["trials"]
    assert [(t["number"], t["state"], t["params"]) for t in trials] == [
        (0, "COMPLETE", {"algorithm.batch_size": 582, "algorithm.epochs": 6}),
        (1, "COMPLETE", {"algorithm.batch_size": 976, "algorithm.epochs": 4}),
    ]
    assert trials[0]["values"] == [pytest.approx(0.99, abs=1e-12)]
    assert "adapt:owner" in trials[0]["user_attrs"]
    assert "adapt:config" in read["study"]["user_attrs"]

    # a new run in the upgraded MLflow store (a new experiment: its artifacts beside the store)
    with TrackedRun("after-upgrade", "probe", params={"upgraded": "yes"}) as run:
        run.log_metric("probe", 1.5, step=0)
    [new] = experiment_runs("after-upgrade")
    assert (new["status"], new["params"], new["metrics"]) == (
        "FINISHED",
        {"upgraded": "yes"},
        {"probe": 1.5},
    )
    assert len(experiment_runs("old-train")) == 1

    # the old study resumed by a sweep: one more trial (its runs in a new MLflow store: the old
    # experiment's artifact location is the folder make_old_stores.sh wrote in)
    fresh = f"sqlite:///{old / 'fresh' / 'mlflow.db'}"
    (old / "fresh").mkdir()
    sweep = adapt_train(
        "--multirun", *SWEEP, "hydra.sweeper.n_trials=3", f"hydra.sweep.dir={old / 'multirun'}",
        env={"MLFLOW_TRACKING_URI": fresh}, cwd=old,
    )  # fmt: skip
    assert sweep.returncode == 0, sweep.stderr[-2000:]
    after = snapshot.read_study(old)["trials"]
    assert json.loads(json.dumps(after[:2])) == EXPECTED["study"]["trials"]
    assert [(t["number"], t["state"]) for t in after] == [
        (0, "COMPLETE"),
        (1, "COMPLETE"),
        (2, "COMPLETE"),
    ]
