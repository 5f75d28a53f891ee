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

    def scored(tables, folder):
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
    assert len([t for t in read if "rlberry_" in t]) == 4


# --- end to end: two figures through dvc repro ------------------------------------------------


def _copy_project(destination: Path) -> None:
    listed = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split("\0")
    skip = ("results/", "figures/", "reports/", "dvc.lock")
    for name in filter(None, listed):
        source = ROOT / name
        if name.startswith(skip) or not source.is_file():
            continue
        target = destination / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(source, target)


@pytest.mark.slow
def test_dvc_repro_of_two_figures_then_nothing(tmp_path: Path, monkeypatch) -> None:
    project = tmp_path / "project"
    _copy_project(project)
    params = project / "params.yaml"  # main may carry the full profile's outputs: run the smoke one
    text, count = re.subn(r"^profile: \w+$", "profile: smoke", params.read_text(), flags=re.M)
    assert count == 1
    params.write_text(text)
    env = {
        **os.environ,
        "ADAPT_PYTHON": sys.executable,
        "ADAPT_PIPELINE_JOBS": "2",
        "DVC_NO_ANALYTICS": "1",
        "MLFLOW_TRACKING_URI": f"sqlite:///{tmp_path / 'mlflow.db'}",
    }
    subprocess.run(["git", "init", "-q"], cwd=project, check=True)
    dvc = [sys.executable, "-m", "dvc", "repro", "plot@fig4_03", "plot@fig4_37"]
    done = subprocess.run(dvc, cwd=project, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    for name in ("fig4_03", "fig4_37"):
        assert (project / "figures" / f"{name}.png").stat().st_size > 10_000
        assert (project / "figures" / f"{name}.pdf").exists()
        assert (project / "results" / name / "summary.csv").exists()
    curves = export.read_curves("fig4_03", project / "results")
    assert curves["run_id"].nunique() == 12  # 2 sizes x (2 ADAPT objectives + Counting) x 2 seeds
    started = time.monotonic()
    again = subprocess.run(dvc, cwd=project, env=env, capture_output=True, text=True, timeout=120)
    assert again.returncode == 0
    assert "Running stage" not in again.stdout, again.stdout
    assert time.monotonic() - started < 30
    from adapt.run.tracking import experiment_runs

    monkeypatch.setenv("MLFLOW_TRACKING_URI", env["MLFLOW_TRACKING_URI"])
    figures = experiment_runs("figures")
    assert sorted(r["tags"]["figure"] for r in figures) == ["fig4_03", "fig4_37"]
    assert int(figures[0]["tags"]["source_run_count"]) > 0


def _stages_run(output: str) -> set[str]:
    return set(re.findall(r"Running stage '([^']+)'", output))


@pytest.mark.slow
def test_a_fresh_clone_redraws_from_the_committed_tables_running_no_experiment(
    tmp_path: Path, monkeypatch
) -> None:
    """A project whose run stage is done (its committed curves.csv.gz recorded in dvc.lock),
    cloned: the clone's ``dvc repro`` of the figure unpacks and summarises the table and draws,
    runs no run stage and needs no MLflow store; ``dvc status`` is clean afterwards."""
    project = tmp_path / "project"
    _copy_project(project)
    params = project / "params.yaml"
    text, count = re.subn(r"^profile: \w+$", "profile: smoke", params.read_text(), flags=re.M)
    assert count == 1
    params.write_text(text)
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
    env = {
        **os.environ,
        "ADAPT_PYTHON": sys.executable,
        "DVC_NO_ANALYTICS": "1",
        "MLFLOW_TRACKING_URI": f"sqlite:///{tmp_path / 'mlflow.db'}",
    }
    git = ["git", "-c", "user.name=test", "-c", "user.email=test@example.org"]
    dvc = [sys.executable, "-m", "dvc"]

    def call(command: list[str], cwd: Path, environment: dict) -> str:
        done = subprocess.run(
            command, cwd=cwd, env=environment, capture_output=True, text=True, timeout=300
        )
        assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
        return done.stdout

    subprocess.run(["git", "init", "-q"], cwd=project, check=True)
    call([*dvc, "commit", "-f", "run@fig4_03"], project, env)  # the run stage is done
    assert _stages_run(call([*dvc, "repro", "plot@fig4_03"], project, env)) == {
        "tables@fig4_03",
        "plot@fig4_03",
    }
    subprocess.run([*git, "add", "-A"], cwd=project, check=True)
    subprocess.run([*git, "commit", "-qm", "outputs"], cwd=project, check=True)
    committed = call(["git", "ls-files"], project, env).split()
    assert {"results/fig4_03/curves.csv.gz", "results/fig4_03/summary.csv"} <= set(committed)
    assert "results/fig4_03/curves.csv" not in committed and "dvc.lock" in committed

    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "-q", str(project), str(clone)], check=True)
    empty = {**env, "MLFLOW_TRACKING_URI": f"sqlite:///{tmp_path / 'empty.db'}"}
    (clone / "figures" / "fig4_03.png").unlink()
    status = call([*dvc, "status", "--with-deps", "plot@fig4_03"], clone, empty)
    assert "tables@fig4_03" in status and "plot@fig4_03" in status, status
    assert "run@" not in status, status  # the run stage is up to date on the clone
    expected = {"tables@fig4_03", "plot@fig4_03"}
    assert _stages_run(call([*dvc, "repro", "plot@fig4_03"], clone, empty)) == expected
    assert (clone / "figures" / "fig4_03.png").stat().st_size > 10_000
    assert "up to date" in call([*dvc, "status", "plot@fig4_03"], clone, empty)
    from adapt.run.tracking import experiment_runs

    monkeypatch.setenv("MLFLOW_TRACKING_URI", empty["MLFLOW_TRACKING_URI"])
    assert experiment_runs("fig4_03") == []  # no experiment ran
    assert [r["tags"]["figure"] for r in experiment_runs("figures")] == ["fig4_03"]
