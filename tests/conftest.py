"""Shared fixtures: every test logs to its own throw-away MLflow store, never the project's, and
the suite leaves nothing in the checkout (:func:`_checkout_untouched`)."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import adapt  # noqa: F401  (before numpy and torch load: adapt/cpu_dispatch.py)

# isort: split
import pytest
import torch

from tests.helpers import checkout_changes

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")
os.environ.setdefault("DVC_NO_ANALYTICS", "1")
torch.set_num_threads(1)


@pytest.fixture(scope="module")
def browser(tmp_path_factory: pytest.TempPathFactory) -> Iterator:
    """A fresh headless chromium profile per test module (nothing chosen in any UI yet, as a new
    user's browser); tests/helpers.py's :func:`~tests.helpers.chromium`."""
    from tests.helpers import chromium

    with chromium(tmp_path_factory.mktemp("chromium-profile")) as context:
        yield context


@pytest.fixture(scope="module")
def shots(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The module's screenshot folder, ``<basetemp>/<module>-screenshots*/`` (test_mlflow_ui:
    ``mlflow-ui-screenshots``), kept for a person to look at."""
    name = request.module.__name__.rsplit(".", 1)[-1].removeprefix("test_").replace("_", "-")
    return tmp_path_factory.mktemp(f"{name}-screenshots")


@pytest.fixture(scope="session")
def tracking_uri(tmp_path_factory: pytest.TempPathFactory) -> str:
    uri = f"sqlite:///{tmp_path_factory.mktemp('mlflow') / 'mlflow.db'}"
    os.environ["MLFLOW_TRACKING_URI"] = uri
    return uri


@pytest.fixture(scope="session")
def workdir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tests' current folder and ``$ADAPT_HOME`` (default stores, ``outputs/``, contours)."""
    return tmp_path_factory.mktemp("workdir")


@pytest.fixture(scope="session", autouse=True)
def _checkout_untouched(workdir: Path) -> Iterator[None]:
    """Fail the session if a test wrote into the checkout (ignored files included)."""
    before = checkout_changes()
    os.environ["ADAPT_HOME"] = str(workdir)
    os.environ["ADAPT_SWEEP_STORAGE"] = f"sqlite:///{workdir / 'optuna.db'}"
    yield
    new = sorted(checkout_changes() - before)
    assert not new, f"tests wrote into the checkout: {new}"


@pytest.fixture(autouse=True)
def _isolated_tracking(tracking_uri: str, workdir: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MLFLOW_TRACKING_URI", tracking_uri)
    monkeypatch.chdir(workdir)  # Hydra's outputs/ and multirun/ of in-process runs


@pytest.fixture(scope="session")
def smoke_index(tmp_path_factory: pytest.TempPathFactory) -> str:
    """results/index.yaml of the checkout for the smoke profile (built once: ~2 min), for the
    smoke projects of tests/test_dvc.py and tests/test_cluster.py."""
    out = tmp_path_factory.mktemp("index") / "index.yaml"
    command = [sys.executable, "-m", "pipelines.index", "--profile", "smoke", "--output", str(out)]
    root = Path(__file__).resolve().parents[1]
    subprocess.run(command, cwd=root, check=True, timeout=900, capture_output=True)
    return out.read_text()
