"""The package as users install it: configs inside it, stores in the current folder; and the
suite's guard that tests write nothing into the checkout."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from adapt.run import tracking
from tests.helpers import ROOT, checkout_changes

SMALL_RUN = [
    "env=deepsea",
    "n=5",
    "total_timesteps=500",
    "algorithm.batch_size=250",
    "algorithm.epochs=2",
    "progress=false",
]


def test_stores_go_to_adapt_home_else_the_checkout(monkeypatch, tmp_path) -> None:
    monkeypatch.delenv("MLFLOW_TRACKING_URI")
    monkeypatch.setenv("ADAPT_HOME", str(tmp_path))
    assert tracking.tracking_uri() == f"sqlite:///{tmp_path / 'mlflow.db'}"
    monkeypatch.delenv("ADAPT_HOME")
    assert tracking.home() == ROOT  # an editable install: the checkout


def test_checkout_changes_sees_an_ignored_file() -> None:
    before = checkout_changes()
    stray = ROOT / "stray-test.egg-info"  # gitignored (*.egg-info/), as outputs/ and mlflow.db
    stray.mkdir()
    try:
        (stray / "x").write_text("x")
        assert checkout_changes() - before == {"!! stray-test.egg-info/x"}
    finally:
        shutil.rmtree(stray)
    assert checkout_changes() == before


@pytest.mark.slow
def test_installed_package_runs_from_any_folder(tmp_path: Path) -> None:
    """``pip install .`` (no deps: this environment's; no build isolation: offline), then
    ``python -m adapt.train`` from a folder outside the checkout, the checkout not on sys.path."""
    source = tmp_path / "source"  # a copy: building in the checkout writes build/, *.egg-info
    for name in ("adapt", "hydra_plugins"):
        shutil.copytree(ROOT / name, source / name, ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, source)
    target, cwd = tmp_path / "site", tmp_path / "elsewhere"
    cwd.mkdir()
    pip = [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation"]
    subprocess.run([*pip, "--target", str(target), str(source)], check=True, timeout=300)
    shutil.rmtree(source)  # only the installed copy is left
    env = {k: v for k, v in os.environ.items() if k not in ("MLFLOW_TRACKING_URI", "ADAPT_HOME")}
    env["PYTHONPATH"] = str(target)
    where = subprocess.run(
        [sys.executable, "-c", "import adapt, adapt.run.config; print(adapt.run.config.CONF_DIR)"],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    )
    assert where.stdout.strip() == str(target / "adapt" / "conf")
    script = subprocess.run(  # the console script of [project.scripts]: python -m adapt.train
        [str(target / "bin" / "adapt-train"), "env=deepsea", "n=5", "--cfg", "job"],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert script.returncode == 0, script.stderr[-3000:]
    assert "size: ${n}" in script.stdout and "'n': 5" in script.stdout
    done = subprocess.run(
        [sys.executable, "-m", "adapt.train", *SMALL_RUN, "experiment_name=installed"],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert "eval/return=" in done.stdout
    assert (cwd / "mlflow.db").is_file() and (cwd / "mlartifacts").is_dir()
    assert (cwd / "outputs").is_dir()


def _make(folder: Path, *targets: str) -> list[str]:
    """The commands ``make -n <targets>`` would run in ``folder`` (a copy of the Makefile)."""
    done = subprocess.run(  # no "Entering directory" lines when the suite runs under make
        ["make", "-n", "--no-print-directory", *targets],
        cwd=folder,
        capture_output=True,
        text=True,
        check=True,
    )
    return done.stdout.splitlines()


@pytest.mark.skipif(shutil.which("make") is None, reason="no make")
def test_make_run_installs_what_running_needs_and_make_test_adds_the_extras(tmp_path) -> None:
    """``make run``: the package alone, pip's progress shown; ``make test`` after it: only the
    extras the suite needs; a changed pyproject.toml installs both again."""
    shutil.copy2(ROOT / "Makefile", tmp_path)
    (tmp_path / "pyproject.toml").write_text("")
    fresh = _make(tmp_path, "run")
    assert ".venv/bin/pip install -e ." in fresh and not any("--quiet" in c for c in fresh)
    assert not any("[dev" in c for c in fresh)
    assert fresh[-1] == ".venv/bin/python -m adapt.train env=deepsea n=10"
    activate, extras = tmp_path / ".venv" / "bin" / "activate", tmp_path / ".venv" / ".extras"
    activate.parent.mkdir(parents=True)
    activate.touch()
    os.utime(activate, (2e9, 2e9))  # make run ran
    assert _make(tmp_path, "test") == [
        ".venv/bin/pip install -e '.[dev,cluster]'",
        "touch .venv/.extras",
        ".venv/bin/python -m pytest -q",
    ]
    extras.touch()
    os.utime(extras, (2.1e9, 2.1e9))  # make test ran
    assert _make(tmp_path, "test", "run") == [
        ".venv/bin/python -m pytest -q",
        ".venv/bin/python -m adapt.train env=deepsea n=10",
    ]
    os.utime(tmp_path / "pyproject.toml", (2.2e9, 2.2e9))  # changed: everything again
    again = _make(tmp_path, "test")
    assert again.index(".venv/bin/pip install -e .") < again.index(
        ".venv/bin/pip install -e '.[dev,cluster]'"
    )
    assert "--port 5001" in _make(tmp_path, "mlflow-ui", "MLFLOW_PORT=5001")[-1]
