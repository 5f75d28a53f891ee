"""dvc.yaml: what each stage depends on, and `dvc repro` end to end in a copy of the project."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pipelines import export
from tests.synthetic import history, record

ROOT = Path(__file__).resolve().parents[1]


def _imports(name: str, module_level_only: bool) -> list[str]:
    import ast

    tree = ast.parse((ROOT / f"{name.replace('.', '/')}.py").read_text())
    out: list[str] = []
    for node in tree.body if module_level_only else ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            out.append(node.module)
        elif isinstance(node, ast.Import):
            out += [alias.name for alias in node.names]
    return [n for n in out if n.startswith("pipelines.")]


def _pipelines_imports(module: str) -> set[str]:
    """The ``pipelines`` modules a stage running ``module`` executes: what ``module`` imports
    anywhere (function-level too), and what those import when they are imported (module
    level), at any depth."""
    seen: set[str] = set()
    todo = [module]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        todo += _imports(name, module_level_only=name != module)
    return seen


#: the experiment stages: keyed to their jobs' configs and results version, never to code
EXPERIMENT_STAGES = ("run", "sweep", "episodes")
CODE = ("adapt/", "pipelines/", "hydra_plugins")


def _stages() -> dict:
    import yaml

    return yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]


def test_every_stage_depends_on_the_pipeline_code_it_runs() -> None:
    """Each stage but the experiment ones depends on every pipelines module it executes; the
    experiment stages depend on no code at all (a change of behaviour bumps the results version,
    which changes their index entries: CONTRIBUTING.md)."""
    stages = _stages()
    assert set(EXPERIMENT_STAGES) < set(stages) and "index" in stages
    for name, stage in stages.items():
        stage = stage.get("do", stage)
        module = stage["cmd"].split(" -m ")[1].split()[0]
        deps = stage.get("deps", [])
        if name in EXPERIMENT_STAGES:
            assert not [d for d in deps if d.startswith(CODE)], f"{name} depends on code: {deps}"
            continue
        assert "pipelines/py" in deps, name
        needed = {f"{m.replace('.', '/')}.py" for m in _pipelines_imports(module)}
        missing = needed - set(deps)
        assert not missing, f"stage {name} runs {module} but does not depend on {sorted(missing)}"


def test_the_bsuite_stage_scores_every_episode_table_it_depends_on(monkeypatch) -> None:
    """Its command reads the default tables of ``pipelines.bsuite``: every episode table of
    results/episodes/ (the folder is a dep; each is an ``episodes@`` stage's output) and
    rlberry's tables, each of them a dep."""
    import pandas as pd

    from pipelines import bsuite
    from pipelines.index import load_index

    stage = _stages()["bsuite"]
    assert stage["cmd"].split()[-1] == "pipelines.bsuite"  # no table arguments: its defaults
    read: list = []

    def scored(tables, folder, *args, **kwargs):
        read.extend(tables)
        return {"scores": pd.DataFrame({"agent": ["a"], "score": [1.0]})}

    monkeypatch.setattr(bsuite, "export", scored)
    assert bsuite.main([]) == 0
    read = [str(path.relative_to(ROOT)) for path in read]
    deps = set(stage["deps"])
    folders = {d for d in deps if (ROOT / d).is_dir()}
    assert folders == {"results/episodes"}
    not_deps = [t for t in read if t not in deps and t.rsplit("/", 1)[0] not in folders]
    assert not_deps == [], "tables the command reads but the stage does not track"
    unread = [d for d in deps if d.endswith(".csv.gz") and d not in read]
    assert unread == [], "tables the stage tracks but the command does not read"
    episodes = _stages()["episodes"]["do"]["outs"]
    (written,) = [next(iter(out)) if isinstance(out, dict) else out for out in episodes]
    assert written == "results/episodes/${item}.csv.gz"
    groups = load_index()["episode_groups"]
    assert sorted(t for t in read if t.startswith("results/episodes/")) == sorted(
        f"results/episodes/{group}.csv.gz" for group in groups
    ), "the folder holds exactly the episode groups' tables"
    # deep_sea: UCBVI and PSRL, each also cut, and UCBVI tuned; deep_sea_stochastic: UCBVI tuned
    assert len([t for t in read if "rlberry_" in t]) == 6


#: what is not a source file: the pipeline's outputs, the lock, the README (its tables of
#: results name groups as they report them) and the tests (which pick groups to test)
#: outputs (what the pipeline and `python -m benchmarks` write), the tests and the README
NOT_SOURCES = (
    "results/",
    "figures/",
    "reports/",
    "tests/",
    "dvc.lock",
    "README.md",
    "docs/",  # the docs site: README's reference pages
    "benchmarks/results.md",
)


def test_a_run_groups_name_appears_in_exactly_one_source_file() -> None:
    """A run group is one file: its preset. Its name (whole word) appears in no other source
    file of the checkout (code, configs, the Makefile, CONTRIBUTING.md and every other document
    but the README; git's files outside :data:`NOT_SOURCES`), so that adding, renaming or
    removing a group is an edit of one file."""
    from pipelines.index import load_index

    index = load_index()
    groups = sorted({*index["run_groups"], *index["contours"]})
    listed = subprocess.run(
        ["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.split("\0")
    texts = {}
    for name in filter(None, listed):
        path = ROOT / name
        if name.startswith(NOT_SOURCES) or not path.is_file():
            continue
        data = path.read_bytes()
        if b"\0" not in data:  # text files only
            texts[name] = data.decode(errors="replace")
    assert "CONTRIBUTING.md" in texts and "Makefile" in texts and "dvc.yaml" in texts
    elsewhere = {}
    for group in groups:
        word = re.compile(rf"\b{re.escape(group)}\b")
        files = sorted(name for name, text in texts.items() if word.search(text))
        own = f"adapt/conf/experiment/{group}.yaml"
        assert own in files, f"{group}: its preset does not name it"
        if files != [own]:
            elsewhere[group] = [f for f in files if f != own]
    assert not elsewhere, "run groups named outside their preset:\n" + "\n".join(
        f"  {group}: {', '.join(files)}" for group, files in elsewhere.items()
    )


# --- end to end, in copies of the project: dvc repro, dvc status ------------------------------

#: the checkout's outputs, left out of a copy (but results/index.yaml, which dvc.yaml reads)
OUTPUTS = ("results/", "figures/", "reports/", "dvc.lock")
INDEX = "results/index.yaml"


def _copy_project(destination: Path, outputs: bool = False) -> None:
    """The checkout's files (tracked, and untracked but not ignored) into ``destination``;
    without its outputs (:data:`OUTPUTS`) unless ``outputs``."""
    listed = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split("\0")
    for name in filter(None, listed):
        source = ROOT / name
        if (not outputs and name.startswith(OUTPUTS) and name != INDEX) or not source.is_file():
            continue
        target = destination / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(source, target)
    subprocess.run(["git", "init", "-q"], cwd=destination, check=True)


def _environment(tmp_path: Path) -> dict[str, str]:
    """A copy's commands: this Python, two jobs, a throw-away MLflow store and ADAPT_HOME."""
    home = tmp_path / "home"
    home.mkdir(exist_ok=True)
    return {
        **os.environ,
        "ADAPT_PYTHON": sys.executable,
        "ADAPT_PIPELINE_JOBS": "2",
        "ADAPT_HOME": str(home),
        "ADAPT_SWEEP_STORAGE": f"sqlite:///{home / 'optuna.db'}",
        "DVC_NO_ANALYTICS": "1",
        "MLFLOW_DISABLE_TELEMETRY": "true",
        "MLFLOW_TRACKING_URI": f"sqlite:///{tmp_path / 'mlflow.db'}",
    }


def _call(command: list[str], cwd: Path, env: dict, timeout: float = 300, fails: bool = False):
    """Run ``command``; it must succeed (or fail, with ``fails``)."""
    done = subprocess.run(
        command, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
    )
    assert (done.returncode != 0) == fails, done.stdout[-3000:] + done.stderr[-3000:]
    return done


DVC = [sys.executable, "-m", "dvc"]


def _stages_run(output: str) -> set[str]:
    return set(re.findall(r"Running stage '([^']+)'", output))


def _smoke_project(tmp_path: Path, index: str) -> tuple[Path, dict[str, str]]:
    """A copy of the project without outputs on the smoke profile, its index stage done."""
    project = tmp_path / "project"
    _copy_project(project)
    params = project / "params.yaml"  # main may carry the full profile's outputs: run the smoke one
    text, count = re.subn(r"^profile: \w+$", "profile: smoke", params.read_text(), flags=re.M)
    assert count == 1
    params.write_text(text)
    (project / INDEX).write_text(index)
    env = _environment(tmp_path)
    _call([*DVC, "commit", "-f", "-q", "index"], project, env)
    return project, env


@pytest.mark.slow
def test_dvc_repro_of_two_figures_then_nothing(tmp_path: Path, monkeypatch, smoke_index) -> None:
    project, env = _smoke_project(tmp_path, smoke_index)
    groups = ("fig4_03", "fig4_37")
    dvc = [*DVC, "repro", *(f"{stage}@{group}" for stage in ("tables", "plot") for group in groups)]
    done = _call(dvc, project, env, timeout=900)
    stages = {f"{stage}@{group}" for stage in ("run", "tables", "plot") for group in groups}
    assert _stages_run(done.stdout) == stages  # not the index: it is done
    for name in ("fig4_03", "fig4_37"):
        assert (project / "figures" / f"{name}.png").stat().st_size > 10_000
        assert (project / "figures" / f"{name}.pdf").exists()
        assert (project / "results" / name / "summary.csv").exists()
    curves = export.read_curves("fig4_03", project / "results")
    assert curves["run_id"].nunique() == 12  # 2 sizes x (2 ADAPT objectives + Counting) x 2 seeds
    started = time.monotonic()
    again = _call(dvc, project, env, timeout=120)
    assert "Running stage" not in again.stdout, again.stdout
    assert time.monotonic() - started < 30
    from adapt.run.tracking import experiment_runs

    monkeypatch.setenv("MLFLOW_TRACKING_URI", env["MLFLOW_TRACKING_URI"])
    figures = experiment_runs("figures")
    assert sorted(r["tags"]["figure"] for r in figures) == ["fig4_03", "fig4_37"]
    assert int(figures[0]["tags"]["source_run_count"]) > 0


@pytest.mark.slow
def test_a_fresh_clone_redraws_from_the_committed_tables_running_no_experiment(
    tmp_path: Path, monkeypatch, smoke_index
) -> None:
    """A project whose run stage is done (its committed curves.csv.gz recorded in dvc.lock),
    cloned: the clone's ``dvc repro`` of the figure draws it from the committed tables, runs no
    run stage (and no index, no tables stage) and needs no MLflow store; ``dvc status`` is clean
    afterwards."""
    project, env = _smoke_project(tmp_path, smoke_index)
    records, histories = [], {}
    for steps in ("800", "10000"):
        for label, objective in (
            ("adapt", "consistent"),
            ("adapt", "printed"),
            ("counting", "None"),
        ):
            for seed in (0, 1):
                run_id = f"{label}-{objective}-{steps}-{seed}"
                records.append(record(run_id, seed, label, objective, total_timesteps=steps))
                histories[run_id] = history([0.0, 0.3 + 0.1 * seed, 0.5])
    export.write_curves(
        export.curves_table("fig4_03", records, histories), project / "results" / "fig4_03"
    )
    git = ["git", "-c", "user.name=test", "-c", "user.email=test@example.org"]
    _call([*DVC, "commit", "-f", "run@fig4_03"], project, env)  # the run stage is done
    done = _call([*DVC, "repro", "tables@fig4_03", "plot@fig4_03"], project, env)
    assert _stages_run(done.stdout) == {"tables@fig4_03", "plot@fig4_03"}
    subprocess.run([*git, "add", "-A"], cwd=project, check=True)
    subprocess.run([*git, "commit", "-qm", "outputs"], cwd=project, check=True)
    committed = _call(["git", "ls-files"], project, env).stdout.split()
    assert {"results/fig4_03/curves.csv.gz", "results/fig4_03/summary.csv", INDEX} <= set(committed)
    assert "results/fig4_03/curves.csv" not in committed and "dvc.lock" in committed

    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "-q", str(project), str(clone)], check=True)
    empty = {**env, "MLFLOW_TRACKING_URI": f"sqlite:///{tmp_path / 'empty.db'}"}
    (clone / "figures" / "fig4_03.png").unlink()
    status = _call([*DVC, "status", "--with-deps", "plot@fig4_03"], clone, empty).stdout
    assert "plot@fig4_03" in status, status
    assert "run@" not in status and "tables@" not in status and "index" not in status, status
    done = _call([*DVC, "repro", "plot@fig4_03"], clone, empty)
    assert _stages_run(done.stdout) == {"plot@fig4_03"}
    assert (clone / "figures" / "fig4_03.png").stat().st_size > 10_000
    assert "up to date" in _call([*DVC, "status", "plot@fig4_03"], clone, empty).stdout
    from adapt.run.tracking import experiment_runs

    monkeypatch.setenv("MLFLOW_TRACKING_URI", empty["MLFLOW_TRACKING_URI"])
    assert experiment_runs("fig4_03") == []  # no experiment ran
    assert [r["tags"]["figure"] for r in experiment_runs("figures")] == ["fig4_03"]


#: a new run group, one file: Counting on Frozen Lake, 2 seeds of 400 steps (seconds)
NEW_GROUP = """\
# @package _global_
# A run group of tests/test_dvc.py: Counting on Frozen Lake, exploitation-only, two seeds.
defaults:
  - override /env: frozenlake
  - override /features: onehot
  - override /optimizer: adam

experiment_name: new_group
total_timesteps: 400
algorithm:
  offline: true
  epochs: 20
eval:
  every_epochs: 5
  episodes: 5

hydra:
  sweeper:
    params:
      seed: range(2)

pipeline:
  sweeps:
  - algorithm=counting
  smoke: ''
  full: ''
  figures:
    new_figure:
      title: 'Figure T.1: a new run group'
      xlabel: Epochs
"""


@pytest.mark.slow
def test_a_new_run_group_is_one_file_that_dvc_repro_runs_and_draws(
    tmp_path: Path, smoke_index
) -> None:
    """One new preset: the first ``dvc repro`` rewrites the index and asks for another (its
    foreach lists were read before); the second runs the group, writes its tables and draws its
    figure, and runs no other group's stage; a third runs nothing."""
    project, env = _smoke_project(tmp_path, smoke_index)
    (project / "adapt" / "conf" / "experiment" / "new_group.yaml").write_text(NEW_GROUP)
    first = _call([*DVC, "repro", "index"], project, env, timeout=900, fails=True)
    assert _stages_run(first.stdout) == {"index"}
    output = first.stdout + first.stderr
    assert "new groups: new_group" in output and "run `dvc repro` again" in output, output
    index = (project / INDEX).read_text()
    assert "- new_group\n" in index and "new_figure: new_group" in index
    targets = ["tables@new_group", "plot@new_figure"]  # its stages only, not every group's
    second = _call([*DVC, "repro", *targets], project, env, timeout=900)
    assert _stages_run(second.stdout) == {
        "index",
        "run@new_group",
        "tables@new_group",
        "plot@new_figure",
    }
    folder = project / "results" / "new_group"
    assert {p.name for p in folder.iterdir()} >= {"curves.csv.gz", "runs.csv", "summary.csv"}
    curves = export.read_curves("new_group", project / "results")
    assert curves["run_id"].nunique() == 2 and set(curves["label"]) == {"counting"}
    assert (project / "figures" / "new_figure.png").stat().st_size > 10_000
    assert (project / "figures" / "new_figure.pdf").exists()
    third = _call([*DVC, "repro", *targets], project, env, timeout=300)
    assert "Running stage" not in third.stdout, third.stdout


_GROUP_STATE = """
import json, sys
import adapt
from adapt.run.tracking import experiment_runs
from pipelines.index import _run_entry
from pipelines.run import match_runs
from pipelines.spec import GroupSpec

spec = GroupSpec.load(sys.argv[1], "smoke")
done = match_runs(spec.jobs, experiment_runs(sys.argv[1]))
print(json.dumps({
    "package": adapt.__file__,
    "jobs": {job.key: list(job.overrides) for job in spec.jobs},
    "entry": _run_entry(spec),
    "done": sorted(done),
}))
"""


def _experiment_stages_stale(project: Path, env: dict) -> set[str]:
    import json

    status = json.loads(_call([*DVC, "status", "--json"], project, env).stdout or "{}")
    return {stage for stage in status if stage.startswith(("run@", "sweep@", "episodes@"))}


@pytest.mark.slow
def test_a_comment_in_every_module_makes_no_experiment_stage_stale(tmp_path: Path) -> None:
    """A change of the code that keeps behaviour (here a comment appended to every module of
    the package) leaves every experiment stage up to date (``dvc status`` lists no more of them
    than before; the index rebuilt from the edited code is the committed one) and every job's
    run valid (the pipeline's matching finds the run made before the edit, re-running nothing).

    The copy's stages are first recorded as done (``dvc commit``) so that ``dvc status`` starts
    clean even where the checkout's dvc.lock lags behind dvc.yaml."""
    import json

    project = tmp_path / "project"
    _copy_project(project, outputs=True)
    env = _environment(tmp_path)

    def state() -> dict:
        script = [sys.executable, "-c", _GROUP_STATE, "fig4_03"]
        return json.loads(_call(script, project, env).stdout.splitlines()[-1])

    before = state()
    assert Path(before["package"]).is_relative_to(project)  # the copy's code, not the checkout's
    wanted = {"algorithm=counting", "total_timesteps=800", "seed=0"}  # the cheapest job
    ((key, overrides),) = [(k, o) for k, o in before["jobs"].items() if wanted <= set(o)]
    assert before["done"] == []
    run = [sys.executable, "-m", "adapt.train", *overrides, f"hydra.run.dir={tmp_path / 'out'}"]
    _call(run, project, env)  # one job of the group, run as its multirun would
    assert state()["done"] == [key]

    _call([*DVC, "commit", "-f", "-q"], project, env, timeout=600)
    stale = _experiment_stages_stale(project, env)
    modules = sorted((project / "adapt").rglob("*.py"))
    assert len(modules) > 30
    for module in modules:
        with module.open("a") as handle:
            handle.write("# a comment that changes no behaviour\n")
    after = _experiment_stages_stale(project, env)
    assert after <= stale == set(), after - stale
    edited = state()
    assert edited["jobs"] == before["jobs"] and edited["entry"] == before["entry"]
    assert edited["done"] == [key], "the run made before the edit is no longer the job's result"
    check = [sys.executable, "-m", "pipelines.index", "--check"]
    _call(check, project, env, timeout=900)  # the edited code derives the committed index
