"""Faults of the tracking path end in one line and lose nothing (README, "When things fail"):
real ``mlflow server`` processes killed, real SQLite files truncated, a real read-only bind
mount, a real full tmpfs, real SIGKILL and SIGTERM of ``python -m adapt.train``.

Each test runs the CLI as a user does and checks the one line on stderr, the exit code and the
store afterwards: metric counts equal to an undisturbed run's where the fault is recoverable.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from adapt.local_servers import Process, free_port, mlflow_server, wait_for

pytestmark = pytest.mark.slow

#: a Deep Sea run of ≈ 4,000 metrics (a few seconds of training)
RUN = ["env=deepsea", "n=5", "total_timesteps=250000", "experiment_name=faults"]


def start_run(
    home: Path, uri: str | None = None, *args: str, cwd: Path | None = None, **env: str
) -> subprocess.Popen:
    """``python -m adapt.train`` of :data:`RUN` (and ``args``) on store ``uri`` (default: the
    SQLite store of ``home``), in ``cwd`` (default ``home``: Hydra's outputs/)."""
    environ = {**os.environ, "ADAPT_HOME": str(home), **env}
    environ.pop("MLFLOW_TRACKING_URI", None)
    if uri:
        environ["MLFLOW_TRACKING_URI"] = uri
    return subprocess.Popen(
        [sys.executable, "-m", "adapt.train", *RUN, *args],
        cwd=cwd or home,
        env=environ,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def finish(proc: subprocess.Popen, timeout: float = 600) -> tuple[int, str]:
    """Exit code and stderr without the progress bars and MLflow's own start-up log lines."""
    _, err = proc.communicate(timeout=timeout)
    lines = [
        line
        for line in re.split(r"[\r\n]", err)
        if line.strip() and "step/s]" not in line and " INFO " not in line and "%|" not in line
    ]
    return proc.returncode, "\n".join(lines)


def counts(db: Path, run_id: str | None = None) -> dict[str, int]:
    """Metric rows per run (or of ``run_id``) in SQLite store ``db``."""
    with sqlite3.connect(db) as store:
        rows = store.execute("SELECT run_uuid, count(*) FROM metrics GROUP BY run_uuid").fetchall()
    found = dict(rows)
    return {run_id: found.get(run_id, 0)} if run_id else found


def status(db: Path, run_id: str) -> str:
    with sqlite3.connect(db) as store:
        return store.execute("SELECT status FROM runs WHERE run_uuid=?", (run_id,)).fetchone()[0]


def only_run(db: Path) -> str:
    with sqlite3.connect(db) as store:
        (run_id,) = store.execute("SELECT run_uuid FROM runs").fetchone()
    return run_id


def spooled_metrics(folder: Path) -> int:
    lines = (folder / "ops.jsonl").read_text().splitlines()
    return sum(1 for line in lines if line.startswith('{"m"'))


def spools(home: Path) -> list[Path]:
    return sorted(p for p in (home / "spool").glob("*") if p.is_dir())


@pytest.fixture(scope="module")
def undisturbed(tmp_path_factory: pytest.TempPathFactory) -> int:
    """The metric count of the run undisturbed (the same config: the same count)."""
    home = tmp_path_factory.mktemp("undisturbed")
    code, err = finish(start_run(home))
    assert code == 0, err
    db = home / "mlflow.db"
    return counts(db, only_run(db))[only_run(db)]


@pytest.fixture
def server(tmp_path: Path) -> Iterator[tuple[str, Path, list[Process]]]:
    """A real ``mlflow server`` on a SQLite backend; its URI, backend file and processes (the
    test may kill and restart it on the same port)."""
    folder = tmp_path / "server"
    backend = folder / "server.db"
    folder.mkdir()
    uri, process = mlflow_server(folder, f"sqlite:///{backend}", {}, workers=1)
    processes = [process]
    yield uri, backend, processes
    for proc in processes:
        proc.stop()


def restart(folder: Path, backend: Path, uri: str) -> Process:
    port = int(uri.rsplit(":", 1)[1])
    _, process = mlflow_server(folder, f"sqlite:///{backend}", {}, port=port, workers=1)
    return process


def wait_for_metrics(db: Path, at_least: int = 1, timeout: float = 300) -> str:
    """The run id once the store ``db`` has ``at_least`` of its metrics."""

    def logged() -> bool:
        try:
            return any(n >= at_least for n in counts(db).values())
        except sqlite3.Error:
            return False

    wait_for(logged, timeout, f"{at_least} metrics in {db}")
    return max(counts(db).items(), key=lambda item: item[1])[0]


def kill(process: Process) -> None:
    os.killpg(process.proc.pid, signal.SIGKILL)
    process.proc.wait(30)


def run_then_kill_the_server(
    tmp_path: Path, server, drain: float
) -> tuple[subprocess.Popen, Path, str]:
    """A run on ``server`` (the fixture), the server killed once the run's metrics arrive:
    the run's process, its home and its id."""
    uri, backend, processes = server
    home = tmp_path / "home"
    home.mkdir()
    proc = start_run(home, uri, ADAPT_TRACKING_DRAIN_SECONDS=str(drain))
    run_id = wait_for_metrics(backend)
    kill(processes[0])
    return proc, home, run_id


def test_a_server_that_dies_for_good_leaves_a_spool_that_sync_delivers(
    tmp_path: Path, server, undisturbed: int
) -> None:
    uri, backend, processes = server
    proc, home, run_id = run_then_kill_the_server(tmp_path, server, drain=3)
    code, err = finish(proc)
    folder = home / "spool" / run_id
    assert code == 2, err
    assert err.count("\n") == 0 and "Traceback" not in err, err
    assert err.startswith(f"error: {uri}: ") and " since " in err
    assert f"kept in {folder}; once the store is back: python -m adapt.sync {folder}" in err
    assert status(backend, run_id) == "RUNNING"  # the server died with the run in it

    processes.append(restart(backend.parent, backend, uri))
    sync = [sys.executable, "-m", "adapt.sync", str(folder)]
    env = {**os.environ, "MLFLOW_TRACKING_URI": uri, "ADAPT_HOME": str(home)}
    done = subprocess.run(sync, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-1].startswith(f"delivered {run_id}: ")  # after MLflow's link
    assert status(backend, run_id) == "FINISHED"
    assert counts(backend, run_id)[run_id] == undisturbed
    artifacts = {p.name for p in (backend.parent / "artifacts").rglob("*") if p.is_file()}
    assert {"metrics.csv", "config.yaml", "learning_curve.png"} <= artifacts
    again = subprocess.run(sync, env=env, capture_output=True, text=True, timeout=300)
    assert again.returncode == 2 and again.stderr.startswith(f"error: {folder}: not a spool")
    assert counts(backend, run_id)[run_id] == undisturbed  # idempotent: nothing twice


def test_a_server_back_within_the_drain_loses_nothing(
    tmp_path: Path, server, undisturbed: int
) -> None:
    uri, backend, processes = server
    proc, home, run_id = run_then_kill_the_server(tmp_path, server, drain=120)
    time.sleep(20)
    processes.append(restart(backend.parent, backend, uri))
    code, err = finish(proc)
    assert code == 0, err
    assert status(backend, run_id) == "FINISHED"
    assert counts(backend, run_id)[run_id] == undisturbed
    assert spools(home) == []


def test_a_server_down_from_the_start_is_one_line(tmp_path: Path) -> None:
    uri = f"http://127.0.0.1:{free_port()}"
    started = time.monotonic()
    code, err = finish(start_run(tmp_path, uri), timeout=120)
    assert code == 2
    assert err == (
        f"error: {uri}: unreachable (Connection refused) — start the tracking server, or set "
        "MLFLOW_TRACKING_URI to one that answers"
    )
    assert time.monotonic() - started < 60  # no minutes of retries (MLflow's default)


def test_sigkill_of_a_run_is_reaped_by_the_next_command_with_every_spooled_metric(
    tmp_path: Path,
) -> None:
    proc = start_run(tmp_path)
    wait_for(lambda: len(spools(tmp_path)) == 1, 300, "the run's spool")
    folder = spools(tmp_path)[0]
    wait_for(lambda: spooled_metrics(folder) > 200, 300, "200 spooled metrics")
    proc.send_signal(signal.SIGKILL)
    proc.wait(30)
    run_id, measured = folder.name, spooled_metrics(folder)
    db = tmp_path / "mlflow.db"
    assert status(db, run_id) == "RUNNING"
    code, err = finish(start_run(tmp_path, None, "total_timesteps=100"))
    assert code == 0, err
    assert status(db, run_id) == "KILLED"
    assert counts(db, run_id)[run_id] == measured  # every metric it measured
    series = next((tmp_path / "mlartifacts").glob(f"*/{run_id}/artifacts/metrics.csv"), None)
    series = series or next((tmp_path / "mlartifacts").rglob(f"{run_id}/artifacts/metrics.csv"))
    assert len(series.read_text().splitlines()) > 1
    with sqlite3.connect(db) as store:
        (reason,) = store.execute(
            "SELECT value FROM tags WHERE run_uuid=? AND key='error'", (run_id,)
        ).fetchone()
    assert f"its process {proc.pid} on " in reason and "is gone" in reason
    assert not folder.exists()


def test_sigterm_is_one_line_and_the_run_killed_with_its_metrics(tmp_path: Path) -> None:
    proc = start_run(tmp_path)
    wait_for(lambda: len(spools(tmp_path)) == 1, 300, "the run's spool")
    folder = spools(tmp_path)[0]
    wait_for(lambda: spooled_metrics(folder) > 200, 300, "200 spooled metrics")
    proc.send_signal(signal.SIGTERM)
    code, err = finish(proc)
    run_id = folder.name
    db = tmp_path / "mlflow.db"
    assert code == 1
    assert err == f"interrupted: run {run_id} marked KILLED"
    assert status(db, run_id) == "KILLED"
    with sqlite3.connect(db) as store:
        distinct = store.execute(
            "SELECT count(DISTINCT key || '@' || step) FROM metrics WHERE run_uuid=?", (run_id,)
        ).fetchone()[0]
    series = next((tmp_path / "mlartifacts").rglob(f"{run_id}/artifacts/metrics.csv"))
    assert distinct == len(series.read_text().splitlines()) - 1 > 200


def _stored(tmp_path: Path) -> Path:
    """A store holding one finished run, in ``tmp_path/store``."""
    home = tmp_path / "store"
    home.mkdir()
    code, err = finish(start_run(home, None, "total_timesteps=100"))
    assert code == 0, err
    return home


def test_a_truncated_store_is_one_line_and_left_as_it_was(tmp_path: Path) -> None:
    home = _stored(tmp_path)
    db = home / "mlflow.db"
    with db.open("r+b") as handle:
        handle.truncate(db.stat().st_size // 2)
    before = db.read_bytes()
    code, err = finish(start_run(home), timeout=120)
    assert code == 2
    assert re.fullmatch(
        rf"error: sqlite:///{re.escape(str(db))}: corrupt \(database disk image is malformed: "
        r"[\d,]+ of its [\d,]+ bytes\) — restore it from a backup, or move it aside and a new "
        r"store starts in its place",
        err,
    ), err
    assert db.read_bytes() == before


def _mount(*args: str) -> None:
    done = subprocess.run(["mount", *args], capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"mount {' '.join(args)} is not allowed here: {done.stderr.strip()}")


def test_a_read_only_store_is_one_line(tmp_path: Path) -> None:
    home = _stored(tmp_path)
    before = counts(home / "mlflow.db")
    view = tmp_path / "read-only"
    view.mkdir()
    _mount("--bind", "-o", "ro", str(home), str(view))
    try:
        code, err = finish(start_run(view, cwd=tmp_path), timeout=120)
    finally:
        subprocess.run(["umount", str(view)], check=True)
    assert code == 2
    assert err == (
        f"error: sqlite:///{view}/mlflow.db: {view} is not writable (read-only) — make {view} "
        "writable, or point ADAPT_HOME (or MLFLOW_TRACKING_URI) at a writable folder"
    )
    assert counts(home / "mlflow.db") == before


def test_a_full_disk_is_one_line_and_keeps_what_was_stored(tmp_path: Path) -> None:
    disk = tmp_path / "disk"
    disk.mkdir()
    _mount("-t", "tmpfs", "-o", "size=4m", "tmpfs", str(disk))
    try:
        code, err = finish(start_run(disk, None, "total_timesteps=100"))
        assert code == 0, err
        filler = disk / "filler"
        free = shutil.disk_usage(disk).free
        filler.write_bytes(b"\0" * max(free - 150_000, 0))
        proc = start_run(disk)
        code, err = finish(proc)
        assert code == 2
        assert err.count("\n") == 0 and "Traceback" not in err, err
        assert "No space left on device" in err or "database or disk is full" in err, err
        assert "free space on" in err
        filler.unlink()
        db = disk / "mlflow.db"
        runs = counts(db)
        # the next command ends the run (KILLED, its process gone) if the full disk kept its
        # end from the store, and delivers what its spool kept
        code, err = finish(start_run(disk, None, "total_timesteps=100"))
        assert code == 0, err
        with sqlite3.connect(db) as store:
            states = dict(store.execute("SELECT run_uuid, status FROM runs").fetchall())
        assert "RUNNING" not in states.values(), states
        assert all(counts(db).get(r, 0) >= n for r, n in runs.items())
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=False)


def test_the_reaper_ends_dead_runs_of_this_host_only(tracking_uri: str) -> None:
    """``reap_dead_runs`` (every run's start, ``pipelines.run``'s reconcile): KILLED for a run
    whose process of this host is gone; a live one and another host's are left RUNNING."""
    from mlflow.tracking import MlflowClient

    from adapt.run.owner import current_owner
    from adapt.run.tracking import OWNER_TAG, ensure_experiment, reap_dead_runs

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    owners = {
        "dead": {**current_owner(), "pid": dead.pid},
        "alive": current_owner(),
        "elsewhere": {"host": "another-host", "pid": 1, "started": 0.0},
    }
    store = MlflowClient(tracking_uri)
    experiment = ensure_experiment("reaper")
    runs = {
        name: store.create_run(experiment, tags={OWNER_TAG: json.dumps(owner)}).info.run_id
        for name, owner in owners.items()
    }
    reaped = reap_dead_runs(store)
    assert runs["dead"] in reaped and not {runs["alive"], runs["elsewhere"]} & set(reaped)
    states = {name: store.get_run(run_id).info.status for name, run_id in runs.items()}
    assert states == {"dead": "KILLED", "alive": "RUNNING", "elsewhere": "RUNNING"}
    reason = store.get_run(runs["dead"]).data.tags["error"]
    assert reason.startswith(f"its process {dead.pid} on ") and "is gone" in reason


def test_a_dead_run_whose_spool_another_process_delivers_is_waited_for(
    tracking_uri: str, tmp_path: Path
) -> None:
    """Two jobs starting together on a cluster both reap the run of a killed worker, its end
    FINISHED still in its spool: the one that finds the other delivering it (the spool's lock
    taken) returns once the store holds that end — so the retried job, asking next for its
    FINISHED run, finds it and is not run twice (CI at 5895ca8: 17 runs of 16 jobs)."""
    import threading

    from mlflow.tracking import MlflowClient

    from adapt.run.owner import current_owner
    from adapt.run.spool import Spool, end_op, metric_op
    from adapt.run.tracking import OWNER_TAG, SPOOL_TAG, ensure_experiment, reap_dead_runs

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    owner = {**current_owner(), "pid": dead.pid}
    store = MlflowClient(tracking_uri)
    run_id = store.create_run(ensure_experiment("reaped-twice")).info.run_id
    folder = tmp_path / "spool" / run_id
    store.set_tag(run_id, SPOOL_TAG, str(folder))
    store.set_tag(run_id, OWNER_TAG, json.dumps(owner))
    spool = Spool.create(folder, tracking_uri, run_id, owner)
    now = int(time.time() * 1000)
    spool.append(metric_op("eval/return", 1.0, now, 0))
    spool.append(end_op("FINISHED", now))
    spool.close()
    holder = subprocess.Popen(  # the other reaper: holds the spool's lock while it delivers
        [
            sys.executable,
            "-c",
            "import sys; from filelock import FileLock; lock = FileLock(sys.argv[1]); "
            "lock.acquire(); print('locked', flush=True); sys.stdin.readline(); lock.release()",
            str(folder / "lock"),
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert holder.stdout.readline().strip() == "locked"
    seen: dict[str, object] = {}

    def reap() -> None:
        seen["reaped"] = reap_dead_runs(store)
        seen["status"] = store.get_run(run_id).info.status

    reaper = threading.Thread(target=reap)
    reaper.start()
    time.sleep(2.0)
    assert reaper.is_alive(), f"the reaper returned while the spool was being delivered: {seen}"
    store.log_metric(run_id, "eval/return", 1.0, now, 0)  # what the other reaper delivers …
    store.set_terminated(run_id, "FINISHED", now)  # … its end last, then removes the spool …
    shutil.rmtree(folder)
    holder.communicate("\n", timeout=60)  # … and frees its lock (deliver_spool's order)
    reaper.join(timeout=60)
    assert not reaper.is_alive()
    assert run_id in seen["reaped"] and seen["status"] == "FINISHED", seen
    assert store.get_run(run_id).info.status == "FINISHED"
