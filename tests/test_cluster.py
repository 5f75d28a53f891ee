"""Sweeps beyond one machine, with real servers the tests start and stop (adapt/local_servers.py): a
PostgreSQL server (scram-sha-256 passwords on every connection) holding the studies and the
MLflow server's store, ``mlflow server --app-name basic-auth`` on it, and a Ray head with token
authentication (``ray start --head``) that the sweeps join through ``hydra/launcher=ray_cluster``.

A missing server program fails these tests (adapt.local_servers.ServerError), it never skips them.
"""

from __future__ import annotations

import json
import os
import re
import secrets
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import optuna
import pytest
from mlflow.tracking import MlflowClient
from optuna.trial import TrialState

from adapt.local_servers import LOOPBACK_RAY, Postgres, mlflow_server, ray_head, wait_for
from adapt.run.tracking import redact
from tests.test_sweep import (
    SLOWER,
    TINY,
    Sweep,
    by_role,
    check_tracking,
    params_of,
)

optuna.logging.set_verbosity(optuna.logging.ERROR)

RAY = ["hydra/launcher=ray_cluster", "hydra.sweeper.n_jobs=2"]


@dataclass
class Cluster:
    """The servers of one test session, and the credentials a sweep needs."""

    pg: Postgres
    role: str
    pg_password: str
    mlflow_uri: str
    mlflow_user: str
    mlflow_password: str
    mlflow_folder: Path
    ray_address: str
    ray_token: Path
    ray_folder: Path

    def database(self, name: str) -> str:
        """A new, empty database of the project's role; its URL (no password)."""
        self.pg.create_database(name, self.role)
        return self.pg.url(self.role, name)

    def with_password(self, url: str) -> str:
        return url.replace(f"{self.role}@", f"{self.role}:{self.pg_password}@", 1)

    @property
    def env(self) -> dict[str, str]:
        """What a sweep process reads its credentials and cluster from."""
        return {
            "PGPASSWORD": self.pg_password,
            "MLFLOW_TRACKING_URI": self.mlflow_uri,
            "MLFLOW_TRACKING_USERNAME": self.mlflow_user,
            "MLFLOW_TRACKING_PASSWORD": self.mlflow_password,
            "RAY_ADDRESS": self.ray_address,
            "RAY_AUTH_TOKEN_PATH": str(self.ray_token),
            **LOOPBACK_RAY,
        }

    @property
    def secrets(self) -> list[str]:
        return [self.pg_password, self.mlflow_password, self.ray_token.read_text().strip()]


def _secret(prefix: str) -> str:
    return f"{prefix}-{secrets.token_hex(12)}"


@pytest.fixture(scope="session")
def cluster():
    """PostgreSQL, MLflow (basic-auth, on PostgreSQL) and a Ray head, all on 127.0.0.1."""
    # not under pytest's tmp folder: as root the server runs as another OS user, which must
    # reach its folder (pytest's is private to root)
    root = Path(tempfile.mkdtemp(prefix="adapt-cluster-"))
    root.chmod(0o711)  # enterable, not listable, by the server's OS user
    stack: list = []
    try:
        pg = Postgres(root / "pg", superuser_password=_secret("su"))
        pg.start()
        stack.append(pg.stop)
        role, pg_password = "adapt", _secret("pg")
        pg.create_role(role, pg_password, ("mlflow",))

        mlflow_folder = root / "mlflow"
        mlflow_folder.mkdir()
        auth_ini = mlflow_folder / "basic_auth.ini"
        auth_ini.write_text(
            "[mlflow]\ndefault_permission = NO_PERMISSIONS\n"
            f"database_uri = sqlite:///{mlflow_folder / 'auth.db'}\n"
            "admin_username = admin\n"
            "authorization_function = mlflow.server.auth:authenticate_request_basic_auth\n"
        )
        admin_password = _secret("admin")
        uri, server = mlflow_server(
            mlflow_folder,
            pg.url(role, "mlflow"),
            {
                "PGPASSWORD": pg_password,
                "MLFLOW_AUTH_CONFIG_PATH": str(auth_ini),
                "MLFLOW_AUTH_ADMIN_PASSWORD": admin_password,
                "MLFLOW_FLASK_SERVER_SECRET_KEY": secrets.token_hex(16),
            },
            basic_auth=True,
        )
        stack.append(server.stop)
        user, password = "sweeper", _secret("ml")
        with pytest.MonkeyPatch.context() as patch:
            patch.setenv("MLFLOW_TRACKING_USERNAME", "admin")
            patch.setenv("MLFLOW_TRACKING_PASSWORD", admin_password)
            from mlflow.server.auth.client import AuthServiceClient

            AuthServiceClient(uri).create_user(user, password)

        ray_folder = Path(tempfile.mkdtemp(prefix="ray-", dir=root))  # short: socket paths
        token = root / "ray_token"
        token.write_text(secrets.token_hex(32))
        token.chmod(0o600)
        # a worker node's environment: its MLflow credentials (never passed through Ray)
        address, head = ray_head(
            ray_folder,
            {
                "RAY_AUTH_TOKEN_PATH": str(token),
                "MLFLOW_TRACKING_USERNAME": user,
                "MLFLOW_TRACKING_PASSWORD": password,
                # its patience with the store: here two sweeps, their Ray workers, PostgreSQL
                # and MLflow 3.18's basic-auth server share 2 cores; at a load of 6-8 the
                # server's answers stalled past the 15-s default and every trial of a sweep
                # ended FAIL (StoreUnreachable) before the kill test could kill it
                "ADAPT_TRACKING_DRAIN_SECONDS": "120",
            },
        )
        stack.append(lambda: head.stop(timeout=60, group=False))
        yield Cluster(
            pg, role, pg_password, uri, user, password, mlflow_folder, address, token, ray_folder
        )
    finally:
        for stop in reversed(stack):
            stop()
        shutil.rmtree(root, ignore_errors=True)


class ClusterSweep(Sweep):
    """A sweep on the cluster's PostgreSQL study store and MLflow server."""

    def __init__(self, folder: Path, cluster: Cluster, database: str) -> None:
        super().__init__(folder, cluster.mlflow_uri)
        self.cluster = cluster
        self.storage = cluster.database(database)
        self.env.update(cluster.env)
        self.env["ADAPT_SWEEP_STORAGE"] = self.storage

    def study(self, env: str = "deepsea-n3") -> optuna.Study:
        # one storage (one connection pool) for all the polling: a new one per call would
        # exhaust the server's connection slots
        if getattr(self, "_rdb", None) is None:
            self._rdb = optuna.storages.RDBStorage(self.cluster.with_password(self.storage))
        name = f"{self.experiment}/adapt-consistent/{env}"
        return optuna.load_study(study_name=name, storage=self._rdb)

    def runs(self) -> list:
        with pytest.MonkeyPatch.context() as patch:
            patch.setenv("MLFLOW_TRACKING_USERNAME", self.cluster.mlflow_user)
            patch.setenv("MLFLOW_TRACKING_PASSWORD", self.cluster.mlflow_password)
            return super().runs()


def log_tail(folder: Path, *names: str) -> str:
    return "\n".join(f"--- {n}\n" + (folder / n).read_text(errors="replace")[-3000:] for n in names)


def check_ray_workers(sweep: ClusterSweep, sweep_pids: set[int], reused: bool) -> None:
    """Trials ran in Ray's workers (not in a sweep process), single-threaded, and (``reused``)
    a worker ran several trials. Ray keeps idle workers up to the node's CPUs only: with more
    sweep processes than that (each a Ray job with workers of its own) it ends idle ones."""
    trial_runs = [r for r in by_role(sweep.runs(), "trial") if r.info.status == "FINISHED"]
    workers = Counter(int(r.data.tags["worker_pid"]) for r in trial_runs)
    assert not set(workers) & sweep_pids
    assert {r.data.tags["torch_threads"] for r in trial_runs} == {"1"}
    if reused:
        assert max(workers.values()) >= 2, f"no worker ran two trials: {workers}"


# --------------------------------------------------------------------------- issue 13


def test_schema_and_study_creation_on_an_empty_database_do_not_race(cluster) -> None:
    """Four processes create the schema and one study at the same moment on an empty
    PostgreSQL database: Optuna alone fails with UniqueViolation (``CREATE TYPE
    studydirection``, Optuna issue 1092); under adapt.sweeps.studies.schema_lock all succeed."""
    url = cluster.database("race")
    start = time.time() + 8  # after every interpreter has imported optuna
    code = (
        "import sys, time, optuna\n"
        "from adapt.sweeps.studies import schema_lock\n"
        "from hydra_plugins.adapt_sweeper._study import open_storage\n"
        "url, start = sys.argv[1], float(sys.argv[2])\n"
        "time.sleep(max(0.0, start - time.time()))\n"
        "with schema_lock(url):\n"
        "    storage = open_storage(url)\n"
        "    optuna.create_study(study_name='s', storage=storage, load_if_exists=True)\n"
    )
    env = {**os.environ, "PGPASSWORD": cluster.pg_password}
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", code, url, str(start)],
            env=env,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(4)
    ]
    errors = [p.communicate(timeout=120)[1] for p in procs]
    assert [p.returncode for p in procs] == [0] * 4, "\n".join(errors)
    storage = cluster.with_password(url)
    assert [s.study_name for s in optuna.get_all_study_summaries(storage)] == ["s"]


@pytest.mark.slow
def test_two_ray_sweeps_started_together_on_an_empty_postgresql_study(cluster, tmp_path) -> None:
    sweep = ClusterSweep(tmp_path, cluster, "two_sweeps")
    procs = [sweep.start(*TINY, *RAY, n_trials=6, log=f"sweep{i}.log") for i in range(2)]
    for proc in procs:
        assert proc.wait(timeout=600) == 0, log_tail(tmp_path, "sweep0.log", "sweep1.log")
    study = sweep.study()
    complete = study.get_trials(states=(TrialState.COMPLETE,))
    assert len(complete) == 6
    assert len(set(params_of(complete))) == 6
    others = [t for t in study.trials if t.state != TrialState.COMPLETE]
    assert all("skipped" in t.user_attrs and not t.params for t in others)
    owners = Counter(t.user_attrs["adapt:owner"]["pid"] for t in complete)
    assert set(owners) == {p.pid for p in procs}  # both sweep processes ran trials
    check_tracking(sweep, study, seeds=1)  # one parent run, every run in the one server
    check_ray_workers(sweep, {p.pid for p in procs}, reused=False)


@pytest.mark.slow
def test_kill_9_of_one_of_two_ray_sweeps_mid_batch_loses_nothing(cluster, tmp_path) -> None:
    sweep = ClusterSweep(tmp_path, cluster, "kill_one")
    name = "deepsea-n4"
    victim = sweep.start(*SLOWER, *RAY, n_trials=6, log="victim.log")
    survivor = sweep.start(*SLOWER, *RAY, n_trials=6, log="survivor.log")

    def killable() -> bool:
        assert victim.poll() is None, log_tail(tmp_path, "victim.log")
        try:
            trials = sweep.study(name).trials
        except KeyError:
            return False  # the study is not created yet
        done = sum(t.state == TrialState.COMPLETE for t in trials)
        running = {
            int(r.data.tags["optuna.trial"])
            for r in by_role(sweep.runs(), "trial")
            if r.info.status == "RUNNING"
        }
        mine = [
            t.number
            for t in trials
            if t.state == TrialState.RUNNING
            and t.user_attrs.get("adapt:owner", {}).get("pid") == victim.pid
        ]
        return done >= 1 and bool(running & set(mine))

    wait_for(killable, 900, "a COMPLETE trial and a running trial of the victim")
    os.killpg(victim.pid, signal.SIGKILL)
    victim.wait(timeout=30)
    killed = [
        t.number
        for t in sweep.study(name).trials
        if t.state == TrialState.RUNNING and t.user_attrs["adapt:owner"]["pid"] == victim.pid
    ]
    assert killed
    assert survivor.wait(timeout=600) == 0, log_tail(tmp_path, "survivor.log")
    if len(sweep.study(name).get_trials(states=(TrialState.COMPLETE,))) < 6:
        again = sweep.run(*SLOWER, *RAY, n_trials=6, timeout=600)
        assert again.returncode == 0, again.stderr[-3000:]
    study = sweep.study(name)
    complete = study.get_trials(states=(TrialState.COMPLETE,))
    assert len(complete) == 6 and len(set(params_of(complete))) == 6
    assert not study.get_trials(states=(TrialState.RUNNING,))
    for number in killed:
        trial = study.trials[number]
        if trial.state == TrialState.FAIL:
            assert "is gone" in trial.user_attrs["fail_reason"]
        else:  # it had finished in its Ray worker; the kill only stopped the report
            assert trial.state == TrialState.COMPLETE and "recovered" in trial.user_attrs
    assert {r.info.status for r in sweep.runs()} <= {"FINISHED", "KILLED"}
    check_tracking(sweep, study, seeds=1)  # every finished trial is COMPLETE: nothing lost


# --------------------------------------------------------------------------- issue 16


def _without(env: dict[str, str], *keys: str) -> dict[str, str]:
    return {k: v for k, v in env.items() if k not in keys}


CREDENTIAL_CASES = {
    "no-pg-password": (lambda c, e: _without(e, "PGPASSWORD"), "no password supplied"),
    "wrong-pg-password": (
        lambda c, e: {**e, "PGPASSWORD": "wrong-" + c.pg_password},
        'password authentication failed for user "adapt"',
    ),
    "no-mlflow-credentials": (
        lambda c, e: _without(e, "MLFLOW_TRACKING_USERNAME", "MLFLOW_TRACKING_PASSWORD"),
        "401",
    ),
    "wrong-mlflow-password": (
        lambda c, e: {**e, "MLFLOW_TRACKING_PASSWORD": "wrong-" + c.mlflow_password},
        "401",
    ),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CREDENTIAL_CASES))
def test_missing_or_wrong_credentials_fail_in_one_line(case, cluster, tmp_path) -> None:
    sweep = ClusterSweep(tmp_path, cluster, f"creds_{case.replace('-', '_')}")
    change, reason = CREDENTIAL_CASES[case]
    sweep.env = {k: v for k, v in change(cluster, sweep.env).items() if k != "PGPASSFILE"}
    sweep.env["PGPASSFILE"] = str(tmp_path / "no.pgpass")  # not the user's ~/.pgpass
    proc = sweep.run(*TINY, n_trials=1, timeout=300)
    assert proc.returncode == 2
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr[-3000:]
    assert reason in lines[0]
    printed = proc.stdout + proc.stderr
    assert "Traceback" not in printed
    for secret in [*cluster.secrets, "wrong-" + cluster.pg_password]:
        assert secret not in printed
    with pytest.raises(KeyError):
        sweep.study()  # nothing was created


def files_holding(root: Path, secret: str) -> list[str]:
    """Every file under ``root`` whose bytes contain ``secret``."""
    return [
        str(p)
        for p in root.rglob("*")
        if p.is_file() and not p.is_symlink() and secret.encode() in p.read_bytes()
    ]


@pytest.mark.slow
def test_a_password_on_the_command_line_is_written_nowhere(cluster, tmp_path) -> None:
    sweep = ClusterSweep(tmp_path, cluster, "leak")
    secret_url = cluster.with_password(sweep.storage)
    sweep.env = _without(sweep.env, "PGPASSWORD", "ADAPT_SWEEP_STORAGE")
    sweep.env["PGPASSFILE"] = str(tmp_path / "no.pgpass")
    proc = sweep.run(*TINY, *RAY, f"hydra.sweeper.storage={secret_url}", n_trials=4, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    study = sweep.study()
    assert len(study.get_trials(states=(TrialState.COMPLETE,))) == 4
    check_ray_workers(sweep, set(), reused=True)  # one sweep, two batches, two workers
    (parent,) = by_role(sweep.runs(), "parent")
    assert parent.data.tags["optuna.storage"] == redact(secret_url) != secret_url
    password = cluster.pg_password
    probe = tmp_path / "probe.txt"  # the search finds the password where it is
    probe.write_text(secret_url)
    assert files_holding(tmp_path, password) == [str(probe)]
    probe.unlink()
    hydra_files = list((tmp_path / "multirun").rglob(".hydra/*.yaml"))
    assert hydra_files  # the Hydra output folder is searched below
    assert password not in proc.stdout + proc.stderr
    assert files_holding(tmp_path, password) == []  # Hydra's output, logs, contour, sweep.log
    assert files_holding(cluster.mlflow_folder, password) == []  # artifacts, server log
    assert password not in cluster.pg.dump("mlflow")  # the MLflow store: every param and tag
    assert password not in cluster.pg.dump("leak")  # the study: its attrs and trials
    assert files_holding(cluster.ray_folder, password) == []  # Ray's logs and spilled objects


def test_redact_masks_the_password_of_every_url_in_a_text() -> None:
    text = "a=postgresql+psycopg2://adapt:s3cr%40t@db:5432/optuna b=http://u:p@h/x c=http://h:80/"
    assert redact(text) == (
        "a=postgresql+psycopg2://adapt:***@db:5432/optuna b=http://u:***@h/x c=http://h:80/"
    )
    assert redact("postgresql://adapt@db/optuna") == "postgresql://adapt@db/optuna"


def test_the_sweep_masks_its_hydra_config_before_composing_any_job() -> None:
    from hydra_plugins.adapt_sweeper._loop import mask_secrets
    from tests.test_sweep import composed

    url = "postgresql://adapt:pw-123@db/optuna"
    cfg = composed("experiment=fig4_15", f"hydra.sweeper.storage={url}")
    assert cfg.hydra.sweeper.storage == url
    mask_secrets(cfg)
    assert cfg.hydra.sweeper.storage == "postgresql://adapt:***@db/optuna"
    assert "pw-123" not in str(list(cfg.hydra.overrides.hydra))
    again = composed("experiment=fig4_15", *cfg.hydra.overrides.hydra)  # what jobs compose
    assert again.hydra.sweeper.storage == "postgresql://adapt:***@db/optuna"


# --------------------------------------------------------------------------- issue 35


@pytest.fixture(scope="module")
def password_postgres():
    """A PostgreSQL server alone (scram-sha-256 on every connection) and a role with a
    password: (server, role, password)."""
    root = Path(tempfile.mkdtemp(prefix="adapt-pg-"))
    root.chmod(0o711)  # as in :func:`cluster`: the server's OS user enters it
    pg = Postgres(root / "pg", superuser_password=_secret("su"))
    try:
        pg.start()
        role, password = "adapt", _secret("pg")
        pg.create_role(role, password, ())
        yield pg, role, password
    finally:
        pg.stop()
        shutil.rmtree(root, ignore_errors=True)


@pytest.mark.slow
def test_a_password_storage_sweep_draws_its_contour_and_writes_the_password_nowhere(
    password_postgres, tmp_path
) -> None:
    """The sweep connects with the URL it was given (its trials and its contour); what it writes
    (Hydra's saved configs, logs, MLflow tags, params and artifacts, the study) holds it masked.
    The MLflow store is SQLite in the sweep's folder, so its bytes are searched as files."""
    pg, role, password = password_postgres
    pg.create_database("contour", role)
    url = pg.url(role, "contour").replace(f"{role}@", f"{role}:{password}@", 1)
    sweep = Sweep(tmp_path, f"sqlite:///{tmp_path / 'mlflow.db'}")
    sweep.env = _without(sweep.env, "PGPASSWORD", "ADAPT_SWEEP_STORAGE")
    sweep.env.update({"PGPASSFILE": str(tmp_path / "no.pgpass"), "ADAPT_HOME": str(tmp_path)})
    proc = sweep.run(*TINY, f"hydra.sweeper.storage={url}", n_trials=3)
    printed = proc.stdout + proc.stderr
    assert proc.returncode == 0, printed[-3000:]
    assert "contour plot failed" not in printed
    name = f"{sweep.experiment}/adapt-consistent/deepsea-n3"
    study = optuna.load_study(study_name=name, storage=url)
    assert len(study.get_trials(states=(TrialState.COMPLETE,))) == 3
    stem = f"{sweep.experiment}__adapt-consistent__deepsea-n3"
    png, html = tmp_path / "multirun" / f"{stem}.png", tmp_path / "multirun" / f"{stem}.html"
    assert png.stat().st_size > 10_000 and html.is_file()
    (parent,) = by_role(sweep.runs(), "parent")
    client = MlflowClient(sweep.tracking_uri)
    assert {a.path for a in client.list_artifacts(parent.info.run_id)} == {png.name, html.name}
    assert parent.data.tags["optuna.storage"] == redact(url) != url
    assert password not in printed
    probe = tmp_path / "probe.txt"  # the search finds the password where it is
    probe.write_text(url)
    assert files_holding(tmp_path, password) == [str(probe)]
    probe.unlink()
    assert list((tmp_path / "multirun").rglob(".hydra/*.yaml"))  # searched, with the logs
    assert list((tmp_path / "mlartifacts").rglob("*.png"))  # the artifacts are searched
    assert files_holding(tmp_path, password) == []  # mlflow.db's bytes, artifacts, Hydra's output
    assert password not in pg.dump("contour")  # the study: its attrs and trials


@pytest.mark.slow
def test_hostile_role_database_password_and_study_names_are_data_on_postgresql(
    password_postgres,
) -> None:
    """PostgreSQL's quoting rules for our own SQL (a role, a database and a password holding
    quotes and backslashes), percent-encoding in the URL, and Optuna's bound parameters for a
    study name that is SQL."""
    from urllib.parse import quote

    from tests.test_hostile_names import HOSTILE

    pg, _, _ = password_postgres
    role, database, password = "r'o\"le\\", "d'b\"; DROP DATABASE postgres; --", "p'w\"\\"
    pg.create_role(role, password, (database,))
    url = pg.url(role, database).replace("@", f":{quote(password, safe='')}@", 1)
    storage = optuna.storages.RDBStorage(url)
    study = optuna.create_study(study_name=HOSTILE, storage=storage, direction="maximize")
    study.optimize(lambda t: t.suggest_float("x", 0, 1), n_trials=2)
    assert [s.study_name for s in optuna.get_all_study_summaries(storage)] == [HOSTILE]
    again = optuna.load_study(study_name=HOSTILE, storage=url)
    assert [t.state for t in again.trials] == [TrialState.COMPLETE] * 2
    assert "postgres" in pg.psql("SELECT datname FROM pg_database").split()


# --------------------------------------------------------------------------- issue 34: the pipeline


def _ray_pipeline(tmp_path: Path, cluster: Cluster, index: str) -> tuple[Path, dict[str, str]]:
    """A smoke project whose experiment stages run on the cluster: Ray, the MLflow server."""
    from tests.test_dvc import _smoke_project

    project, env = _smoke_project(tmp_path, index)
    return project, {**env, **cluster.env, "ADAPT_PIPELINE_LAUNCHER": "ray_cluster"}


def _mlflow_client(cluster: Cluster, monkeypatch: pytest.MonkeyPatch) -> MlflowClient:
    """A client of the cluster's MLflow server, as the sweeps' user."""
    monkeypatch.setenv("MLFLOW_TRACKING_USERNAME", cluster.mlflow_user)
    monkeypatch.setenv("MLFLOW_TRACKING_PASSWORD", cluster.mlflow_password)
    return MlflowClient(cluster.mlflow_uri)


def _ray_workers_running_a_job() -> list[int]:
    """The pids of the Ray workers running a Hydra job now (their title: ``ray::_run_job``)."""
    pids = []
    for proc in Path("/proc").iterdir():
        try:
            if proc.name.isdigit() and (proc / "cmdline").read_bytes().startswith(b"ray::_run_job"):
                pids.append(int(proc.name))
        except OSError:
            continue
    return pids


@pytest.mark.slow
def test_a_run_and_a_contour_stage_through_ray_give_the_local_tables(
    cluster, tmp_path, smoke_index
) -> None:
    """``python -m pipelines.cluster`` (ADAPT_PIPELINE_LAUNCHER=ray_cluster) writes the rows a
    local ``dvc repro`` writes, run ids aside, and leaves both stages up to date."""
    import pandas as pd

    from tests.test_dvc import DVC, _call, _smoke_project

    stages = ["run@fig4_03", "sweep@fig4_09"]
    local, local_env = _smoke_project(tmp_path / "local", smoke_index)
    _call([*DVC, "repro", *stages], local, local_env, timeout=1800)
    remote, env = _ray_pipeline(tmp_path / "ray", cluster, smoke_index)
    done = _call([sys.executable, "-m", "pipelines.cluster", *stages], remote, env, timeout=1800)
    assert "2 stages to run through hydra/launcher=ray_cluster" in done.stdout, done.stdout
    curves = [pd.read_csv(p / "results/fig4_03/curves.csv.gz") for p in (local, remote)]
    assert curves[0]["run_id"].nunique() == 12
    assert not set(curves[0]["run_id"]) & set(curves[1]["run_id"])  # another store's runs
    assert curves[0]["wall_seconds"].gt(0).all() and curves[1]["wall_seconds"].gt(0).all()
    pd.testing.assert_frame_equal(*(c.drop(columns=["run_id", "wall_seconds"]) for c in curves))
    trials = [pd.read_csv(p / "results/fig4_09/trials.csv") for p in (local, remote)]
    assert len(trials[0]) > 3 and trials[0]["wall_seconds"].gt(0).all()
    pd.testing.assert_frame_equal(*(t.drop(columns="wall_seconds") for t in trials))
    for project, environment in ((local, local_env), (remote, env)):
        status = _call([*DVC, "status", *stages], project, environment).stdout
        assert "up to date" in status, status
    logs = "".join(p.read_text() for p in remote.glob("multirun/pipeline/fig4_03/*/cmd*.log"))
    in_ray = re.findall(r"\(_run_job pid=\d+\)\S*\s+tracked\s+MLflow run (\w+)", logs)
    assert sorted(in_ray) == sorted(curves[1]["run_id"].unique())  # each run in a Ray worker


@pytest.mark.slow
def test_kill_9_of_a_ray_worker_mid_stage_then_a_rerun_runs_no_job_twice(
    cluster, tmp_path, smoke_index, monkeypatch
) -> None:
    """A worker killed mid-job: Ray re-runs its task, and the stage run again finds every job
    done: one FINISHED run per job, none twice (not even when the worker died after its run
    finished: the retried job finds that run and ends, pipelines.run's ADAPT_SKIP_FINISHED)."""
    project, env = _ray_pipeline(tmp_path, cluster, smoke_index)
    client = _mlflow_client(cluster, monkeypatch)
    command = [sys.executable, "-m", "pipelines.run", "fig4_37", "--no-export"]
    log = (tmp_path / "stage.log").open("w")
    stage = subprocess.Popen(command, cwd=project, env=env, stdout=log, stderr=subprocess.STDOUT)

    def runs(status: str) -> list:
        experiment = client.get_experiment_by_name("fig4_37")
        if experiment is None:
            return []
        query = f"attributes.status = '{status}'"
        return client.search_runs([experiment.experiment_id], query, max_results=1000)

    def victims() -> list[int]:
        """Ray workers whose job's MLflow run is RUNNING (its owner: the worker's pid)."""
        owners = {json.loads(r.data.tags["adapt.owner"])["pid"] for r in runs("RUNNING")}
        return sorted(owners & set(_ray_workers_running_a_job()))

    def killable() -> bool:
        assert stage.poll() is None, (tmp_path / "stage.log").read_text()[-3000:]
        return bool(runs("FINISHED")) and bool(victims())

    wait_for(killable, 900, "a finished run and a Ray worker running the next")
    os.kill(victims()[0], signal.SIGKILL)
    assert stage.wait(timeout=1200) == 0, (tmp_path / "stage.log").read_text()[-3000:]
    from tests.test_dvc import _call

    again = _call([sys.executable, "-m", "pipelines.run", "fig4_37"], project, env, timeout=600)
    jobs = int(again.stdout.split(" runs, ")[0].rsplit(" ", 1)[1])
    assert f"{jobs} runs, {jobs} done" in again.stdout and "round" not in again.stdout
    finished = runs("FINISHED")
    keys = Counter(r.data.tags.get("pipeline.job") for r in finished)
    assert len(finished) == jobs and len(keys) == jobs and None not in keys  # each job once
    # Ray retried the killed worker's task: its run, if it had one, ended KILLED and the job ran
    # anew, or (killed after its run finished) the retry found that run and ended at once
    logs = "".join(p.read_text() for p in project.glob("multirun/pipeline/fig4_37/*/cmd*.log"))
    assert "A worker died or was killed while executing a task" in logs
    assert all("is gone" in r.data.tags["error"] for r in runs("KILLED"))
    assert not runs("RUNNING") and not runs("FAILED")
