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
import os
import re
import subprocess
import tempfile
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from mlflow.entities import Metric, Param, RunStatus, RunTag
from mlflow.exceptions import MlflowException
from mlflow.tracking import MlflowClient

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
    schema, which processes started together would race to do."""
    with sqlite_lock(uri):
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
    return f"{_mlflow_program()} ui --backend-store-uri {store}  # then open {UI_ADDRESS}/{page}"


def _mlflow_program() -> str:
    """``mlflow`` where it is this interpreter's (an active virtualenv), else the path of this
    interpreter's (``.venv/bin/mlflow`` after ``make run``, the venv not activated)."""
    import shutil
    import sys

    own = Path(sys.executable).with_name("mlflow")
    found = shutil.which("mlflow")
    if not own.is_file() or (found and Path(found).resolve() == own.resolve()):
        return "mlflow"
    try:
        return str(own.relative_to(Path.cwd()))
    except ValueError:
        return str(own)


class TrackingError(RuntimeError):
    """The MLflow store cannot be reached or refuses the credentials (one line)."""


def ensure_experiment(name: str) -> str:
    """The id of experiment ``name``, created if missing (safe when workers race to create it),
    with :func:`experiment_tags` (added to an experiment created without them). A store that
    refuses the credentials (``MLFLOW_TRACKING_USERNAME``/``PASSWORD``) or cannot be reached
    raises :class:`TrackingError`."""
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
            return mlflow_client.create_experiment(
                name, artifact_location=location, tags=tags
            )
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


class TrackedRun:
    """An MLflow run as a context manager: FINISHED, FAILED (exception) or KILLED (Ctrl-C).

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
        flush_seconds: float = 5.0,
    ) -> None:
        self.client = client()
        self.experiment_id = ensure_experiment(experiment)
        all_tags = {"mlflow.source.git.commit": git_commit(), **(tags or {})}
        if parent_run_id:
            all_tags["mlflow.parentRunId"] = parent_run_id
        self.run = self.client.create_run(self.experiment_id, run_name=run_name, tags=all_tags)
        self.run_id = self.run.info.run_id
        items = [Param(k, v) for k, v in (params or {}).items()]
        for i in range(0, len(items), MAX_PARAMS_PER_BATCH):
            self.client.log_batch(self.run_id, params=items[i : i + MAX_PARAMS_PER_BATCH])
        self._metrics: list[Metric] = []
        self._series: dict[str, dict[int, float]] = {}
        self._flush_seconds = flush_seconds
        self._last_flush = time.monotonic()

    def log_metric(self, key: str, value: float, step: int) -> None:
        self._metrics.append(Metric(key, float(value), int(time.time() * 1000), int(step)))
        self._series.setdefault(key, {})[int(step)] = float(value)
        if (
            len(self._metrics) >= MAX_METRICS_PER_BATCH
            or time.monotonic() - self._last_flush > self._flush_seconds
        ):
            self.flush()

    def flush(self) -> None:
        while self._metrics:
            chunk, self._metrics = (
                self._metrics[:MAX_METRICS_PER_BATCH],
                self._metrics[MAX_METRICS_PER_BATCH:],
            )
            self.client.log_batch(self.run_id, metrics=chunk)
        self._last_flush = time.monotonic()

    def set_tags(self, tags: Mapping[str, str]) -> None:
        self.client.log_batch(self.run_id, tags=[RunTag(k, str(v)) for k, v in tags.items()])

    def log_artifact(self, path: str | Path, artifact_path: str | None = None) -> None:
        self.client.log_artifact(self.run_id, str(path), artifact_path)

    def end(self, status: str = "FINISHED") -> None:
        try:
            self.flush()
            if self._series:
                with tempfile.TemporaryDirectory() as folder:
                    self.log_artifact(write_series(self._series, Path(folder)))
        finally:
            self.client.set_terminated(self.run_id, status=status)

    def __enter__(self) -> TrackedRun:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.end(RunStatus.to_string(RunStatus.FINISHED))
            return
        status = RunStatus.KILLED if issubclass(exc_type, KeyboardInterrupt) else RunStatus.FAILED
        try:
            self.set_tags({"error": f"{exc_type.__name__}: {exc}"[:5000]})
        finally:
            self.end(RunStatus.to_string(status))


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


def study_runs(experiment: str, study_name: str, number: int | None = None) -> list:
    """MLflow runs (trial and seed runs) tagged with this study [and trial number]."""
    mlflow_client = client()
    found = mlflow_client.get_experiment_by_name(experiment)
    if found is None:
        return []
    query = f"tags.`optuna.study` = '{study_name}'"
    if number is not None:
        query += f" and tags.`optuna.trial` = '{number}'"
    return mlflow_client.search_runs([found.experiment_id], query, max_results=5000)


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
