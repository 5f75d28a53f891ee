"""The one module that talks to MLflow.

Every run of every job lands in one store: ``MLFLOW_TRACKING_URI`` if set, otherwise
``sqlite:///<home>/mlflow.db`` (:func:`home`: ``$ADAPT_HOME``, else the checkout holding the
package, else the current folder); a SQLite store keeps its artifacts beside it, in
``mlartifacts/`` of the store's folder.
Metrics are buffered and written with ``log_batch``; the buffer is flushed at the end of
every run, however it ends, so an interrupted run keeps everything it measured. Every run also
keeps the series it logged as one artifact, ``metrics.csv`` (:data:`SERIES_ARTIFACT`), so that
the pipeline's exports read a run's curves in one file instead of one query per metric.
"""

from __future__ import annotations

import functools
import hashlib
import json
import logging
import os
import re
import subprocess
import tempfile
import threading
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from mlflow.entities import Metric, Param, RunStatus, RunTag
from mlflow.exceptions import MlflowException
from mlflow.tracking import MlflowClient

from adapt.run.spool import OPS, Spool, batches, counts, end_op, metric_op, tags_op

HOME_ENV = "ADAPT_HOME"
_URL_PASSWORD = re.compile(r"(?P<head>[A-Za-z][\w+.-]*://[^\s:/@'\"]*:)[^\s@/'\"]+(?=@)")
MASK = "***"


def _checkout() -> Path | None:
    """The source checkout holding the package (editable install), or None (installed)."""
    root = Path(__file__).resolve().parents[2]
    return root if (root / "pyproject.toml").is_file() and (root / "dvc.yaml").is_file() else None


#: the checkout, or (installed package) the folder the process started in
PROJECT_ROOT = _checkout() or Path.cwd()
MAX_PARAMS_PER_BATCH = 100
MAX_METRICS_PER_BATCH = 1000
#: every metric a run logged, one row per (key, step): the last value logged at a step
SERIES_ARTIFACT = "metrics.csv"


def redact(text: str) -> str:
    """``text`` with the password of every URL in it masked (``postgresql://user:***@host/db``):
    what logs, errors, MLflow tags and Hydra's saved configs show of a storage URL."""
    return _URL_PASSWORD.sub(lambda m: m.group("head") + MASK, str(text))


def home() -> Path:
    """Folder of the default stores (``mlflow.db``, ``mlartifacts/``, ``optuna.db``):
    ``$ADAPT_HOME``, else the checkout (editable install), else the current folder (installed)."""
    if os.environ.get(HOME_ENV):
        return Path(os.environ[HOME_ENV]).expanduser().resolve()
    return _checkout() or Path.cwd().resolve()


def tracking_uri() -> str:
    return os.environ.get("MLFLOW_TRACKING_URI") or f"sqlite:///{home() / 'mlflow.db'}"


@contextmanager
def sqlite_lock(url: str) -> Iterator[None]:
    """Serialise first use of a SQLite store (MLflow's or Optuna's) by processes started
    together: both create their schema on first use, and two creators race (alembic's
    "Online migration expected to match one row" error)."""
    if not url.startswith("sqlite:///"):
        yield
        return
    from filelock import FileLock

    digest = hashlib.sha1(url.encode()).hexdigest()[:16]
    with FileLock(str(Path(tempfile.gettempdir()) / f"adapt-{digest}.lock"), timeout=300):
        yield


def client() -> MlflowClient:
    """The client of the current store (``tracking_uri()``), one per store and process."""
    return _client_for(tracking_uri())


@functools.cache
def _client_for(uri: str) -> MlflowClient:
    """Built once, under :func:`sqlite_lock`: building the first client creates a new store's
    schema, which processes started together would race to do. A store of an older MLflow is
    refused first (:func:`check_schema`): building the client would migrate it. The check is
    under the lock too: a store another process is creating passes through its migrations'
    revisions, each an older MLflow's to a reader that does not wait for it."""
    with sqlite_lock(uri):
        check_schema(uri)
        return MlflowClient(tracking_uri=uri)


#: The experiment kind (tag ``mlflow.experimentKind``) of the model-training view (runs, metrics,
#: charts), not the GenAI one (traces, evaluations). The MLflow 3.16 UI reads the tag only with
#: its workflow switch off; with the switch (on in 3.16.1) the view follows the *workflow type*
#: instead: the page's ``workflowType`` query, else the browser's choice in the sidebar (local
#: storage ``mlflow.workflowType``, ``genai`` in a fresh browser). Our pages carry
#: :data:`WORKFLOW_QUERY`.
EXPERIMENT_KIND = "custom_model_development"
#: the MLflow UI's query choosing its machine-learning workflow (the training runs)
WORKFLOW_QUERY = "workflowType=machine_learning"
#: What a reviewer compares: the runs table's columns of the saved views (:data:`VIEWS`).
REVIEW_COLUMNS = (
    "metrics.`eval/return`",
    "metrics.`eval/exact_return`",
    "metrics.`eval/optimal_return`",
    "metrics.`objective`",
    "tags.`label`",
    "tags.`seed`",
    "tags.`sweep.role`",
)
#: a sweep's swept parameters (the contour's axes), the trials view's extra columns
TRIAL_COLUMNS = ("params.`algorithm.batch_size`", "params.`algorithm.epochs`")
#: The experiment's saved runs views (MLflow >= 3.15: experiment tag
#: ``mlflow.sharedViewState.<id>``, opened by the page's ``viewStateShareKey=<id>`` query and
#: listed in the runs page's "Views" menu), id → (name, state): the runs page's state, the
#: UI's defaults for the rest. Every run shown in the charts (not the first 10); the trials
#: view lists a sweep's trial runs flat (the table nests them under the sweep's parent run),
#: best objective first.
VIEWS = {
    "adapt-runs": (
        "ADAPT runs",
        {"selectedColumns": list(REVIEW_COLUMNS), "runsHiddenMode": "SHOW_ALL"},
    ),
    "adapt-trials": (
        "ADAPT sweep trials",
        {
            "selectedColumns": [*REVIEW_COLUMNS, *TRIAL_COLUMNS],
            "runsHiddenMode": "SHOW_ALL",
            "searchFilter": "tags.`sweep.role` = 'trial'",
            "orderByKey": "metrics.`objective`",
            "orderByAsc": False,
        },
    ),
}
SAVED_VIEW_PREFIX = "mlflow.sharedViewState."


def _saved_view(name: str, state: Mapping[str, Any], created_ms: int) -> str:
    """A saved view's tag value: the UI's envelope (``name``, ``createdAt``, ``updatedAt``,
    ``state``: the runs page's state as JSON text)."""
    import json

    envelope = {"name": name, "createdAt": created_ms, "updatedAt": created_ms}
    return json.dumps({**envelope, "state": json.dumps(dict(state))})


def experiment_tags() -> dict[str, str]:
    """The tags every experiment gets (:func:`ensure_experiment`): its kind, its saved views
    (:data:`VIEWS`) and a description of both."""
    now = int(time.time() * 1000)
    shown = ", ".join(c.split("`")[1] for c in REVIEW_COLUMNS)
    return {
        "mlflow.experimentKind": EXPERIMENT_KIND,
        **{SAVED_VIEW_PREFIX + i: _saved_view(n, state, now) for i, (n, state) in VIEWS.items()},
        "mlflow.note.content": (
            "ADAPT runs (README, Tracking). Saved views (**Views** menu): *ADAPT runs* shows "
            f"{shown}; *ADAPT sweep trials* lists a sweep's trials, best objective first "
            "(a trial's objective and eval/* are its seeds' mean final values; eval/optimal_return "
            "is the optimum). Choose *Model training* in the sidebar to open experiments on "
            "their training runs."
        ),
    }


def experiment_page(experiment_id: str, view: str = "adapt-runs") -> str:
    """The MLflow UI's path of an experiment's training runs in saved view ``view``
    (:data:`VIEWS`)."""
    return f"#/experiments/{experiment_id}/runs?{WORKFLOW_QUERY}&viewStateShareKey={view}"


#: where ``mlflow ui`` serves by default
UI_ADDRESS = "http://127.0.0.1:5000"


def run_page(run_id: str) -> tuple[str, dict[str, float]]:
    """The MLflow UI's path of run ``run_id`` (``#/experiments/<id>/runs/<run_id>?<workflow>``,
    :data:`WORKFLOW_QUERY`) and the run's metrics (their latest values)."""
    run = client().get_run(run_id)
    page = f"#/experiments/{run.info.experiment_id}/runs/{run_id}?{WORKFLOW_QUERY}"
    return page, dict(run.data.metrics)


def run_metrics(run_id: str) -> dict[str, float]:
    """The latest value of each metric of run ``run_id``."""
    return dict(client().get_run(run_id).data.metrics)


def ui_command(page: str, uri: str | None = None) -> str:
    """The one command that shows ``page`` (:func:`run_page`) of store ``uri`` (default: this
    process's) in the MLflow UI, passwords masked (:func:`redact`): a tracking server is its own
    UI; any other store is served by ``mlflow ui``."""
    import shlex

    uri = uri or tracking_uri()
    if uri.startswith(("http://", "https://")):
        return f"open {redact(uri).rstrip('/')}/{page}"
    store = shlex.quote(redact(uri))
    return f"{program('mlflow')} ui --backend-store-uri {store}  # then open {UI_ADDRESS}/{page}"


def program(name: str) -> str:
    """``name`` (``mlflow``, ``optuna``) where it is this interpreter's (an active virtualenv),
    else the path of this interpreter's (``.venv/bin/mlflow`` after ``make run``, the venv not
    activated)."""
    import shutil
    import sys

    own = Path(sys.executable).with_name(name)
    found = shutil.which(name)
    if not own.is_file() or (found and Path(found).resolve() == own.resolve()):
        return name
    try:
        return str(own.relative_to(Path.cwd()))
    except ValueError:
        return str(own)


class TrackingError(RuntimeError):
    """The MLflow store cannot be reached or refuses the credentials (one line)."""


#: MLflow's client settings, unless set: short timeouts and few retries, so that a dead server
#: costs seconds, not MLflow's default of 7 retries (≈ 4 min) a call; a run's delivery thread
#: retries on its own (:class:`TrackedRun`)
CLIENT_DEFAULTS = {
    "MLFLOW_HTTP_REQUEST_MAX_RETRIES": "2",
    "MLFLOW_HTTP_REQUEST_BACKOFF_FACTOR": "1",
    "MLFLOW_HTTP_REQUEST_TIMEOUT": "15",
}
for _key, _value in CLIENT_DEFAULTS.items():
    os.environ.setdefault(_key, _value)


def _no_traceback(record: logging.LogRecord) -> bool:
    return record.exc_info is None


#: MLflow's SQL store logs every database error with its traceback, a run retrying a full or
#: locked store once a second; the run reports the fault itself, in one line
logging.getLogger("mlflow.store.db.utils").addFilter(_no_traceback)
#: seconds the start-up check waits for a tracking server
CHECK_SECONDS = 5.0
_SQLITE_HEADER = b"SQLite format 3\x00"
_ERRNO = re.compile(r"\[Errno -?\d+\] ([^'\"):]+)")


def store_fault(error: BaseException) -> str:
    """What went wrong with the store, in a few words: the OS's or SQLite's own message
    (``Connection refused``, ``No space left on device``, ``attempt to write a readonly
    database``), else the error's first line."""
    text = " ".join(str(error).split())
    for pattern in (
        _ERRNO,
        re.compile(r"(database disk image is malformed|file is not a database)"),
        re.compile(r"(database or disk is full|attempt to write a readonly database)"),
        re.compile(r"(unable to open database file)"),
        re.compile(r"(Read timed out|timed out)"),
    ):
        found = pattern.search(text)
        if found:
            return found.group(1).strip().rstrip(".")
    first = next((line.strip() for line in str(error).splitlines() if line.strip()), "")
    return (first or type(error).__name__)[:300]


def store_advice(cause: str, folder: Path | None = None) -> str:
    """What to do about ``cause`` (:func:`store_fault`) of the current store."""
    where = f" {folder}" if folder else ""
    lowered = cause.lower()
    if "space" in lowered or "full" in lowered:
        return f"free space on{where or ' its disk'}, then run again"
    if "readonly" in lowered or "read-only" in lowered or "permission" in lowered:
        return (
            f"make{where or ' it'} writable, or point {HOME_ENV} (or MLFLOW_TRACKING_URI) "
            "at a writable folder"
        )
    if "malformed" in lowered or "not a database" in lowered or "corrupt" in lowered:
        return "restore it from a backup, or move it aside and a new store starts in its place"
    return "start the tracking server, or set MLFLOW_TRACKING_URI to one that answers"


def store_error(error: BaseException) -> str:
    """One line for a fault of the current store: ``<store>: <cause> — <what to do>``."""
    if isinstance(error, TrackingError):
        return str(error)
    uri = tracking_uri()
    cause = store_fault(error)
    return f"{redact(uri)}: {cause} — {store_advice(cause, _fault_folder(error))}"


def _fault_folder(error: BaseException) -> Path | None:
    """The folder a store fault is about: of those the run writes (the file the error names,
    the SQLite store's, :func:`home`'s spools), the one with the least free space."""
    import shutil

    uri = tracking_uri()
    places = [home()]
    if getattr(error, "filename", None):
        places.insert(0, Path(str(error.filename)).parent)
    if uri.startswith("sqlite:///"):
        places.insert(0, Path(uri.removeprefix("sqlite:///")).parent)
    found = [p for p in places if p.is_dir()]
    return min(found, key=lambda p: shutil.disk_usage(p).free) if found else None


def check_store(uri: str | None = None) -> None:
    """Refuse, in one line (:class:`TrackingError`), a store that is not reachable, writable
    and sane, within seconds and without MLflow's retries: a tracking server must answer
    ``/health`` within :data:`CHECK_SECONDS`; a SQLite store's folder and file must be writable
    and the file a whole SQLite database (its header, and as many pages as the header says).
    Checked once per store and process."""
    _check_store(uri or tracking_uri())


@functools.cache
def _check_store(uri: str) -> None:
    if uri.startswith(("http://", "https://")):
        _check_server(uri)
    elif uri.startswith("sqlite:///"):
        _check_sqlite(uri, Path(uri.removeprefix("sqlite:///")))


def _check_server(uri: str) -> None:
    import requests

    try:
        answer = requests.get(f"{uri.rstrip('/')}/health", timeout=CHECK_SECONDS)
    except requests.RequestException as error:
        cause = store_fault(error)
        raise TrackingError(
            f"{redact(uri)}: unreachable ({cause}) — {store_advice(cause)}"
        ) from None
    if answer.status_code >= 500:
        raise TrackingError(
            f"{redact(uri)}: answers HTTP {answer.status_code} — see the server's log, or set "
            "MLFLOW_TRACKING_URI to a store that works"
        )


def _check_sqlite(uri: str, path: Path) -> None:
    folder = path.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        cause = store_fault(error)
        raise TrackingError(f"{uri}: {cause} — {store_advice(cause, folder)}") from None
    for place in (folder, path) if path.exists() else (folder,):
        if not os.access(place, os.W_OK):
            cause = "read-only" if place == folder else "attempt to write a readonly database"
            raise TrackingError(
                f"{uri}: {place} is {'not writable' if place == folder else 'read-only'} "
                f"({cause}) — {store_advice(cause, place)}"
            )
    if not path.is_file() or path.stat().st_size == 0:
        return  # a new store: MLflow creates it
    problem = _sqlite_problem(path)
    if problem:
        advice = store_advice("corrupt")
        raise TrackingError(f"{uri}: corrupt ({problem}) — {advice}")


def _sqlite_problem(path: Path) -> str:
    """Why ``path`` is not a whole SQLite database ("" if it looks whole): its header, the
    page count the header declares against the file's size, the schema readable."""
    import sqlite3

    size = path.stat().st_size
    with path.open("rb") as handle:
        header = handle.read(100)
    if not header.startswith(_SQLITE_HEADER) or len(header) < 100:
        return "file is not a database"
    page_size = int.from_bytes(header[16:18], "big")
    page_size = 65536 if page_size == 1 else page_size
    pages = int.from_bytes(header[28:32], "big")
    valid = header[24:28] == header[92:96]  # the header's page count is current
    wal = path.with_name(path.name + "-wal").exists()
    if valid and not wal and pages and size < pages * page_size:
        return f"database disk image is malformed: {size:,} of its {pages * page_size:,} bytes"
    try:
        with sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=CHECK_SECONDS) as db:
            db.execute("SELECT count(*) FROM sqlite_master").fetchone()
    except sqlite3.DatabaseError as error:
        return str(error)
    return ""


#: the SQL databases MLflow's tracking store runs on (``SqlAlchemyStore``)
SQL_BACKENDS = ("sqlite", "postgresql", "mysql", "mssql")


def check_schema(uri: str | None = None) -> None:
    """Refuse, in one line (:class:`TrackingError`), a SQL store whose schema another MLflow
    wrote: an older one's names the command that upgrades it in place (``mlflow db upgrade``).
    Never migrated here: the store may be shared with clients of the older MLflow. A new store
    (no file, no tables yet) passes: MLflow creates it. Checked once per store and process.

    MLflow has no public check: its own (``_verify_schema``) is private, and its SQL store
    migrates a store on its own when a release adds tables (3.16 → 3.18 does). So the store's
    revision (alembic's ``MigrationContext``) is compared with the head of the migrations MLflow
    ships (alembic's ``ScriptDirectory``), those that ``mlflow db upgrade`` runs."""
    _check_schema(uri or tracking_uri())


@functools.cache
def _check_schema(uri: str) -> None:
    import shlex

    import mlflow
    import sqlalchemy
    from alembic.migration import MigrationContext
    from alembic.script import ScriptDirectory
    from alembic.util import CommandError
    from sqlalchemy.pool import NullPool

    try:
        url = sqlalchemy.engine.make_url(uri)
    except sqlalchemy.exc.ArgumentError:
        return  # not a database: a tracking server or a folder
    if url.get_backend_name() not in SQL_BACKENDS:
        return
    if url.get_backend_name() == "sqlite":
        path = Path(url.database or "")
        if not url.database or not path.is_file() or path.stat().st_size == 0:
            return
    engine = sqlalchemy.create_engine(uri, poolclass=NullPool)
    try:
        with engine.connect() as connection:
            revision = MigrationContext.configure(connection).get_current_revision()
    except sqlalchemy.exc.SQLAlchemyError as error:  # unreachable, refused credentials
        cause = store_fault(getattr(error, "orig", None) or error)
        raise TrackingError(f"{redact(uri)}: {redact(cause)} — {store_advice(cause)}") from None
    finally:
        engine.dispose()
    if revision is None:
        return  # no schema yet
    scripts = ScriptDirectory(str(Path(mlflow.__file__).parent / "store" / "db_migrations"))
    head = scripts.get_current_head()
    if revision == head:
        return
    where = f"{redact(uri)}: schema revision {revision}"
    try:
        scripts.get_revision(revision)
    except CommandError:
        raise TrackingError(
            f"{where} is unknown to MLflow {mlflow.__version__} (a newer MLflow wrote it) — "
            "install the MLflow that wrote it, or set MLFLOW_TRACKING_URI to another store"
        ) from None
    command = f"{program('mlflow')} db upgrade {shlex.quote(redact(uri))}"
    raise TrackingError(
        f"{where} is of an older MLflow (MLflow {mlflow.__version__} needs {head}) — back it "
        f"up, then upgrade it in place: {command}"
    )


def ensure_experiment(name: str) -> str:
    """The id of experiment ``name``, created if missing (safe when workers race to create it),
    with :func:`experiment_tags` (added to an experiment created without them). A store that
    refuses the credentials (``MLFLOW_TRACKING_USERNAME``/``PASSWORD``) or cannot be reached
    raises :class:`TrackingError` (:func:`check_store` first: within seconds)."""
    check_store()
    mlflow_client = client()
    tags = experiment_tags()
    try:
        experiment = mlflow_client.get_experiment_by_name(name)
    except MlflowException as error:
        first = next((line.strip() for line in str(error).splitlines() if line.strip()), "")
        raise TrackingError(f"MLflow store {tracking_uri()}: {first}") from None
    if experiment is None:
        location = None
        uri = tracking_uri()
        if uri.startswith("sqlite:///"):  # artifacts beside their store, never in another folder
            store = Path(uri.removeprefix("sqlite:///")).resolve()
            location = (store.parent / "mlartifacts").as_uri()
        try:
            return mlflow_client.create_experiment(name, artifact_location=location, tags=tags)
        except MlflowException:
            experiment = mlflow_client.get_experiment_by_name(name)
            if experiment is None:
                raise
    for key, value in tags.items():
        if key not in experiment.tags:  # never overrides a kind or description set in the UI
            mlflow_client.set_experiment_tag(experiment.experiment_id, key, value)
    return experiment.experiment_id


def git_commit() -> str:
    """HEAD of the checkout holding the package; ``unknown`` for an installed package."""
    if _checkout() is None:
        return "unknown"
    try:
        return subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=_checkout(),
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def flatten(config: Mapping[str, Any], prefix: str = "") -> dict[str, str]:
    """Nested mapping → {"a.b.c": "value"} for MLflow params."""
    flat: dict[str, str] = {}
    for key, value in config.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(flatten(value, f"{name}."))
        else:
            flat[name] = str(value)
    return flat


#: run tags: the process running it (:func:`adapt.run.owner.current_owner`, JSON) and its spool
OWNER_TAG = "adapt.owner"
SPOOL_TAG = "adapt.spool"
#: seconds a run's end waits for its spool to reach the store (``ADAPT_TRACKING_DRAIN_SECONDS``)
DRAIN_SECONDS = 15.0
#: the longest pause between two delivery attempts to a store that fails
RETRY_SECONDS = 10.0


def spool_folder(run_id: str) -> Path:
    """Where run ``run_id`` spools its tracking (:mod:`adapt.run.spool`)."""
    return home() / "spool" / run_id


class _Delivery(threading.Thread):
    """Delivers a spool's operations to the store in order, in the background; a failing store
    is retried (pauses growing to :data:`RETRY_SECONDS`) while training goes on."""

    def __init__(self, mlflow_client: MlflowClient, spool: Spool, ops: list[dict]) -> None:
        super().__init__(name=f"adapt-delivery-{spool.run_id[:8]}", daemon=True)
        self.client, self.spool, self.ops = mlflow_client, spool, ops
        self.delivered = 0
        self.error: BaseException | None = None
        self.failing_since: float | None = None
        self.wake = threading.Event()
        self.closing = False

    def pending(self) -> int:
        return len(self.ops) - self.delivered

    def run(self) -> None:
        pause = 0.5
        while True:
            self.wake.wait(pause if self.error else 1.0)
            self.wake.clear()
            if self.deliver():
                pause = 0.5
                if self.closing and self.pending() == 0:  # the end may come after a delivery
                    return
            else:
                pause = min(2 * pause, RETRY_SECONDS)

    def deliver(self) -> bool:
        """Deliver what is pending; False (and :attr:`error` set) if the store failed."""
        try:
            for end in deliver_ops(self.client, self.spool, self.ops[:], self.delivered):
                self.delivered = end
        except Exception as error:  # noqa: BLE001  (any store fault: retried, then reported)
            self.error = error
            self.failing_since = self.failing_since or time.time()
            return False
        self.error, self.failing_since = None, None
        return True

    def close(self, timeout: float) -> bool:
        """Deliver the rest within ``timeout`` seconds; whether everything got through."""
        self.closing = True
        self.wake.set()
        self.join(timeout)
        return self.pending() == 0 and self.error is None


def deliver_ops(
    mlflow_client: MlflowClient, spool: Spool, ops: list[dict], start: int
) -> Iterator[int]:
    """Send ``ops[start:]`` to the store in order (:func:`send`), counting each delivered group
    in the spool; yields the index after each group."""
    for end, group in batches(ops, start, MAX_METRICS_PER_BATCH):
        send(mlflow_client, spool, group)
        try:
            spool.mark_delivered(end)
        except OSError:
            pass  # a full disk: the store has them; the count is a hint for a re-sync
        yield end


def send(mlflow_client: MlflowClient, spool: Spool, group: list[dict]) -> None:
    """One group of spooled operations (:func:`adapt.run.spool.batches`) into the store."""
    run_id = spool.run_id
    first = group[0]
    if "m" in first:
        metrics = [Metric(k, float(v), int(t), int(s)) for k, v, t, s in (op["m"] for op in group)]
        mlflow_client.log_batch(run_id, metrics=metrics)
    elif "tags" in first:
        tags = [RunTag(k, str(v)) for k, v in first["tags"].items()]
        mlflow_client.log_batch(run_id, tags=tags)
    elif "artifact" in first:
        mlflow_client.log_artifact(run_id, str(spool.folder / first["artifact"]), first["path"])
    elif "end" in first:
        mlflow_client.set_terminated(run_id, status=first["end"], end_time=first.get("time"))


class StoreUnreachable(TrackingError):
    """A run ended with operations the store did not take; they are in its spool."""


class Interrupted(KeyboardInterrupt):
    """A run interrupted (Ctrl-C, SIGTERM) and ended KILLED; ``run_ids``: it and its parents."""

    def __init__(self, run_ids: list[str], spooled: str | None = None) -> None:
        super().__init__(f"run {run_ids[0]} marked KILLED")
        self.run_ids, self.spooled = run_ids, spooled


class TrackedRun:
    """An MLflow run as a context manager: FINISHED, FAILED (exception) or KILLED (Ctrl-C).

    Everything it logs goes to its spool first (:mod:`adapt.run.spool`) and reaches the store
    from a background thread: training never waits for the store. The run's end waits up to
    :data:`DRAIN_SECONDS` for the store; a store still failing then leaves the spool in place and
    the run raises :class:`StoreUnreachable` (its message names the spool and the command that
    delivers it). A run records its process (tag :data:`OWNER_TAG`), so that one left RUNNING by a
    killed process is ended KILLED by the next command that opens the store
    (:func:`reap_dead_runs`).

    Args:
        experiment: experiment name (created on first use).
        run_name: what the run is, e.g. ``adapt-consistent/deepsea-n10/seed0``.
        tags: logged when the run starts.
        params: logged when the run starts.
        parent_run_id: makes this a child run (sweeps).
    """

    def __init__(
        self,
        experiment: str,
        run_name: str,
        tags: Mapping[str, str] | None = None,
        params: Mapping[str, str] | None = None,
        parent_run_id: str | None = None,
    ) -> None:
        from adapt.run.owner import current_owner

        self.experiment_id = ensure_experiment(experiment)  # checks the store first
        self.client = client()
        reap_once(tracking_uri())
        all_tags = {"mlflow.source.git.commit": git_commit(), **(tags or {})}
        if parent_run_id:
            all_tags["mlflow.parentRunId"] = parent_run_id
        self.owner = current_owner()
        all_tags[OWNER_TAG] = json.dumps(self.owner)
        self.run = self.client.create_run(self.experiment_id, run_name=run_name, tags=all_tags)
        self.run_id = self.run.info.run_id
        items = [Param(k, v) for k, v in (params or {}).items()]
        for i in range(0, len(items), MAX_PARAMS_PER_BATCH):
            self.client.log_batch(self.run_id, params=items[i : i + MAX_PARAMS_PER_BATCH])
        self._series: dict[str, dict[int, float]] = {}
        self._ops: list[dict] = []
        self._spool: Spool | None = None
        self._delivery: _Delivery | None = None
        self._spool_error: OSError | None = None

    def _open_spool(self) -> Spool:
        if self._spool is None:
            self._spool = Spool.create(
                spool_folder(self.run_id), redact(tracking_uri()), self.run_id, self.owner
            )
            self._delivery = _Delivery(self.client, self._spool, self._ops)
            self._delivery.start()
            self._add(tags_op({SPOOL_TAG: str(self._spool.folder)}))
        return self._spool

    def _add(self, op: dict, strict: bool = True) -> None:
        """Spool ``op`` and hand it to the delivery thread. A spool that cannot be written (a
        full disk) raises (``strict``) — the run stops with it — or, for the run's end, the
        operation goes to the store from memory only."""
        try:
            self._open_spool().append(op)
        except OSError as error:
            self._spool_error = error
            if strict or self._delivery is None:
                raise
        self._ops.append(op)

    def log_metric(self, key: str, value: float, step: int) -> None:
        self._add(metric_op(key, value, int(time.time() * 1000), step))
        self._series.setdefault(key, {})[int(step)] = float(value)

    def flush(self) -> None:
        """Wake the delivery thread (it delivers at least once a second anyway)."""
        if self._delivery is not None:
            self._delivery.wake.set()

    def set_tags(self, tags: Mapping[str, str]) -> None:
        self._add(tags_op(tags))

    def log_artifact(self, path: str | Path, artifact_path: str | None = None) -> None:
        self._add(self._open_spool().artifact(Path(path), artifact_path))

    def end(self, status: str = "FINISHED", drain: float | None = None) -> None:
        """End the run ``status``; raises :class:`StoreUnreachable` if the store has not taken
        the spool within ``drain`` seconds (default: ``$ADAPT_TRACKING_DRAIN_SECONDS``, else
        :data:`DRAIN_SECONDS`)."""
        if drain is None:
            drain = float(os.environ.get("ADAPT_TRACKING_DRAIN_SECONDS", DRAIN_SECONDS))
        try:
            if self._series:
                with tempfile.TemporaryDirectory() as folder:
                    self.log_artifact(write_series(self._series, Path(folder)))
        finally:
            last = end_op(status, int(time.time() * 1000))
            try:
                self._add(last, strict=False)
            except OSError:  # no spool at all: straight to the store
                self.client.set_terminated(self.run_id, status=status, end_time=last["time"])
        if self._delivery is not None and not self._delivery.close(drain):
            raise StoreUnreachable(self.undelivered_message())
        if self._spool is not None and self._spool_error is None:
            self._spool.remove()

    def undelivered_message(self) -> str:
        """One line: the store's fault, what the spool holds and the command delivering it."""
        delivery = self._delivery
        assert delivery is not None and self._spool is not None
        pending = counts(delivery.ops[delivery.delivered :])
        since = time.strftime("%H:%M:%S", time.localtime(delivery.failing_since or time.time()))
        cause = store_fault(delivery.error) if delivery.error else "no answer"
        folder = self._spool.folder
        if tracking_uri().startswith(("http://", "https://")):
            when = "once the store is back"
        else:
            when = store_advice(cause, _fault_folder(delivery.error or OSError())).split(",")[0]
        return (
            f"{redact(tracking_uri())}: {cause} since {since} — run {self.run_id}'s last "
            f"{pending['metrics']:,} metrics and {pending['artifacts']} artifacts are kept in "
            f"{folder}; {when}: "
            f"python -m adapt.sync {folder}"
        )

    def __enter__(self) -> TrackedRun:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.end(RunStatus.to_string(RunStatus.FINISHED))
            return
        interrupted = issubclass(exc_type, KeyboardInterrupt)
        status = RunStatus.KILLED if interrupted else RunStatus.FAILED
        spooled = None
        try:
            self._add(tags_op({"error": f"{exc_type.__name__}: {exc}"[:5000]}), strict=False)
        except OSError:
            pass
        try:
            self.end(RunStatus.to_string(status), drain=5.0 if interrupted else None)
        except StoreUnreachable as error:
            spooled = str(error)
            if not interrupted:
                exc.add_note(spooled)
        except OSError:
            pass  # the disk is full: the original error says so
        if interrupted:
            inner = exc.run_ids if isinstance(exc, Interrupted) else []
            raise Interrupted([*inner, self.run_id], spooled) from None


def write_series(series: Mapping[str, Mapping[int, float]], folder: Path) -> Path:
    """:data:`SERIES_ARTIFACT` of ``series`` ({key: {step: value}}) in ``folder``: rows
    ``key,step,value``, values as ``repr`` (read back exactly)."""
    import csv

    path = folder / SERIES_ARTIFACT
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["key", "step", "value"])
        for key, points in series.items():
            writer.writerows((key, step, repr(value)) for step, value in sorted(points.items()))
    return path


def read_series(text: str, keys: list[str] | tuple[str, ...]) -> dict[str, list[tuple[int, float]]]:
    """``{key: [(step, value), ...]}`` sorted by step, from a :data:`SERIES_ARTIFACT`'s text."""
    import csv
    import io

    histories: dict[str, list[tuple[int, float]]] = {key: [] for key in keys}
    rows = csv.reader(io.StringIO(text))
    next(rows, None)  # the header
    for key, step, value in rows:
        if key in histories:
            histories[key].append((int(step), float(value)))
    return {key: sorted(points) for key, points in histories.items()}


def write_learning_curve(
    history: list[dict[str, float]], folder: Path, title: str, x_label: str, optimum: float | None
) -> list[Path]:
    """``learning_curve.csv`` and ``.png`` of a run's evaluation ``history`` in ``folder``
    (artifacts for the MLflow UI; the pipeline reads the metrics, not these)."""
    import csv

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = sorted({k for row in history for k in row if k != "step"})
    csv_path = folder / "learning_curve.csv"
    with csv_path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=["step", *keys])
        writer.writeheader()
        writer.writerows(history)
    fig, ax = plt.subplots(figsize=(6, 4))
    for key in keys:
        points = [(row["step"], row[key]) for row in history if key in row]
        if points:
            ax.plot(*zip(*points, strict=True), label=key, marker="." if len(points) < 50 else None)
    if optimum is not None:
        ax.axhline(optimum, linestyle="--", color="gray", label="optimal return")
    ax.set_xlabel(x_label)
    ax.set_ylabel("return")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    png_path = folder / "learning_curve.png"
    fig.savefig(png_path, dpi=120)
    plt.close(fig)
    return [csv_path, png_path]


# --- Queries for the DVC pipeline (pipelines/): runs by experiment, metric histories, tags ---


def finished_run(
    experiment: str, key: str, version: str, mlflow_client: MlflowClient | None = None
) -> str | None:
    """The id of a FINISHED run of ``experiment`` tagged ``job.key`` = ``key`` and
    ``results.version`` = ``version`` (:func:`adapt.run.cli.describe`), else None."""
    mlflow_client = mlflow_client or client()
    found = mlflow_client.get_experiment_by_name(experiment)
    if found is None:
        return None
    query = (
        f"attributes.status = 'FINISHED' and tags.`job.key` = '{key}' "
        f"and tags.`results.version` = '{version}'"
    )
    runs = mlflow_client.search_runs([found.experiment_id], query, max_results=1)
    return runs[0].info.run_id if runs else None


def experiment_runs(experiment: str, mlflow_client: MlflowClient | None = None) -> list[dict]:
    """Every (non-deleted) run of experiment ``experiment``, oldest first, as plain dicts.

    Keys: ``run_id``, ``run_name``, ``status`` (FINISHED, FAILED, KILLED, RUNNING),
    ``start_time``/``end_time`` (ms), ``params``, ``tags`` and ``metrics`` (latest values).
    An experiment that does not exist has no runs.
    """
    from mlflow.entities import ViewType

    mlflow_client = mlflow_client or client()
    found = mlflow_client.get_experiment_by_name(experiment)
    if found is None:
        return []
    runs, token = [], None
    while True:
        page = mlflow_client.search_runs(
            [found.experiment_id],
            run_view_type=ViewType.ACTIVE_ONLY,
            max_results=1000,
            order_by=["attributes.start_time ASC"],
            page_token=token,
        )
        runs.extend(page)
        token = page.token
        if not token:
            break
    return [
        {
            "run_id": run.info.run_id,
            "run_name": run.info.run_name,
            "artifact_uri": run.info.artifact_uri,
            "status": run.info.status,
            "start_time": run.info.start_time,
            "end_time": run.info.end_time,
            "params": dict(run.data.params),
            "tags": dict(run.data.tags),
            "metrics": dict(run.data.metrics),
        }
        for run in runs
    ]


def metric_histories(
    run_id: str, keys: list[str] | tuple[str, ...], mlflow_client: MlflowClient | None = None
) -> dict[str, list[tuple[int, float]]]:
    """``{key: [(step, value), ...]}`` sorted by step (the last value logged at a step wins)."""
    mlflow_client = mlflow_client or client()
    histories = {}
    for key in keys:
        by_step: dict[int, tuple[int, float]] = {}
        for metric in mlflow_client.get_metric_history(run_id, key):
            previous = by_step.get(metric.step)
            if previous is None or metric.timestamp >= previous[0]:
                by_step[metric.step] = (metric.timestamp, metric.value)
        histories[key] = [(step, value) for step, (_, value) in sorted(by_step.items())]
    return histories


def run_series(
    run: Mapping[str, Any],
    keys: list[str] | tuple[str, ...],
    mlflow_client: MlflowClient | None = None,
) -> dict[str, list[tuple[int, float]]]:
    """The metric series ``keys`` of ``run`` (a dict of :func:`experiment_runs`), as
    :func:`metric_histories` returns them: from its :data:`SERIES_ARTIFACT` (one file read),
    else — a run logged before it had one — one metric history query per key."""
    from mlflow.artifacts import load_text

    try:
        text = load_text(f"{run['artifact_uri'].rstrip('/')}/{SERIES_ARTIFACT}")
    except (MlflowException, OSError):
        return metric_histories(run["run_id"], keys, mlflow_client)
    return read_series(text, keys)


def set_run_tags(
    run_id: str, tags: Mapping[str, Any], mlflow_client: MlflowClient | None = None
) -> None:
    """Add (or overwrite) tags of an existing run, whatever its status."""
    mlflow_client = mlflow_client or client()
    mlflow_client.log_batch(run_id, tags=[RunTag(k, str(v)) for k, v in tags.items()])


# --- Sweeps (hydra_plugins/adapt_sweeper, adapt.sweeps.contour): parent and trial runs by id ---


def _string_literal(value: str) -> str | None:
    """``value`` as a string of MLflow's search syntax, quoted with a quote it lacks (MLflow
    reads what is between the quotes as it is, unescaped); None if it holds both quotes or a
    backslash (the tokenizer reads a backslash before a quote as an escape)."""
    if "\\" in value:
        return None
    for quote in ("'", '"'):
        if quote not in value:
            return f"{quote}{value}{quote}"
    return None


def study_runs(experiment: str, study_name: str, number: int | None = None) -> list:
    """MLflow runs (trial and seed runs) tagged with this study [and trial number].

    The name is data: the search filters by it where MLflow's syntax can quote it (and by the
    trial number, an integer), and the runs found are then compared with it exactly; every page
    of the search is read."""
    from mlflow.entities import ViewType

    mlflow_client = client()
    found = mlflow_client.get_experiment_by_name(experiment)
    if found is None:
        return []
    clauses = []
    literal = _string_literal(study_name)
    if literal is not None:
        clauses.append(f"tags.`optuna.study` = {literal}")
    if number is not None:
        clauses.append(f"tags.`optuna.trial` = '{int(number)}'")
    runs, token = [], None
    while True:
        page = mlflow_client.search_runs(
            [found.experiment_id],
            " and ".join(clauses),
            run_view_type=ViewType.ACTIVE_ONLY,
            max_results=5000,
            page_token=token,
        )
        runs.extend(page)
        token = page.token
        if not token:
            break
    wanted = {"optuna.study": study_name}
    if number is not None:
        wanted["optuna.trial"] = str(int(number))
    return [r for r in runs if all(r.data.tags.get(k) == v for k, v in wanted.items())]


def kill_running(runs: list, reason: str) -> None:
    """End the RUNNING ones of ``runs`` KILLED, with ``reason`` as their ``error`` tag."""
    mlflow_client = client()
    for run in runs:
        if run.info.status == "RUNNING":
            mlflow_client.set_tag(run.info.run_id, "error", reason[:5000])
            mlflow_client.set_terminated(run.info.run_id, status="KILLED")


def run_exists(run_id: str) -> bool:
    """Whether run ``run_id`` is in the current store and not deleted."""
    try:
        return client().get_run(run_id).info.lifecycle_stage != "deleted"
    except Exception:  # deleted for good, or another store under the same URI
        return False


def set_run_status(run_id: str, status: str) -> None:
    """Mark a run RUNNING again (a resumed sweep) or end it with ``status``."""
    if status == "RUNNING":
        client().update_run(run_id, status="RUNNING")
    else:
        client().set_terminated(run_id, status=status)


def log_run_metrics(run_id: str, metrics: Mapping[str, float], step: int) -> None:
    """Log ``metrics`` at ``step`` to run ``run_id`` in one batch."""
    stamp = int(time.time() * 1000)
    items = [Metric(k, float(v), stamp, int(step)) for k, v in metrics.items()]
    client().log_batch(run_id, metrics=items)


def log_run_artifact(run_id: str, path: str | Path) -> None:
    client().log_artifact(run_id, str(path))


# --- Runs whose process died, and spools left undelivered (README, "When things fail") ---


def reap_once(uri: str) -> None:
    """:func:`reap_dead_runs` on store ``uri``, once per process (the first run it opens)."""
    _reap_once(uri)


@functools.cache
def _reap_once(uri: str) -> None:
    reap_dead_runs(_client_for(uri))


def reap_dead_runs(mlflow_client: MlflowClient | None = None) -> list[str]:
    """End KILLED every RUNNING run of the store whose process (tag :data:`OWNER_TAG`) was of
    this host and is gone — a run killed with SIGKILL, or whose machine lost power — first
    delivering what its spool holds (:func:`deliver_spool`); returns their ids. Runs of other
    hosts are left alone (nothing here can tell whether they still run)."""
    from mlflow.entities import ViewType

    from adapt.run.owner import gone

    mlflow_client = mlflow_client or client()
    ids = [e.experiment_id for e in mlflow_client.search_experiments(ViewType.ACTIVE_ONLY)]
    reaped = []
    for start in range(0, len(ids), 100):
        token = None
        while True:
            page = mlflow_client.search_runs(
                ids[start : start + 100],
                "attributes.status = 'RUNNING'",
                max_results=1000,
                page_token=token,
            )
            for run in page:
                owner = run.data.tags.get(OWNER_TAG)
                if not owner or not gone(json.loads(owner)):
                    continue
                reason = (
                    f"its process {json.loads(owner)['pid']} on {json.loads(owner)['host']} "
                    "is gone; ended KILLED by the next command that opened the store"
                )
                folder = Path(run.data.tags.get(SPOOL_TAG) or spool_folder(run.info.run_id))
                _end_dead_run(run.info.run_id, folder, mlflow_client, reason)
                reaped.append(run.info.run_id)
            token = page.token
            if not token:
                break
    return reaped


#: how long :func:`reap_dead_runs` waits for another process delivering a dead run's spool
REAP_WAIT_SECONDS = 600.0


def _end_dead_run(run_id: str, folder: Path, mlflow_client: MlflowClient, reason: str) -> None:
    """Bring RUNNING run ``run_id`` of a dead process to its end: its spool delivered (its end
    FINISHED, if it had finished), else KILLED — and, when another process is delivering that
    spool, wait until the store holds the end, so that a retried job asking next for a FINISHED
    run is told the truth (two workers' jobs reap the same dead run together on a cluster)."""
    deadline = time.monotonic() + REAP_WAIT_SECONDS
    while True:
        if (folder / OPS).is_file():
            if deliver_spool(folder, mlflow_client, reason).get("busy") != 1:
                return
        # no spool left (none was written, or its deliverer removed it after the end): the
        # store says whether that end was delivered; a run still RUNNING here had no spool
        status = mlflow_client.get_run(run_id).info.status
        if status != "RUNNING":
            return
        if not (folder / OPS).is_file():
            mlflow_client.set_tag(run_id, "error", reason)
            mlflow_client.set_terminated(run_id, status="KILLED")
            return
        if time.monotonic() > deadline:
            raise TrackingError(
                f"run {run_id}: another process has been delivering its spool {folder} for "
                f"{REAP_WAIT_SECONDS:.0f} s and the store still has it RUNNING"
            )
        time.sleep(0.2)


def deliver_spool(
    folder: Path, mlflow_client: MlflowClient | None = None, reason: str | None = None
) -> dict[str, int]:
    """Deliver the undelivered operations of the spool in ``folder`` (:mod:`adapt.run.spool`) to
    the store, in order, and remove the spool. A spool without its run's end (the process was
    killed) gets it first: the run's :data:`SERIES_ARTIFACT` from the spooled metrics, an
    ``error`` tag (``reason``) and the end KILLED. Idempotent: what was delivered is counted in
    the spool, and a metric delivered twice is stored once. Returns the counts delivered
    (``busy``: 1 when another process holds the spool's lock, delivering it now)."""
    from filelock import FileLock, Timeout

    from adapt.run.owner import gone
    from adapt.run.spool import series

    mlflow_client = mlflow_client or client()
    box = Spool(folder)
    try:
        lock = FileLock(str(folder / "lock"), timeout=0)
        lock.acquire()
    except Timeout:
        return {"operations": 0, "busy": 1}  # another process is delivering it
    if not (folder / OPS).is_file():  # delivered and removed meanwhile (the lock made anew)
        lock.release()
        box.remove()
        return {"operations": 0}
    try:
        ops = box.ops()
        if not any("end" in op for op in ops):
            owner = box.info().get("owner") or {}
            if owner and not gone(owner) and owner.get("pid") != os.getpid():
                raise TrackingError(
                    f"{folder}: run {box.run_id} is still running (process {owner.get('pid')}); "
                    "it delivers its spool itself"
                )
            box.open()
            with tempfile.TemporaryDirectory() as scratch:
                measured = series(ops)
                if measured and not any(
                    Path(op.get("artifact", "")).name == SERIES_ARTIFACT for op in ops
                ):
                    box.append(box.artifact(write_series(measured, Path(scratch)), None))
            last = max((op["m"][2] for op in ops if "m" in op), default=int(time.time() * 1000))
            box.append(tags_op({"error": reason or "its process is gone"}))
            box.append(end_op("KILLED", last))
            box.close()
            ops = box.ops()
        start = box.delivered()
        for _ in deliver_ops(mlflow_client, box, ops, start):
            pass
        delivered = counts(ops[start:])
        box.remove()  # under the lock: a process that takes the lock next finds no spool
    finally:
        lock.release()
    return delivered


def sync_main(argv: list[str] | None = None) -> None:
    """``python -m adapt.sync <spool> [...]``: deliver spools a run could not deliver (its
    end named them) to the current store (``MLFLOW_TRACKING_URI``, else the default)."""
    import argparse
    import sys

    parser = argparse.ArgumentParser(
        prog="python -m adapt.sync", description=sync_main.__doc__.splitlines()[0]
    )
    parser.add_argument("spools", nargs="+", type=Path, help="spool folders (home/spool/<run id>)")
    args = parser.parse_args(argv)
    for folder in args.spools:
        if not (folder / "run.json").is_file():
            print(f"error: {folder}: not a spool (a delivered spool is removed)", file=sys.stderr)
            sys.exit(2)
        store = Spool(folder).info()["store"]
        if store != redact(tracking_uri()):
            print(
                f"error: {folder}: a spool of store {store}, not of {redact(tracking_uri())} — "
                "set MLFLOW_TRACKING_URI to its store",
                file=sys.stderr,
            )
            sys.exit(2)
        try:
            check_store()
            delivered = deliver_spool(folder)
        except (TrackingError, MlflowException, OSError) as error:
            print(f"error: {store_error(error)}", file=sys.stderr)
            sys.exit(2)
        print(
            f"delivered {folder.name}: {delivered.get('metrics', 0):,} metrics, "
            f"{delivered.get('artifacts', 0)} artifacts to {redact(tracking_uri())}"
        )
