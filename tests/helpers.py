"""Compose and run configs in-process, as `python -m adapt.train` would; what the tests changed
in the checkout."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_dir
from omegaconf import DictConfig

from adapt.core.tabular import TabularModel
from adapt.run.config import CONF_DIR

ROOT = Path(__file__).resolve().parents[1]
#: written by the tools themselves (bytecode, caches, the venv, the editable install)
TOOLING = ("__pycache__", ".pytest_cache", ".ruff_cache", ".venv", "adapt.egg-info")


def compose_train(*overrides: str) -> DictConfig:
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose("train", overrides=["progress=false", *overrides])


def checkout_changes(root: Path = ROOT) -> set[str]:
    """``git status`` lines of the checkout, ignored and untracked files included (tooling
    excepted); empty outside a git checkout."""
    try:
        out = subprocess.run(
            ["git", "status", "--porcelain", "--ignored", "--untracked-files=all"],
            cwd=root,
            capture_output=True,
            text=True,
            check=True,
            timeout=60,
        ).stdout
    except (OSError, subprocess.SubprocessError):
        return set()
    return {
        line
        for line in out.splitlines()
        if not any(part in TOOLING for part in Path(line[3:].strip('"')).parts)
    }


def one_state_bandit() -> TabularModel:
    """One state, two actions with rewards 1 and 0, every action ending the episode."""
    return TabularModel(
        1,
        2,
        np.zeros(0, dtype=np.int64),
        np.zeros(0, dtype=np.int64),
        np.zeros(0),
        np.array([[1.0, 0.0]]),
        np.array([1.0]),
    )
