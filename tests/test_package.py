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
