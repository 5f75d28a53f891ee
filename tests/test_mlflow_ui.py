"""The MLflow UI as a reviewer sees it, in a real headless browser: Debian's chromium driven by
Playwright (``.ci/run`` installs it), on a real ``mlflow ui`` over a store filled by real runs (a
2-run CLI command and a 3-trial sweep). Screenshots of every page are kept in the test's
temporary folder (``<basetemp>/mlflow-ui*/``)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from mlflow.tracking import MlflowClient

from adapt.local_servers import free_port
from adapt.run import tracking
from tests.helpers import open_page, serving
from tests.test_sweep import TINY

pytestmark = pytest.mark.slow

CLI_RUN = ["env=deepsea", "n=3", "total_timesteps=600", "progress=false"]
SWEEP_STUDY = "fig4_15/adapt-consistent/deepsea-n3"


class Store:
    """A throw-away store (MLflow, Optuna, contours) filled by real runs."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.uri = f"sqlite:///{folder / 'mlflow.db'}"
        self.env = {
            **os.environ,
            "MLFLOW_TRACKING_URI": self.uri,
            "ADAPT_HOME": str(folder),
            "ADAPT_SWEEP_STORAGE": f"sqlite:///{folder / 'optuna.db'}",
            "MLFLOW_DISABLE_TELEMETRY": "true",
        }

    def train(self, *args: str) -> None:
        subprocess.run(
            [sys.executable, "-m", "adapt.train", *args],
            cwd=self.folder,
            env=self.env,
            check=True,
            capture_output=True,
            timeout=600,
        )

    def experiment_id(self, name: str) -> str:
        found = MlflowClient(self.uri).get_experiment_by_name(name)
        assert found is not None, f"no experiment {name!r}"
        return found.experiment_id

    def runs(self, name: str, role: str | None = None) -> list:
        query = f"tags.`sweep.role` = '{role}'" if role else ""
        return MlflowClient(self.uri).search_runs([self.experiment_id(name)], query)


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> Store:
    """Two seeds of one plain CLI command (experiment ``adapt/deepsea``, the default) and a
    3-trial sweep of 2 seeds each (tests/test_sweep.py's tiny Deep Sea sweep, ``fig4_15``)."""
    store = Store(tmp_path_factory.mktemp("mlflow-ui-store"))
    store.train("--multirun", "seed=0,1", *CLI_RUN, f"hydra.sweep.dir={store.folder / 'cli'}")
    store.train(
        "--multirun",
        *TINY,
        "hydra.sweeper.n_trials=3",
        "sweep.seeds=2",
        f"hydra.sweep.dir={store.folder / 'sweep'}",
    )
    return store


@pytest.fixture(scope="module")
def ui(store: Store) -> Iterator[str]:
    """``mlflow ui`` of the store on a free local port; its address."""
    port = free_port()
    mlflow = str(Path(sys.executable).with_name("mlflow"))
    command = [mlflow, "ui", "--backend-store-uri", store.uri, "--host", "127.0.0.1"]
    command += ["--port", str(port), "--workers", "1"]
    address = f"http://127.0.0.1:{port}"
    log = store.folder / "ui.log"
    with serving(command, log, store.env, f"{address}/health", cwd=store.folder):
        yield address


def _headers(page) -> list[str]:  # noqa: ANN001
    return [h.strip() for h in page.locator("[role=columnheader]").all_inner_texts()]


#: the text of a table row, whose cells the grid splits over its pinned and scrolled parts
#: (elements of the same ``row-index``)
ROW_TEXT = """name => {
  const first = [...document.querySelectorAll('[row-index]')].find(e => e.innerText.includes(name));
  if (!first) return null;
  const index = first.getAttribute('row-index');
  return [...document.querySelectorAll(`[row-index="${index}"]`)].map(e => e.innerText).join(' ');
}"""


def _row(page, name: str) -> str:  # noqa: ANN001
    text = page.evaluate(ROW_TEXT, name)
    assert text is not None, f"no table row shows {name!r}"
    return text


def wait_for_genai_overview(page) -> None:  # noqa: ANN001
    """The GenAI overview: its URL (MLflow 3.18 names the workflow type in it) and its first
    panel (3.16 drew latency charts there, 3.18 a "send your first trace" guide)."""
    page.wait_for_url("**/overview**")
    if "workflowType=" in page.url:
        assert "workflowType=genai" in page.url, page.url
    page.get_by_text(re.compile(r"^(Latency|Send your first trace.*)$")).first.wait_for()


def test_default_experiment_is_one_per_env(store: Store) -> None:
    names = {e.name for e in MlflowClient(store.uri).search_experiments()}
    assert {"adapt/deepsea", "fig4_15"} <= names and "adapt" not in names


def test_a_fresh_browser_without_the_workflow_query_opens_the_genai_overview(
    store: Store, ui: str, browser, shots: Path
) -> None:
    """What MLflow (3.16.1 to 3.18.2) does with the experiment kind tag alone
    (tracking.EXPERIMENT_KIND): the workflow type of a fresh browser (GenAI) wins, hence
    tracking.WORKFLOW_QUERY."""
    experiment = store.experiment_id("adapt/deepsea")
    page = open_page(browser, ui, f"#/experiments/{experiment}", shots, "0-no-query", "Overview")
    wait_for_genai_overview(page)
    page.wait_for_timeout(2000)
    page.screenshot(path=str(shots / "0-no-query.png"))
    page.close()


def test_the_printed_page_opens_on_the_training_runs_with_the_metric_columns(
    store: Store, ui: str, browser, shots: Path
) -> None:
    experiment = store.experiment_id("adapt/deepsea")
    page = open_page(
        browser,
        ui,
        tracking.experiment_page(experiment),
        shots,
        "1-runs",
        "adapt-consistent/deepsea-n3/seed1",
    )
    assert "/overview" not in page.url and f"/experiments/{experiment}/runs" in page.url
    headers = _headers(page)  # the saved view's columns (no run here has an objective)
    for column in ("eval/return", "eval/exact_return", "eval/optimal_return", "label", "seed"):
        assert column in headers, headers
    (run,) = [r for r in store.runs("adapt/deepsea") if r.data.tags["seed"] == "0"]
    row = _row(page, run.info.run_name)
    for key in ("eval/return", "eval/exact_return", "eval/optimal_return"):
        assert repr(run.data.metrics[key]) in row.split(), (key, row)
    page.close()


def test_sweep_trials_show_their_seed_means_beside_the_objective(
    store: Store, ui: str, browser, shots: Path
) -> None:
    trials = store.runs("fig4_15", "trial")
    assert len(trials) == 3
    first = next(t for t in trials if t.data.tags["optuna.trial"] == "0")
    name = first.info.run_name  # t0 b<batch size> e<epochs>
    assert name == (
        f"t0 b{first.data.params['algorithm.batch_size']} e{first.data.params['algorithm.epochs']}"
    )
    page = open_page(
        browser,
        ui,
        tracking.experiment_page(store.experiment_id("fig4_15"), "adapt-trials"),
        shots,
        "2-trials",
        name,
    )
    headers = _headers(page)
    for column in ("eval/return", "eval/exact_return", "eval/optimal_return", "objective"):
        assert column in headers, headers
    assert {"algorithm.batch_size", "algorithm.epochs"} <= set(headers), headers
    row = _row(page, name)
    metrics = first.data.metrics
    assert {"eval/return", "eval/exact_return", "eval/optimal_return"} <= set(metrics)
    cells = row.split()
    for key in ("eval/return", "eval/exact_return", "eval/optimal_return", "objective"):
        assert repr(metrics[key]) in cells, (key, row)  # the logged value, digit for digit
    page.close()


def test_the_parent_run_shows_the_interactive_contour(
    store: Store, ui: str, browser, shots: Path
) -> None:
    (parent,) = store.runs("fig4_15", "parent")
    html = SWEEP_STUDY.replace("/", "__") + ".html"
    listed = {a.path for a in MlflowClient(store.uri).list_artifacts(parent.info.run_id)}
    assert html in listed and html.replace(".html", ".png") in listed
    experiment = store.experiment_id("fig4_15")
    page = open_page(
        browser,
        ui,
        f"#/experiments/{experiment}/runs/{parent.info.run_id}/artifacts/{html}"
        f"?{tracking.WORKFLOW_QUERY}",
        shots,
        "3-contour-loading",
        html,
    )
    plot = page.frame_locator("iframe").first.locator(".js-plotly-plot")
    plot.wait_for()
    page.wait_for_timeout(1000)  # plotly draws after its element exists
    page.screenshot(path=str(shots / "3-contour.png"))
    assert plot.locator(".contour, .contourlayer").count() > 0
    page.close()


def test_the_sidebar_choice_model_training_is_kept_for_plain_links(
    store: Store, ui: str, browser, shots: Path
) -> None:
    """Runs after the pages above (it changes the profile): choosing *Model training* in the
    sidebar once (the browser's local storage) opens plain experiment links on their runs."""
    experiment = store.experiment_id("adapt/deepsea")
    page = open_page(
        browser, ui, f"#/experiments/{experiment}", shots, "4-before-choice", "Overview"
    )
    wait_for_genai_overview(page)
    got_it = page.get_by_role("button", name="Got it")  # the overview's first-visit popover
    if got_it.count():
        got_it.first.click()
    page.keyboard.press("Escape")
    page.get_by_text("Model training", exact=True).first.click()
    page.wait_for_url("**/runs**")
    page.close()
    page = open_page(
        browser, ui, f"#/experiments/{experiment}", shots, "4-after-choice", "adapt/deepsea"
    )
    page.wait_for_url("**/runs**")
    assert "/overview" not in page.url
    page.get_by_text("adapt-consistent/deepsea-n3/seed0", exact=True).first.wait_for()
    page.screenshot(path=str(shots / "4-after-choice.png"))
    page.close()


def test_screenshots_are_kept(shots: Path, store: Store, ui: str, browser) -> None:  # noqa: ARG001
    """Runs last: every page above left its screenshot (for a person to look at)."""
    taken = sorted(p.name for p in shots.glob("*.png"))
    assert {"0-no-query.png", "1-runs.png", "2-trials.png", "3-contour.png"} <= set(taken), taken
    if os.environ.get("ADAPT_UI_SHOTS"):  # a copy outside pytest's rotating basetemp
        target = Path(os.environ["ADAPT_UI_SHOTS"])
        target.mkdir(parents=True, exist_ok=True)
        for png in shots.glob("*.png"):
            shutil.copy(png, target / png.name)
