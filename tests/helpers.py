"""Compose and run configs in-process, as `python -m adapt.train` would; what the tests changed
in the checkout; Debian's headless chromium for the web UI tests (MLflow, optuna-dashboard)."""

from __future__ import annotations

import subprocess
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from hydra import compose, initialize_config_dir
from omegaconf import DictConfig

from adapt.core.tabular import TabularModel
from adapt.run.config import CONF_DIR

if TYPE_CHECKING:
    from playwright.sync_api import BrowserContext, Page

    from adapt.local_servers import Process

ROOT = Path(__file__).resolve().parents[1]
#: written by the tools themselves (bytecode, caches, the venv, the editable install)
TOOLING = ("__pycache__", ".pytest_cache", ".ruff_cache", ".venv", "adapt.egg-info")
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
#: the UIs of a busy 2-core machine load slowly
TIMEOUT_MS = 120_000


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


@contextmanager
def serving(
    command: list[str], log: Path, env: dict, health: str, cwd: Path | None = None
) -> Iterator[Process]:
    """A local web server (``command``, output into ``log``) while its ``health`` URL answers
    200 (up to 240 s); stopped with its whole process group afterwards."""
    from adapt.local_servers import http_ok, start_process, wait_for

    process = start_process(command, log, env, cwd=cwd)

    def healthy() -> bool:
        assert process.alive(), process.tail()
        return http_ok(health)

    try:
        wait_for(healthy, 240, health)
        yield process
    finally:
        process.stop(timeout=20)


@contextmanager
def chromium(profile: Path) -> Iterator[BrowserContext]:
    """Debian's headless chromium driven by Playwright (``.ci/run`` installs it; no
    ``playwright install``) on the fresh profile folder ``profile``: a new user's browser."""
    assert CHROMIUM.is_file(), "no /usr/bin/chromium: apt-get install -y chromium chromium-driver"
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        context = playwright.chromium.launch_persistent_context(
            str(profile),
            executable_path=str(CHROMIUM),
            args=CHROMIUM_ARGS,
            headless=True,
            viewport={"width": 1600, "height": 1000},
        )
        context.set_default_timeout(TIMEOUT_MS)
        try:
            yield context
        finally:
            context.close()


def open_page(
    browser: BrowserContext, address: str, page_path: str, shots: Path, name: str, ready: str
) -> Page:
    """A new tab on ``page_path``, once the text ``ready`` shows; its screenshot ``name``."""
    page = browser.new_page()
    page.goto(f"{address}/{page_path}")
    page.get_by_text(ready, exact=True).first.wait_for()
    page.wait_for_timeout(2000)  # the rest of the page settles
    page.screenshot(path=str(shots / f"{name}.png"))
    return page
