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


def _pipelines_imports(module: str) -> set[str]:
    """The ``pipelines`` modules ``module`` imports, at any depth (function-level too)."""
    import ast

    seen: set[str] = set()
    todo = [module]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        tree = ast.parse((ROOT / f"{name.replace('.', '/')}.py").read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            todo += [n for n in names if n.startswith("pipelines.")]
    return seen


def test_every_stage_depends_on_the_pipeline_code_it_runs() -> None:
    import yaml

    stages = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    assert stages
    for name, stage in stages.items():
        stage = stage.get("do", stage)
        module = stage["cmd"].split(" -m ")[1].split()[0]
        needed = {f"{m.replace('.', '/')}.py" for m in _pipelines_imports(module)}
        missing = needed - set(stage["deps"])
        assert not missing, f"stage {name} runs {module} but does not depend on {sorted(missing)}"


def test_the_bsuite_stage_scores_every_episode_table_it_depends_on() -> None:
    """Its cmd names the tables by shell globs: each table of its deps must match one, and no
    file of the tree that a glob matches may be missing from deps (read, but not tracked)."""
    from fnmatch import fnmatch

    import yaml

    stage = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]["bsuite"]
    globs = [word for word in stage["cmd"].split() if word.endswith(".csv.gz")]
    tables = [dep for dep in stage["deps"] if dep.endswith(".csv.gz")]
    assert len(tables) >= 10 and len(globs) == 2
    assert [t for t in tables if not any(fnmatch(t, g) for g in globs)] == []
    assert [g for g in globs if not any(fnmatch(t, g) for t in tables)] == []
    found = {str(path.relative_to(ROOT)) for g in globs for path in ROOT.glob(g)}
    assert found - set(tables) == set(), "a table the cmd reads is not a dep"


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
