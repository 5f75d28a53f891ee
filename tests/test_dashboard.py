"""A sweep's study in optuna-dashboard as a reviewer sees it: ``make dashboard`` (the Makefile's
own recipe) on the storage of a real 4-trial sweep, opened in Debian's headless chromium
(tests/helpers.py: :func:`~tests.helpers.chromium`). Screenshots are kept in the test's temporary
folder (``<basetemp>/dashboard-screenshots*/``)."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import optuna
import psutil
import pytest

from adapt.local_servers import Process, free_port, wait_for
from tests.helpers import ROOT, open_page, serving
from tests.test_sweep import Sweep

pytestmark = pytest.mark.slow

#: FrozenLake (fig4_09, 1,000 steps): trials of different objectives, unlike Deep Sea N=3
#: (0.99 for every trial of tests/test_sweep.py's tiny sweep), so that a value shown in the wrong
#: row is seen; ~2 s per trial
SWEEP = [
    "experiment=fig4_09",
    "algorithm.batch_size=int(interval(100,1000))",
    "algorithm.epochs=int(interval(1,10))",
]
N_TRIALS = 4
AXES = ("algorithm.batch_size", "algorithm.epochs")


def make_dashboard(port: int, storage: str = "") -> list[str]:
    """``make dashboard`` with this interpreter's environment (``BIN``; ``-o``: its
    ``activate`` taken as up to date, never reinstalled)."""
    bin_dir = Path(sys.executable).parent
    command = ["make", "-s", "-C", str(ROOT), "-o", f"{bin_dir}/activate", "dashboard"]
    command += [f"BIN={bin_dir}", f"DASHBOARD_PORT={port}"]
    return command + ([f"STORAGE={storage}"] if storage else [])


def group_gone(process: Process) -> bool:
    return not any(_in_group(p, process.proc.pid) for p in psutil.process_iter())


def _in_group(proc: psutil.Process, pgid: int) -> bool:
    try:
        return os.getpgid(proc.pid) == pgid and proc.status() != psutil.STATUS_ZOMBIE
    except (ProcessLookupError, psutil.Error):
        return False


@pytest.fixture(scope="module")
def sweep(tmp_path_factory: pytest.TempPathFactory, tracking_uri: str) -> Sweep:
    """The real sweep, as tests/test_sweep.py runs them (its own ``optuna.db``, given to the
    sweep and to ``make dashboard`` as ``$ADAPT_SWEEP_STORAGE``)."""
    sweep = Sweep(tmp_path_factory.mktemp("dashboard-study"), tracking_uri)
    done = sweep.run(*SWEEP, n_trials=N_TRIALS, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return sweep


@pytest.fixture(scope="module")
def study(sweep: Sweep) -> optuna.Study:
    (name,) = optuna.get_all_study_names(sweep.storage)
    return optuna.load_study(study_name=name, storage=sweep.storage)


@pytest.fixture(scope="module")
def dashboard(sweep: Sweep) -> Iterator[str]:
    """``make dashboard`` on the sweep's default storage, on a free port; its address. Stopped
    with its whole process group (make, gunicorn and its worker), checked gone."""
    port = free_port()
    # HOME: gunicorn's control socket (~/.gunicorn/) in the test's folder, not the user's
    env = {**sweep.env, "HOME": str(sweep.folder)}
    address = f"http://127.0.0.1:{port}"
    log = sweep.folder / "dashboard.log"
    with serving(make_dashboard(port), log, env, f"{address}/api/studies") as process:
        yield address
    wait_for(lambda: group_gone(process), 20, "make dashboard's processes to stop")


@pytest.fixture(scope="module")
def study_page(study: optuna.Study, dashboard: str, browser, shots: Path) -> str:
    """The study's page as a user reaches it: its card clicked in the dashboard's study list
    (a link headed ``<id>. <name>``); its path."""
    page = browser.new_page()
    page.goto(f"{dashboard}/dashboard")
    card = page.get_by_role("link").filter(has_text=study.study_name)
    card.first.wait_for()
    page.screenshot(path=str(shots / "0-studies.png"))
    assert card.count() == 1, page.get_by_role("link").all_inner_texts()
    card.click()
    page.wait_for_url("**/dashboard/studies/*")
    page.get_by_text(f"{study.study_name} (id=", exact=False).first.wait_for()
    path = page.url.split("?")[0].removeprefix(f"{dashboard}/")
    page.close()
    return path


#: the trial table of the study's *Smart Selection* tab (optuna-dashboard 0.21 has no other):
#: its header cells (their first line: a sorted column's header adds "sorted ascending") and
#: the cells of each row
TRIAL_TABLE = """() => {
  const table = [...document.querySelectorAll('table')].find(
    t => [...t.querySelectorAll('thead th')].some(h => h.innerText.trim().startsWith('Number')));
  if (!table) return null;
  const cells = row => [...row.querySelectorAll('th, td')].map(c => c.innerText.trim());
  return {head: cells(table.querySelector('thead tr')).map(h => h.split('\\n')[0]),
          rows: [...table.querySelectorAll('tbody tr')].map(cells)};
}"""

#: the contour graph of the *Analytics* tab: plotly's graph div (``gd.data``, ``gd.layout``,
#: plotly.js's public figure) and what it drew in its SVG
CONTOUR = """() => {
  const gd = document.getElementById('graph-contour');
  if (!gd || !gd.data) return null;
  const text = sel => [...gd.querySelectorAll(sel)].map(e => e.textContent);
  return {
    traces: gd.data.map(t => ({type: t.type, x: t.x || [], y: t.y || [], z: t.z || []})),
    xtitle: text('.xtitle'), ytitle: text('.ytitle'),
    filled: gd.querySelectorAll('.contourlayer g.contour path').length,
    points: gd.querySelectorAll('.scatterlayer .point').length,
  };
}"""


def test_the_study_has_its_trials(study: optuna.Study) -> None:
    trials = study.get_trials()
    assert [t.number for t in trials] == list(range(N_TRIALS))
    assert {t.state for t in trials} == {optuna.trial.TrialState.COMPLETE}
    assert len({t.value for t in trials}) > 1, [t.value for t in trials]  # not all alike


def test_the_trial_table_shows_exactly_the_study_trials(
    study: optuna.Study, dashboard: str, study_page: str, browser, shots: Path
) -> None:
    page = open_page(
        browser, dashboard, f"{study_page}/smartSelection", shots, "1-trial-table", "Number"
    )
    wait_for(lambda: page.evaluate(TRIAL_TABLE) is not None, 60, "the trial table")
    table = page.evaluate(TRIAL_TABLE)
    page.locator("table").filter(has_text="Number").last.screenshot(
        path=str(shots / "1-trial-table-rows.png")
    )
    head = table["head"]
    assert head[:3] == ["Number", "State", "Value"], head
    columns = [head.index(f"Param {axis}") for axis in AXES]
    # a value as JavaScript prints a float (the shortest text that reads back as the same float:
    # 0.0704... as repr() prints it, 0.0 as "0"), read back exactly
    shown = [
        (int(row[0]), row[1], float(row[2]), *(int(row[i]) for i in columns))
        for row in table["rows"]
    ]
    expected = [
        (t.number, "Complete", t.value, *(t.params[a] for a in AXES)) for t in study.get_trials()
    ]
    assert sorted(shown) == sorted(expected)
    page.close()


def test_the_analytics_tab_draws_the_contour_of_batch_size_and_epochs(
    study: optuna.Study, dashboard: str, study_page: str, browser, shots: Path
) -> None:
    page = open_page(browser, dashboard, f"{study_page}/analytics", shots, "2-loading", "Contour")
    page.locator("#graph-contour .contourlayer g.contour").first.wait_for()
    page.wait_for_timeout(1000)  # plotly draws after its element exists
    page.locator("#graph-contour").screenshot(path=str(shots / "2-contour.png"))
    contour = page.evaluate(CONTOUR)
    assert contour is not None, "no #graph-contour plot"
    assert contour["xtitle"] == [AXES[0]] and contour["ytitle"] == [AXES[1]], contour
    assert contour["filled"] > 0, contour  # the filled contour levels, drawn
    (surface,) = [t for t in contour["traces"] if t["type"] == "contour"]
    assert len({v for row in surface["z"] for v in row if v is not None}) > 1  # not flat
    markers = [t for t in contour["traces"] if t["type"] == "scatter"]
    points = sorted((x, y) for t in markers for x, y in zip(t["x"], t["y"], strict=True))
    trials = sorted(tuple(t.params[a] for a in AXES) for t in study.get_trials())
    assert points == trials  # one marker per trial, at its batch size and epochs
    assert contour["points"] >= len(trials)
    page.close()


def test_storage_overrides_the_default_and_a_bad_one_stops_in_one_line(tmp_path: Path) -> None:
    """``STORAGE=`` goes through the sweeps' rule (:func:`adapt.sweeps.studies.resolve_storage`)
    before any server starts."""
    missing = tmp_path / "no-such-folder" / "optuna.db"
    done = subprocess.run(
        make_dashboard(free_port(), f"sqlite:///{missing}"),
        env={**os.environ, "HOME": str(tmp_path)},
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode != 0
    (line,) = [x for x in done.stderr.splitlines() if not x.startswith("make")]
    assert f"folder {missing.parent} does not exist" in line, done.stderr
