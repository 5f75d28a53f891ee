"""The DVC pipeline (pipelines/): statistics, export, planning and resuming runs, figures, claims.

The fast tests use small synthetic tables and hand-made numbers (every claim rule is shown to
be able to come out each way); the slow one reproduces two figures end to end with ``dvc repro``
in a copy of the project and checks that a second ``dvc repro`` does nothing.
"""

from __future__ import annotations

import gzip
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import matplotlib.text
import numpy as np
import pandas as pd
import pytest
from scipy import stats as scipy_stats

from adapt.run import names
from adapt.run.config import CONF_DIR
from pipelines import claims, export, plot, report, rules, run, spec
from pipelines.stats import (
    Estimate,
    area_under_curve,
    binomial_ci,
    curve_band,
    diff_ci,
    mean_ci,
    near_optimal_threshold,
)

ROOT = Path(__file__).resolve().parents[1]


# --- statistics -----------------------------------------------------------------------------


def test_mean_ci_brackets_the_mean_and_handles_degenerate_samples() -> None:
    estimate = mean_ci([1.0, 2.0, 3.0, 4.0, 10.0])
    assert estimate.low <= estimate.value <= estimate.high
    assert estimate.value == pytest.approx(4.0)
    assert mean_ci([2.0, 2.0, 2.0]) == Estimate(2.0, 2.0, 2.0, 3)
    single = mean_ci([5.0, np.nan])
    assert single.value == 5.0 and np.isnan(single.low) and single.n == 1
    assert mean_ci([]).n == 0
    assert mean_ci([1.0, 2.0, 3.0]) == mean_ci([1.0, 2.0, 3.0])  # fixed seed: reproducible


def test_binomial_ci_is_scipys_exact_interval() -> None:
    ci = scipy_stats.binomtest(6, 10).proportion_ci(0.95, method="exact")
    estimate = binomial_ci(6, 10)
    assert (estimate.value, estimate.low, estimate.high) == (0.6, ci.low, ci.high)
    assert binomial_ci(10, 10).high == 1.0 and binomial_ci(0, 10).low == 0.0


def test_diff_ci_and_curve_band() -> None:
    d = diff_ci([5.0, 6.0, 7.0, 6.0], [1.0, 2.0, 1.5, 2.5])
    assert d.low > 0 and d.value == pytest.approx(4.25)
    assert diff_ci([1.0, 1.0], [1.0, 1.0]) == Estimate(0.0, 0.0, 0.0, 2)
    data = np.array([[0.0, 1.0, 2.0], [0.0, 3.0, 2.5], [0.0, 2.0, 3.0]])
    mean, low, high = curve_band(data)
    assert mean.tolist() == pytest.approx([0.0, 2.0, 2.5])
    assert low[0] == high[0] == 0.0  # all seeds equal: a degenerate band
    assert np.all(low[1:] <= mean[1:]) and np.all(mean[1:] <= high[1:])
    assert np.isnan(curve_band(data[:1])[1]).all()


def test_area_under_curve_and_near_optimal_threshold() -> None:
    assert area_under_curve([0, 1, 2], [0.0, 1.0, 1.0]) == pytest.approx(0.75)
    assert area_under_curve([0, 10], [2.0, 2.0]) == 2.0
    assert near_optimal_threshold(0.99) == pytest.approx(0.891)
    assert near_optimal_threshold(-13.0) == pytest.approx(-14.3)


# --- synthetic tables -----------------------------------------------------------------------


def _record(
    run_id, seed, label="adapt", objective="consistent", offline=True, status="FINISHED", **extra
):
    params = {
        "seed": str(seed),
        "experiment_name": "g",
        "env.id": "FrozenLake-v1",
        "n": "4",
        "total_timesteps": "1000",
        "algorithm._target_": f"x.{label}",
        "algorithm.objective": objective,
        "algorithm.offline": str(offline),
        **extra,
    }
    return {"run_id": run_id, "status": status, "params": params, "tags": {"algorithm": label}}


def _history(values, optimum=1.0, objective=True):
    history = {
        "eval/exact_return": list(enumerate(values)),
        "eval/optimal_return": [(0, optimum)],
    }
    if objective:
        history["train/objective"] = [(i, v * 2) for i, v in enumerate(values)]
    return history


def synthetic_curves() -> pd.DataFrame:
    records = [
        _record("a0", 0, **{"optimizer.lr": "0.1"}),
        _record("a1", 1, **{"optimizer.lr": "0.1"}),
        _record("p0", 0, objective="printed", **{"optimizer.lr": "0.1"}),
        _record("p1", 1, objective="printed", **{"optimizer.lr": "0.1"}),
        _record("c0", 0, label="counting", objective="None", **{"optimizer.lr": "0.01"}),
    ]
    histories = {
        "a0": _history([0.0, 0.5, 0.95]),
        "a1": _history([0.0, 0.7, 1.0]),
        "p0": _history([0.0, 0.0, 0.0]),
        "p1": _history([0.0, 0.1, 0.2]),
        "c0": _history([0.0, 0.2, 0.4]),
    }
    return export.curves_table("g", records, histories)


def test_curves_table_is_tidy_with_the_varying_config_keys() -> None:
    curves = synthetic_curves()
    assert len(curves) == 5 * 3  # one row per run x step
    assert set(curves["label"]) == {"adapt-consistent", "adapt-printed", "counting"}
    assert {"optimizer.lr", "algorithm.objective", "env.id", "run_id", "step"} <= set(
        curves.columns
    )
    assert "experiment_name" not in curves.columns  # constant
    assert curves["optimal_return"].eq(1.0).all()
    assert curves.loc[curves["run_id"] == "a0", "train/objective"].tolist() == [0.0, 1.0, 1.9]


def test_online_runs_have_no_objective_column_values() -> None:
    records = [_record("o0", 0, offline=False)]
    curves = export.curves_table("g", records, {"o0": _history([0.0, 1.0])})
    assert curves["train/objective"].isna().all()


def test_runs_and_summary_tables() -> None:
    runs = export.runs_table(synthetic_curves())
    row = runs.set_index("run_id").loc["a1"]
    assert row["final"] == 1.0 and bool(row["near_optimal"])
    assert row["auc"] == pytest.approx(area_under_curve([0, 1, 2], [0.0, 0.7, 1.0]))
    summary = export.summary_table(runs).set_index("label")
    assert summary.loc["adapt-consistent", "runs"] == 2
    assert summary.loc["adapt-consistent", "near_optimal"] == 2  # 0.95 and 1.0 >= 0.9
    assert summary.loc["adapt-printed", "near_optimal"] == 0
    assert summary.loc["adapt-consistent", "near_optimal_low"] == pytest.approx(
        binomial_ci(2, 2).low
    )


def test_write_and_read_tables_round_trip(tmp_path: Path) -> None:
    curves = synthetic_curves()
    paths = export.write_tables(curves, tmp_path / "g")
    assert {p.name for p in paths.values()} == {
        "curves.csv.gz",
        "curves.csv",
        "runs.csv",
        "summary.csv",
    }
    assert gzip.decompress(paths["packed"].read_bytes()) == paths["curves"].read_bytes()
    again = export.write_curves(curves, tmp_path / "again")
    assert again.read_bytes() == paths["packed"].read_bytes()  # no time stamp: the same bytes
    back = export.read_curves("g", tmp_path)
    assert len(back) == len(curves)
    assert back["optimizer.lr"].tolist() == curves["optimizer.lr"].tolist()
    assert back["eval/exact_return"].tolist() == pytest.approx(curves["eval/exact_return"].tolist())


def test_condition_columns_drop_keys_that_repeat_the_seed() -> None:
    records = [_record(f"r{s}", s, **{"features.seed": str(s)}) for s in range(2)]
    curves = export.curves_table("g", records, {f"r{s}": _history([0.0, 1.0]) for s in range(2)})
    assert "features.seed" in curves.columns
    assert "features.seed" not in export.condition_columns(curves)


# --- specs, matching, planning ----------------------------------------------------------------


def test_sweep_overrides_follow_the_basic_sweeper() -> None:
    jobs = spec.sweep_overrides(
        {"seed": "range(3)", "env": "a,b"}, ["experiment=x", "seed=0,1", "algorithm.lr=0.1"]
    )
    assert len(jobs) == 4  # the command line's seed=0,1 replaces the preset's range(3)
    assert ["seed=0", "env=a", "experiment=x", "algorithm.lr=0.1"] in jobs


def test_sweep_overrides_equal_the_basic_sweepers_old_output() -> None:
    """Literal output of ``BasicSweeper.split_arguments`` (hydra 1.3.8), which spec.py used."""
    jobs = spec.sweep_overrides(
        {"algorithm.batch_size": "choice(100,200)"},
        ["experiment=x", "seed=range(0,4,2)", "+extra=1", "~foo", "n=5,7", "a=1", "a=2,3"],
    )
    first = ["algorithm.batch_size=100", "experiment=x", "seed=0", "+extra=1", "~foo=null"]
    assert jobs[:3] == [[*first, "n=5", "a=2"], [*first, "n=5", "a=3"], [*first, "n=7", "a=2"]]
    assert len(jobs) == 16 and jobs[-1][0] == "algorithm.batch_size=200"
    assert jobs[-1][2:] == ["seed=2", "+extra=1", "~foo=null", "n=7", "a=3"]
    assert spec.sweep_overrides({}, ["a=1", "b=x,y", "a=2,3", "c='q r',\"s\""]) == [
        ["a=2", "b=x", "c='q r'"],
        ["a=2", "b=x", 'c="s"'],
        ["a=2", "b=y", "c='q r'"],
        ["a=2", "b=y", 'c="s"'],
        ["a=3", "b=x", "c='q r'"],
        ["a=3", "b=x", 'c="s"'],
        ["a=3", "b=y", "c='q r'"],
        ["a=3", "b=y", 'c="s"'],
    ]


def test_group_spec_from_params() -> None:
    params = {
        "profile": "smoke",
        "sweeps": {"fig4_03": ["algorithm=adapt algorithm.objective=printed,consistent"]},
        "smoke": {"fig4_03": "seed=0,1 algorithm.epochs=5"},
        "full": {"fig4_03": ""},
    }
    group = spec.GroupSpec.load("fig4_03", params=params)
    assert group.arguments(0) == [
        "experiment=fig4_03",
        "algorithm=adapt",
        "algorithm.objective=printed,consistent",
        "seed=0,1",
        "algorithm.epochs=5",
        "progress=false",
    ]
    assert spec.GroupSpec.load("fig4_03", "full", params).profile_overrides == []
    with pytest.raises(ValueError, match="profile"):
        spec.GroupSpec.load("fig4_03", "huge", params)


def test_expand_jobs_of_a_real_preset() -> None:
    jobs = spec.expand_jobs(
        "fig4_03", [["experiment=fig4_03", "seed=0,1", "total_timesteps=800", "algorithm.epochs=5"]]
    )
    assert len(jobs) == 2 and len({j.key for j in jobs}) == 2
    assert jobs[0].params["total_timesteps"] == "800" and jobs[0].params["algorithm.epochs"] == "5"
    assert jobs[1].seed == "1" and jobs[0].experiment_name == "fig4_03"


def _job(sweep, seed, extra="x=1"):
    params = {"seed": str(seed), "experiment_name": "g", "x": extra}
    return spec.Job(sweep, (f"seed={seed}", extra), params, spec.job_key(params))


def _run(job, status="FINISHED", code="abc", start=10, tags=None):
    tags = {"pipeline.code": code} if tags is None else tags
    return {
        "run_id": f"r{job.key}{status}{start}",
        "status": status,
        "start_time": start,
        "params": job.params,
        "tags": tags,
    }


def test_match_runs_uses_config_code_and_status() -> None:
    jobs = [_job(0, s) for s in range(5)]
    runs = [
        _run(jobs[0]),
        _run(jobs[1], code="old"),  # other code: not this job's result
        _run(jobs[2], status="KILLED"),  # interrupted: to be re-run
        _run(jobs[3], status="FAILED", tags={"pipeline.code": "abc", "error": "NumericalError: x"}),
        _run(jobs[4], tags={}, start=50),  # untagged, started after an attempt with this code
    ]
    attempts = [{"code": "old", "started_ms": 0}, {"code": "abc", "started_ms": 40}]
    chosen = run.match_runs(jobs, runs, "abc", attempts)
    assert set(chosen) == {jobs[0].key, jobs[3].key, jobs[4].key}
    failed_other = _run(jobs[2], status="FAILED", tags={"pipeline.code": "abc", "error": "OSError"})
    assert jobs[2].key not in run.match_runs(jobs, [failed_other], "abc", attempts)
    untagged_early = _run(jobs[4], tags={}, start=20)  # started during the "old" attempt
    assert run.match_runs(jobs, [untagged_early], "abc", attempts) == {}


def test_plan_commands_split_whole_sweeps_and_pin_partial_ones() -> None:
    class Spec:
        sweeps = [["a"], ["b"]]
        jobs = [_job(0, s, "x=1") for s in range(4)] + [_job(1, s, "x=2") for s in range(4)]

        def arguments(self, sweep):
            return ["experiment=g", *self.sweeps[sweep]]

    group = Spec()
    todo = group.jobs[:4] + group.jobs[6:]  # sweep 0 whole, sweep 1 partly done
    commands = run.plan_commands(group, todo, parallel=2)
    covered = sorted(j.key for c in commands for j in c.jobs)
    assert covered == sorted(j.key for j in todo)
    partial = [c for c in commands if c.sweep == 1]
    assert len(partial) == 1 and partial[0].arguments == ["x=2", "seed=2,3"]
    whole = [c for c in commands if c.sweep == 0]
    assert all(c.arguments[:2] == ["experiment=g", "a"] for c in whole)
    assert sum(len(c.jobs) for c in whole) == 4


_SLEEPING_COMMANDS = """
import os, sys, time
from pathlib import Path
from pipelines.run import run_commands

class Sleeper:  # a Command whose process writes its pid and sleeps
    sweep, jobs = 0, []
    def argv(self, output):
        code = f"import os, time; open({str(output) + '.pid'!r}, 'w').write(str(os.getpid()))"
        return [sys.executable, "-c", code + "; time.sleep(120)"]

folder = Path(sys.argv[1])
run_commands([Sleeper(), Sleeper()], 2, folder, print)
"""


def test_sigterm_stops_the_commands_of_a_stage(tmp_path: Path) -> None:
    """dvc, ``kill`` or a CI timeout send SIGTERM to the stage's process only: its commands must
    stop with it, not live on as orphans writing to MLflow and the studies."""
    stage = subprocess.Popen(
        [sys.executable, "-c", _SLEEPING_COMMANDS, str(tmp_path)],
        cwd=spec.PROJECT_ROOT,
        env={**os.environ, "PYTHONPATH": str(spec.PROJECT_ROOT)},
        stderr=subprocess.PIPE,
        text=True,
    )
    pidfiles = [tmp_path / "cmd0.pid", tmp_path / "cmd1.pid"]
    deadline = time.monotonic() + 60
    while not all(f.exists() and f.read_text() for f in pidfiles):
        assert stage.poll() is None and time.monotonic() < deadline, "commands did not start"
        time.sleep(0.1)
    children = [int(f.read_text()) for f in pidfiles]
    stage.terminate()
    _, stderr = stage.communicate(timeout=60)
    orphans = []
    for pid in children:
        try:
            os.kill(pid, signal.SIGKILL)
            orphans.append(pid)
        except ProcessLookupError:
            pass
    assert not orphans, f"commands {orphans} outlived their stage"
    assert "KeyboardInterrupt: signal 15" in stderr


def test_run_commands_restores_the_sigterm_handler(tmp_path: Path) -> None:
    class Quick:
        sweep, jobs = 0, []

        def argv(self, output):
            return [sys.executable, "-c", "pass"]

    before = signal.getsignal(signal.SIGTERM)
    assert run.run_commands([Quick()], 1, tmp_path, lambda message: None) == [0]
    assert signal.getsignal(signal.SIGTERM) is before


def test_code_fingerprint_follows_the_code_that_decides_results(tmp_path: Path) -> None:
    for folder in ("adapt", "hydra_plugins", "pipelines"):
        shutil.copytree(ROOT / folder, tmp_path / folder, ignore=shutil.ignore_patterns("conf"))
    shutil.copy2(ROOT / "pyproject.toml", tmp_path)
    sweep = run.RESULT_CODE + run.SWEEP_CODE
    before, sweep_before = run.code_fingerprint(tmp_path), run.code_fingerprint(tmp_path, sweep)
    for name in (
        "hydra_plugins/adapt_sweeper/_loop.py",
        "adapt/sweeps/contour.py",
        "adapt/run/tracking.py",
        "adapt/run/config.py",
        "pipelines/plot.py",
        "pipelines/claims.py",
    ):
        with (tmp_path / name).open("a") as handle:
            handle.write("# an orchestration edit\n")
    assert run.code_fingerprint(tmp_path) == before  # the runs stay valid
    with (tmp_path / "adapt" / "train.py").open("a") as handle:  # naming, trial loop, CLI
        handle.write("# an orchestration edit\n")
    assert run.code_fingerprint(tmp_path) == before
    assert run.code_fingerprint(tmp_path, sweep) != sweep_before  # new studies
    with (tmp_path / "adapt" / "algorithms" / "adapt.py").open("a") as handle:
        handle.write("# an algorithm edit\n")
    assert run.code_fingerprint(tmp_path) != before
    files = {str(p.relative_to(tmp_path)) for p in run.fingerprint_files(tmp_path)}
    assert "adapt/run/build.py" in files and "adapt/core/algorithms/adapt.py" in files
    assert not {f for f in files if f.startswith(("hydra_plugins", "pipelines"))}


def test_the_fingerprint_covers_every_core_module_a_run_imports() -> None:
    """Each adapt module that building and running every algorithm imports decides results,
    unless it only validates, names or tracks (a module left out would let a stale run pass)."""
    script = (
        "import importlib, sys, adapt.run.build\n"
        "for name in ('adapt', 'counting', 'reinforce', 'sb3'):\n"
        "    importlib.import_module('adapt.core.algorithms.' + name)\n"
        "print('\\n'.join(m.__file__ for n, m in sys.modules.items()\n"
        "                if n.startswith('adapt') and m.__file__))"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         check=True, cwd=ROOT).stdout
    imported = {str(Path(f).resolve().relative_to(ROOT)) for f in out.split()}
    not_results = {
        "adapt/__init__.py",
        "adapt/core/checks.py",
        "adapt/run/config.py",
        "adapt/run/tracking.py",
    }
    covered = {str(p.relative_to(ROOT)) for p in run.fingerprint_files(ROOT)}
    assert "adapt/core/exploration.py" in imported
    assert imported - not_results <= covered, imported - not_results - covered


def test_run_stages_depend_on_the_fingerprinted_code_and_the_configs_only() -> None:
    import yaml

    deps = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]["run"]["do"]["deps"]
    code = [d for d in deps if not d.startswith(("adapt/conf/", "pipelines/"))]
    assert code == list(run.RESULT_CODE)
    assert "adapt" not in deps and "hydra_plugins" not in deps


# --- figures ---------------------------------------------------------------------------------


def test_draw_a_figure_from_a_table(tmp_path: Path) -> None:
    figure_spec = plot.FigureSpec(
        "g", "Figure X", panels=("optimizer.lr",), xlabel="Epochs", success=True
    )
    fig = plot.draw(figure_spec, synthetic_curves(), note="smoke")
    texts = [t.get_text() for ax in fig.axes for t in ax.get_legend().get_texts()]
    assert "ADAPT (consistent J) (n=2; 2/2 end optimal)" in texts
    assert any(t.startswith("optimal") for t in texts)
    assert [ax.get_xlabel() for ax in fig.axes] == ["Epochs", "Epochs"]
    files = plot.save(fig, "figX", tmp_path)
    assert all(p.exists() and p.stat().st_size > 1000 for p in files)


def test_every_figure_spec_points_at_a_run_group() -> None:
    groups = set(spec.load_params()["sweeps"])
    assert {s.group for s in plot.FIGURE_SPECS.values()} <= groups
    assert plot.format_value("protocol.name", "text") == "text (bsuite Deep Sea, Algorithms 5/6)"
    assert plot.format_value("protocol.name", "thesis_code").startswith("thesis code")
    assert plot.natural_key("800") < plot.natural_key("10000")
    assert plot.natural_key("text", ["protocol.name"]) < plot.natural_key(
        "thesis_code", ["protocol.name"]
    )


def _deep_sea_record(run_id, seed, label, protocol, n=9):
    """A Deep Sea run of ``label`` (adapt-printed, counting, ppo…) under ``protocol``."""
    algorithm, _, objective = label.partition("-")
    env = "adapt/DeepSea-v0" if protocol == "text" else "adapt/DeepSeaThesisCode-v0"
    steps = 10_000 * (n if protocol == "text" else n - 1)
    extra = {"env.id": env, "n": str(n), "total_timesteps": str(steps), "protocol.name": protocol}
    return _record(run_id, seed, algorithm, objective or "None", offline=False, **extra)


def test_deep_sea_figures_draw_one_panel_per_protocol_in_episodes() -> None:
    """Both protocols' 10,000 episodes span the same x axis: N steps each under text, N − 1
    under the thesis code."""
    records, histories = [], {}
    for protocol, optimum in (("text", 0.99), ("thesis_code", 0.99111)):
        for seed in range(2):
            record = _deep_sea_record(f"{protocol}{seed}", seed, "adapt-printed", protocol)
            steps = int(record["params"]["total_timesteps"])
            records.append(record)
            histories[record["run_id"]] = {
                "eval/exact_return": [(0, 0.0), (steps // 2, 0.5), (steps, optimum)],
                "eval/optimal_return": [(0, optimum)],
            }
    curves = export.curves_table("fig4_27", records, histories)
    fig = plot.draw(plot.FIGURE_SPECS["fig4_27"], curves)
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in axes] == [
        names.protocol_captions()["text"],
        names.protocol_captions()["thesis_code"],
    ]
    for ax in axes:
        (line,) = [line for line in ax.get_lines() if line.get_linestyle() == "-"]
        assert line.get_xdata()[-1] == pytest.approx(10_000)
    texts = [t.get_text() for t in axes[1].get_legend().get_texts()]
    assert "ADAPT (printed J) (n=2; 2/2 end optimal)" in texts and "optimal (0.991)" in texts


def test_deep_sea_presets_sweep_the_protocol_with_10000_episodes_each() -> None:
    jobs = spec.expand_jobs("fig4_27", [["experiment=fig4_27", "algorithm=counting", "seed=0"]])
    by_protocol = {j.params["protocol.name"]: j.params for j in jobs}
    assert set(by_protocol) == {"text", "thesis_code"}
    assert by_protocol["text"]["env.id"] == "adapt/DeepSea-v0"
    assert by_protocol["text"]["total_timesteps"] == "90000"  # 10,000 episodes of N = 9 steps
    assert by_protocol["thesis_code"]["env.id"] == "adapt/DeepSeaThesisCode-v0"
    assert by_protocol["thesis_code"]["total_timesteps"] == "80000"  # of N − 1 steps
    for group in claims.DEEP_SEA_GROUPS:
        preset = (CONF_DIR / "experiment" / f"{group}.yaml").read_text()
        assert "randomize_actions" not in preset and "protocol: text,thesis_code" in preset


# --- claim rules: each can come out every way -------------------------------------------------


def _e(low, high, value=None, n=10):
    return Estimate((low + high) / 2 if value is None else value, low, high, n)


def test_better_rule() -> None:
    assert rules.ABOVE_ZERO.decide(_e(0.1, 0.5)) is True
    assert rules.ABOVE_ZERO.decide(_e(-0.5, -0.1)) is False
    assert rules.ABOVE_ZERO.decide(_e(0.0, 0.0)) is False  # equal is not better
    assert rules.ABOVE_ZERO.decide(_e(-0.1, 0.3)) is None
    assert rules.ABOVE_ZERO.decide(Estimate(1.0, np.nan, np.nan, 1)) is None
    assert rules.BELOW_ZERO.decide(_e(-0.5, -0.1)) is True
    assert rules.BELOW_ZERO.decide(_e(0.1, 0.5)) is False
    assert rules.BELOW_ZERO.decide(_e(0.0, 0.0)) is False  # equal is not worse
    assert rules.BELOW_ZERO.decide(_e(-0.1, 0.3)) is None
    assert rules.BELOW_ZERO.decide(Estimate(-1.0, np.nan, np.nan, 1)) is None


def test_near_optimal_rule() -> None:
    assert rules.NEAR_OPTIMUM.decide(_e(0.9, 0.99), 0.99) is True
    assert rules.NEAR_OPTIMUM.decide(_e(0.1, 0.5), 0.99) is False
    assert rules.NEAR_OPTIMUM.decide(_e(0.5, 0.95), 0.99) is None
    assert rules.NEAR_OPTIMUM.decide(_e(-14.0, -13.0), -13.0) is True  # negative optimum
    assert rules.FAILS.decide(_e(0.0, 0.1), 1.0) is True
    assert rules.FAILS.decide(_e(0.95, 1.0), 1.0) is False
    assert rules.FAILS.decide(_e(0.4, 0.95), 1.0) is None


@pytest.mark.parametrize(
    ("k", "n", "mostly", "sometimes_60", "rarely"),
    [
        (10, 10, True, False, False),
        (9, 10, True, None, False),
        (8, 10, None, None, False),
        (6, 10, False, True, False),
        (3, 10, False, True, None),
        (1, 10, False, False, True),
        (0, 10, False, False, True),
        (2, 2, None, None, False),
        (0, 2, False, None, None),
    ],
)
def test_success_count_rules(k, n, mostly, sometimes_60, rarely) -> None:
    rate = binomial_ci(k, n)
    assert rules.MOSTLY.decide(rate) is mostly
    assert rules.sometimes(0.6).decide(rate) is sometimes_60
    assert rules.RARELY.decide(rate) is rarely


def test_share_rules_for_contour_trials() -> None:
    assert rules.ABOVE_OTHER.decide(binomial_ci(45, 50), binomial_ci(5, 50)) is True
    assert rules.ABOVE_OTHER.decide(binomial_ci(5, 50), binomial_ci(45, 50)) is False
    assert rules.ABOVE_OTHER.decide(binomial_ci(0, 3), binomial_ci(0, 3)) is None
    assert rules.MAJORITY.decide(binomial_ci(40, 50)) is True
    assert rules.MAJORITY.decide(binomial_ci(10, 50)) is False
    assert rules.MAJORITY.decide(binomial_ci(2, 3)) is None


def _trial(figure, panel, objective, study, number, batch, epochs, value, optimum, **extra):
    """One row of a contour figure's trials table (a COMPLETE trial of 3 seeds)."""
    return {
        "figure": figure,
        "panel": panel,
        "objective": objective,
        **extra,
        "study": study,
        "number": number,
        "state": "COMPLETE",
        "algorithm.batch_size": batch,
        "algorithm.epochs": epochs,
        "value": value,
        "seeds": 3,
        "optimal_return": optimum,
    }


def _contour_trials() -> pd.DataFrame:
    """Three studies of 20 trials: 2, 18 and 0 of them near-optimal (optimum 0.744)."""
    rows = []
    for panel, objective, good in (
        ("Counting (x)", "-", 2),
        ("ADAPT, consistent J (x)", "consistent J", 18),
        ("ADAPT, printed J (x)", "printed J", 0),
    ):
        for number in range(20):
            batch, epochs = 100 + 37 * (number % 5), 1 + 9 * (number // 5)
            value = 0.74 if number < good else 0.1
            rows.append(
                _trial("fig4_09", panel, objective, panel, number, batch, epochs, value, 0.744)
            )
    return pd.DataFrame(rows)


def test_contour_claim_from_a_trials_table(tmp_path: Path) -> None:
    (tmp_path / "fig4_09").mkdir()
    _contour_trials().to_csv(tmp_path / "fig4_09" / "trials.csv", index=False)
    result = claims.claim(4).evaluate(claims.Tables(tmp_path))
    assert result.verdicts() == {"printed J": "not reproduced", "consistent J": "reproduced"}
    assert result.trials == "20 complete trials × 3 seed(s) per study"


def _temperature_trials(root: Path, small_batches_worse: bool) -> claims.Tables:
    """Claim 11's studies: 40 trials per objective, batches 500 … 4,790 (23 under 3,000)."""
    rows = []
    for objective in ("consistent J", "printed J"):
        for number in range(40):
            batch = 500 + 110 * number
            small = batch < 3000
            low = small if small_batches_worse else not small
            value = (-30.0 if low else -15.0) + 0.1 * (number % 3)
            panel, study = f"ADAPT, {objective} (x)", f"fig4_39/{objective}"
            rows.append(_trial("fig4_39", panel, objective, study, number, batch, 50, value, -12.6))
    (root / "fig4_39").mkdir(parents=True)
    pd.DataFrame(rows).to_csv(root / "fig4_39" / "trials.csv", index=False)
    return claims.Tables(root)


@pytest.mark.parametrize("small_batches_worse", [True, False])
def test_temperature_batch_claim_follows_the_sign(tmp_path: Path, small_batches_worse) -> None:
    """Claim 11: trials with batches under 3,000 doing worse than the rest support it."""
    result = claims.claim(11).evaluate(_temperature_trials(tmp_path, small_batches_worse))
    expected = claims.REPRODUCED if small_batches_worse else claims.NOT_REPRODUCED
    assert result.verdicts() == {"printed J": expected, "consistent J": expected}


def test_contour_figure_shares_one_colour_scale() -> None:
    from pipelines.contour import draw_contours

    table = _contour_trials().iloc[::-1]  # panel order comes from the objective, not the rows
    table.loc[table["objective"] == "consistent J", "value"] = 0.744  # flat, at the optimum
    fig = draw_contours(table, "Figure 4.9")
    axes = [ax for ax in fig.axes if ax.get_title()]
    titles = [ax.get_title() for ax in axes]
    assert [t.split("\n")[0] for t in titles] == [
        "Counting",
        "ADAPT, consistent J",
        "ADAPT, printed J",
    ]
    assert [t.split(", ")[-1] for t in titles] == [f"{k}/20 near-optimal" for k in (2, 20, 0)]
    levels = [
        tuple(c.levels) for ax in axes for c in ax.collections if hasattr(c, "levels") and c.filled
    ]
    assert len(levels) == 3 and len(set(levels)) == 1  # one scale, from 0.1 up to the optimum
    filled = [c for ax in axes for c in ax.collections if hasattr(c, "levels") and c.filled]
    assert all(any(len(p.vertices) for p in c.get_paths()) for c in filled)  # flat studies too
    assert levels[0][0] == pytest.approx(0.1, abs=1e-4)
    assert levels[0][-1] == pytest.approx(0.744, abs=1e-4)


def test_contour_figure_draws_one_row_per_protocol_on_one_scale() -> None:
    """Text: Counting, consistent J, printed J; thesis code: Counting and printed J below theirs.
    Each panel counts near-optimal trials against its own study's optimum."""
    from pipelines.contour import draw_contours

    text = _contour_trials().assign(protocol="text")
    code = text[text["objective"] != "consistent J"].assign(
        protocol="thesis_code", optimal_return=0.8, study=lambda f: "code/" + f["study"]
    )
    code.loc[code["value"] > 0.5, "value"] = 0.70  # near-optimal for 0.744, not for 0.8
    fig = draw_contours(pd.concat([text, code]), "Figure 4.21")
    axes = [ax for ax in fig.axes if ax.get_title()]
    titles = [ax.get_title().split("\n")[0] for ax in axes]
    assert titles == [
        "text: Counting",
        "text: ADAPT, consistent J",
        "text: ADAPT, printed J",
        "thesis code: Counting",
        "thesis code: ADAPT, printed J",
    ]
    assert [ax.get_title().split(", ")[-1] for ax in axes] == [
        f"{k}/20 near-optimal" for k in (2, 18, 0, 0, 0)
    ]
    boxes = [ax.get_position() for ax in axes]
    assert boxes[3].y1 < boxes[0].y0  # a second row
    assert boxes[3].x0 == pytest.approx(boxes[0].x0) and boxes[4].x0 == pytest.approx(boxes[2].x0)
    levels = {
        tuple(c.levels) for ax in axes for c in ax.collections if hasattr(c, "levels") and c.filled
    }
    assert len(levels) == 1  # one colour scale, up to the higher optimum
    assert max(next(iter(levels))) == pytest.approx(0.8, abs=1e-4)
    caption = " ".join(t.get_text() for t in fig.texts)
    assert "text 0.744, thesis code 0.8" in caption


def test_contour_variants_add_the_thesis_code_for_deep_sea_only() -> None:
    from pipelines.contour import THESIS_CODE, variants

    base = ["experiment=fig4_14", "progress=false"]
    deep_sea = variants("fig4_14", base)
    assert [(p, o) for p, o, _ in deep_sea] == [
        ("text", "consistent J"),
        ("text", "printed J"),
        ("thesis_code", "printed J"),
    ]
    assert deep_sea[2][2] == [
        "experiment=fig4_15",
        "progress=false",
        "algorithm.objective=printed",
        THESIS_CODE,
    ]
    for figure in ("fig4_09", "fig4_39"):
        assert {p for p, _, _ in variants(figure, [f"experiment={figure}"])} == {"text"}


@pytest.mark.parametrize(
    "objectives", [["consistent J", "printed J"], ["-", "consistent J", "printed J"]]
)
def test_contour_figure_keeps_its_texts_inside_and_off_the_panels(objectives) -> None:
    """2 panels (4.29, 4.30) or 3: the colour bar's label fits in the figure, and no text (the
    marker legend) sits on a panel, hiding trials."""
    from pipelines.contour import draw_contours

    table = _contour_trials()
    table = table[table["objective"].isin(objectives)].copy()
    table.loc[table["objective"] == "printed J", "value"] = -0.00182  # wide ticks (smoke 4.29)
    fig = draw_contours(table, "Figure 4.30", "profile=smoke: not evidence")
    fig.canvas.draw()  # places the axis labels and the ticks
    renderer = fig.canvas.get_renderer()
    canvas = fig.bbox
    panels = [ax.get_window_extent(renderer) for ax in fig.axes if ax.get_title()]
    assert len(panels) == len(objectives)
    texts = [t for t in fig.findobj(matplotlib.text.Text) if t.get_visible() and t.get_text()]
    for text in texts:
        box = text.get_window_extent(renderer)
        inside = canvas.x0 - 1 <= box.x0 and box.x1 <= canvas.x1 + 1 and box.y0 >= canvas.y0 - 1
        assert inside and box.y1 <= canvas.y1 + 1, f"{text.get_text()!r} leaves the figure"
    legends = [legend.get_window_extent(renderer) for legend in fig.legends]
    assert legends and not any(lg.overlaps(panel) for lg in legends for panel in panels)


def test_verdicts_per_objective_and_protocol() -> None:
    assert claims.verdict([True, True]) == claims.REPRODUCED
    assert claims.verdict([True, False, None]) == claims.NOT_REPRODUCED
    assert claims.verdict([True, None]) == claims.INCONCLUSIVE
    assert claims.verdict([]) == claims.INCONCLUSIVE
    result = claims.Result(
        [
            claims.Decided("shared", True),
            claims.Decided("p", False, "printed", "thesis code"),
            claims.Decided("p", True, "printed", "text"),
            claims.Decided("c", True, "consistent"),
        ]
    )
    assert result.verdicts() == {"printed J": "not reproduced", "consistent J": "reproduced"}
    by_protocol = result.verdicts(by_protocol=True)
    assert by_protocol["text, printed J"] == "reproduced"
    assert by_protocol["thesis code, printed J"] == "not reproduced"
    assert by_protocol["thesis code, consistent J"] == "reproduced"
    assert result.verdicts(by_protocol=True, by_objective=False) == {
        "text": "reproduced",
        "thesis code": "not reproduced",
    }
    assert result.verdicts(by_objective=False) == {"all": "not reproduced"}


def _river_swim_tables(
    tmp_path: Path, adapt_final: float = 1.0, finals: dict[str, float] | None = None
) -> claims.Tables:
    records, histories = [], {}
    finals = finals or {"adapt": adapt_final, "counting": 1.0, "ppo": 0.3, "reinforce": 0.05}
    for label, final in finals.items():
        for seed in range(5):
            run_id = f"{label}{seed}"
            objectives = ("printed", "consistent") if label == "adapt" else ("None",)
            for objective in objectives:
                rid = f"{run_id}{objective}"
                records.append(_record(rid, seed, label=label, objective=objective, offline=False))
                noise = 0.01 * seed
                histories[rid] = _history([0.0, final / 2, final - noise], optimum=1.0)
    export.write_tables(export.curves_table("fig4_34", records, histories), tmp_path / "fig4_34")
    return claims.Tables(tmp_path)


def test_a_protocol_without_checks_is_not_run_not_a_changed_verdict() -> None:
    """A protocol no check used has no verdict to change."""
    result = claims.Result()
    result.add("a sweep check", False, "all", "text")
    verdicts = result.verdicts(by_protocol=True)
    assert verdicts["text, consistent J"] == claims.NOT_REPRODUCED
    assert verdicts["thesis code, consistent J"] == claims.NOT_RUN
    assert result.verdicts() == {
        "printed J": claims.NOT_REPRODUCED,
        "consistent J": "not reproduced",
    }
    rows = report.protocol_section({c.number: result for c in claims.CLAIMS})
    row = next(r for r in rows if r.startswith("| 6 | consistent J"))
    assert row.endswith("| not reproduced | not run | — (not run with both) |")


def test_an_objective_one_protocol_has_no_check_of_is_not_run() -> None:
    """Claim 6: the thesis code has no consistent-J sweep; its Counting checks alone must not
    decide a 'thesis code, consistent J' verdict."""
    result = claims.Result()
    result.add("text, Counting", True, "all", "text")
    result.add("text, ADAPT-consistent", True, "consistent", "text")
    result.add("text, ADAPT-printed", True, "printed", "text")
    result.add("thesis code, Counting", True, "all", "thesis code")
    result.add("thesis code, ADAPT-printed", False, "printed", "thesis code")
    verdicts = result.verdicts(by_protocol=True)
    assert verdicts["thesis code, consistent J"] == claims.NOT_RUN
    assert verdicts["thesis code, printed J"] == claims.NOT_REPRODUCED
    assert verdicts["text, consistent J"] == verdicts["text, printed J"] == claims.REPRODUCED


def test_river_swim_claim_can_be_reproduced_or_not(tmp_path: Path) -> None:
    good = claims.claim(9).evaluate(_river_swim_tables(tmp_path / "good", adapt_final=1.0))
    assert good.verdicts() == {"printed J": "reproduced", "consistent J": "reproduced"}
    bad = claims.claim(9).evaluate(_river_swim_tables(tmp_path / "bad", adapt_final=0.2))
    assert bad.verdicts() == {"printed J": "not reproduced", "consistent J": "not reproduced"}
    assert good.seeds == {0, 1, 2, 3, 4}
    missing = claims.claim(9).evaluate(claims.Tables(tmp_path / "none"))
    assert missing.verdicts() == {"printed J": "inconclusive", "consistent J": "inconclusive"}


@pytest.mark.parametrize(
    ("k", "n", "expected"),
    [(0, 10, False), (1, 10, None), (3, 10, True), (5, 10, True), (9, 10, None), (10, 10, False)],
)
def test_inconsistently_rule(k, n, expected) -> None:
    """ "Learns, albeit inconsistently": neither every run nor none; 0/n and n/n contradict it."""
    assert rules.INCONSISTENTLY.decide(binomial_ci(k, n)) is expected
    assert rules.INCONSISTENTLY.decide(binomial_ci(0, 0)) is None


#: the thesis' Deep Sea success counts out of 10 (§4.2.1; unstated ones: 5)
THESIS_WINS = {
    "fig4_27": {"adapt-printed": 10, "adapt-consistent": 10, "ppo": 10},
    "fig4_28": {"adapt-printed": 10, "adapt-consistent": 10, "counting": 0},
    "fig4_31": {"a2c": 0, "reinforce": 0, "counting": 0},
    "fig4_32": {"adapt-printed": 6, "adapt-consistent": 6, "ppo": 4, "a2c": 0, "reinforce": 0}
    | {"counting": 0},
}
DEEP_SEA_LABELS = ("adapt-printed", "adapt-consistent", "counting", "ppo", "a2c", "reinforce")


def _deep_sea_tables(root: Path, wins) -> claims.Tables:
    """Runs tables of the four Deep Sea groups, 10 seeds per label × protocol; ``wins(group,
    label, protocol)`` runs of each end at the optimum, the others at 0."""
    for group, n in claims.DEEP_SEA_GROUPS.items():
        records, histories = [], {}
        for protocol in claims.protocols():
            optimum = 0.99 if protocol == "text" else 1 - (n - 1) * 0.01 / n
            for label in DEEP_SEA_LABELS:
                k = wins(group, label, protocol)
                for seed in range(10):
                    run_id = f"{label}-{protocol}-{seed}"
                    records.append(_deep_sea_record(run_id, seed, label, protocol, n))
                    final = optimum if seed < k else 0.0
                    histories[run_id] = _history([0.0, final / 2, final], optimum, False)
        curves = export.curves_table(group, records, histories)
        export.write_tables(curves, root / group)
    return claims.Tables(root)


def _thesis(group: str, label: str, protocol: str) -> int:
    if protocol == "thesis_code" and label == "adapt-printed" and group == "fig4_31":
        return 5  # "albeit inconsistently" (claim 14)
    return THESIS_WINS[group].get(label, 5)


def test_deep_sea_claims_are_decided_per_protocol(tmp_path: Path) -> None:
    """Claims 7 and 8 reproduced under both protocols when the runs do what the thesis says;
    claim 14 (its code) too; claim 13 (the printed J cannot learn) then fails under both."""
    tables = _deep_sea_tables(tmp_path, _thesis)
    scopes = ("text, printed J", "text, consistent J", "thesis code, printed J")
    for number in (7, 8):
        claim = next(c for c in claims.CLAIMS if c.number == number)
        verdicts = claim.verdicts(claim.evaluate(tables))
        assert verdicts == {s: claims.REPRODUCED for s in (*scopes, "thesis code, consistent J")}
    objectives = claims.claim(13).evaluate(tables)
    assert objectives.verdicts(by_protocol=True, by_objective=False) == {
        "text": claims.NOT_REPRODUCED,
        "thesis code": claims.NOT_REPRODUCED,
    }
    code = claims.claim(14).evaluate(tables)
    assert code.verdicts(by_objective=False) == {"all": claims.REPRODUCED}
    assert [c.text.split(":")[0] for c in code.checks] == [
        f"N={n}, thesis code" for n in (9, 10, 11, 12)
    ]
    assert "N=11, thesis code: ADAPT-printed ends optimal, albeit inconsistently? 5/10 end " in (
        code.checks[2].text
    )
    assert code.seeds == set(range(10))


def test_deep_sea_claims_fail_where_the_runs_do(tmp_path: Path) -> None:
    """The printed J never learns (claim 13 holds, claims 7, 8 and 14 fail for it); the thesis
    code's Counting learns N = 10 (claim 7 fails under thesis code only)."""

    def wins(group: str, label: str, protocol: str) -> int:
        if label == "adapt-printed":
            return 0
        if (group, label, protocol) == ("fig4_28", "counting", "thesis_code"):
            return 10
        return _thesis(group, label, protocol)

    tables = _deep_sea_tables(tmp_path, wins)
    claim7 = claims.claim(7).evaluate(tables).verdicts(by_protocol=True)
    assert claim7 == {
        "text, printed J": claims.NOT_REPRODUCED,
        "text, consistent J": claims.REPRODUCED,
        "thesis code, printed J": claims.NOT_REPRODUCED,
        "thesis code, consistent J": claims.NOT_REPRODUCED,
    }
    claim8 = claims.claim(8).evaluate(tables).verdicts(by_protocol=True)
    assert claim8["text, printed J"] == claims.NOT_REPRODUCED
    assert claim8["thesis code, consistent J"] == claims.REPRODUCED
    objectives = claims.claim(13).evaluate(tables)
    assert set(objectives.verdicts(by_protocol=True, by_objective=False).values()) == {
        claims.REPRODUCED
    }
    code = claims.claim(14).evaluate(tables)
    assert code.verdicts(by_objective=False) == {"all": claims.NOT_REPRODUCED}
    assert all(c.outcome is False for c in code.checks)  # 0/10 contradicts every one of them
    results = {c.number: claims.Result() for c in claims.CLAIMS}
    results[7] = claims.claim(7).evaluate(tables)
    rows = report.protocol_section(results)
    assert "| 7 | consistent J | reproduced | not reproduced | yes |" in rows
    assert "| 7 | printed J | not reproduced | not reproduced | no |" in rows


def test_objective_differences_name_the_protocol_not_what_follows_it(tmp_path: Path) -> None:
    """Deep Sea conditions are the protocols; their env id and budget add nothing."""
    tables = _deep_sea_tables(tmp_path, _thesis)
    diffs = claims.objective_differences(tables, ["fig4_27", "fig4_31"])
    assert diffs["condition"].tolist() == ["protocol.name=text", "protocol.name=thesis_code"] * 2
    assert not diffs["differ"].any()  # both objectives' runs end alike here


def test_thesis_code_claim_needs_all_four_groups(tmp_path: Path) -> None:
    tables = _deep_sea_tables(tmp_path, _thesis)
    shutil.rmtree(tmp_path / "fig4_31")
    code = claims.claim(14).evaluate(claims.Tables(tmp_path))
    assert code.verdicts(by_objective=False) == {"all": claims.INCONCLUSIVE}
    assert code.missing == ["no table results/fig4_31/"]
    assert tables.runs("fig4_27") is not None


@pytest.mark.parametrize("holds", [True, False])
def test_deep_sea_contour_claim_per_protocol(tmp_path: Path, holds: bool) -> None:
    """Claim 6 on text and thesis-code studies; the thesis code has no consistent-J study."""
    result = claims.claim(6).evaluate(_contour_deep_sea_tables(tmp_path, holds))
    expected = claims.REPRODUCED if holds else claims.NOT_REPRODUCED
    assert result.verdicts(by_protocol=True) == {
        "text, printed J": expected,
        "text, consistent J": expected,
        "thesis code, printed J": expected,
        "thesis code, consistent J": claims.NOT_RUN,
    }
    assert {c.protocol for c in result.checks} == {"text", "thesis code"}
    assert len(result.checks) == 3 * 2 + 1 + 2 + (2 * 2 + 1 + 1)
    assert result.trials == "40 complete trials × 3 seed(s) per study"


def test_deep_sea_contour_claim_reads_tables_without_a_protocol_column(tmp_path: Path) -> None:
    """Trials tables written before the protocol column are the text protocol's."""
    trials = _deep_sea_trials(True)
    trials = trials[trials["protocol"] == "text"].drop(columns="protocol")
    for figure in {f for pair in claims.DEEP_SEA_CONTOURS.values() for f in pair}:
        (tmp_path / figure).mkdir()
        trials.to_csv(tmp_path / figure / "trials.csv", index=False)
    result = claims.claim(6).evaluate(claims.Tables(tmp_path))
    verdicts = result.verdicts(by_protocol=True)
    assert verdicts["text, consistent J"] == verdicts["text, printed J"] == claims.REPRODUCED
    assert verdicts["thesis code, printed J"] == claims.NOT_RUN  # no thesis-code studies
    assert result.missing == ["no thesis code runs or studies in the tables"]


def test_report_renders_every_claim_and_warns_on_smoke(tmp_path: Path) -> None:
    tables = _river_swim_tables(tmp_path, adapt_final=1.0)
    params = spec.load_params() | {"profile": "smoke"}
    text = report.render(tables, params)
    assert "not evidence" in text
    rows = [
        line for line in text.splitlines() if line.startswith("| ") and line[2:4].strip().isdigit()
    ]
    numbers = [int(line.split("|")[1]) for line in rows if "Thesis" not in line]
    assert sorted(set(numbers)) == list(range(1, 15))
    assert "Fig. 4.34" in text and "**reproduced**" in text
    full = report.render(tables, params | {"profile": "full"})
    assert "not evidence" not in full


def test_the_verdicts_read_back_from_a_report_are_the_ones_it_rendered(tmp_path: Path) -> None:
    tables = _river_swim_tables(tmp_path, adapt_final=1.0)
    text = report.render(tables, spec.load_params() | {"profile": "full"})
    results = report.evaluate(tables)
    rendered = {c.number: c.verdicts(results[c.number]) for c in claims.CLAIMS}
    assert report.verdicts_of(text) == rendered


def test_moved_lists_each_changed_verdict_and_the_scopes_one_report_lacks() -> None:
    def rendered(*rows: tuple[int, str]) -> str:
        head = "## Verdicts\n\n| # | Thesis | Measured | Seeds | Rule | Verdict |\n| --- |"
        body = [f"| {n} | t \\| x | ✓ a<br>✗ b | 0–9 | r | {cell} |" for n, cell in rows]
        return "\n".join([head, *body, "", "## Next", "| 9 | a | **reproduced** |"])

    old = rendered(
        (1, "printed J: **not reproduced**<br>consistent J: **inconclusive**"),
        (6, "randomised mapping, printed J: **not reproduced**<br>"
         "fixed mapping, printed J: **not run**"),
        (13, "**reproduced**"),
    )
    new = rendered(
        (1, "printed J: **not reproduced**<br>consistent J: **reproduced**"),
        (6, "text, printed J: **not reproduced**"),
        (13, "**reproduced**"),
        (14, "**not reproduced**"),
    )
    assert report.moved(old, new) == [
        "claim 1: consistent J: inconclusive → reproduced",
        "claim 6: scopes were randomised mapping, printed J: not reproduced; fixed mapping, "
        "printed J: not run; now text, printed J: not reproduced",
        "claim 13: unchanged",
        "claim 14: new (all: not reproduced)",
    ]
    with pytest.raises(SystemExit, match="no such report: nowhere.md"):
        report.main(["--moved-from", "nowhere.md"])


def test_report_ends_with_the_beyond_section_from_the_bsuite_tables(tmp_path: Path) -> None:
    tables = _river_swim_tables(tmp_path, adapt_final=1.0)
    params = spec.load_params() | {"profile": "full"}
    assert "Not run: no bsuite_deep_sea/solutions.csv" in report.render(tables, params)
    folder = tmp_path / "bsuite_deep_sea"
    folder.mkdir()
    pd.DataFrame(
        {"agent": ["counting-bonus"] * 2 + ["counting"] * 2, "seed": [0, 1, 0, 1],
         "size": [20] * 4, "episode": [300, 500, 10000, 10000],
         "solved": [True, True, False, False], "finished": [True] * 4,
         "wall_seconds": [10.0, 20.0, 90.0, 95.0]}
    ).to_csv(folder / "solutions.csv", index=False)
    pd.DataFrame(
        {"agent": ["counting-bonus"] * 2 + ["counting"] * 2, "seed": [0, 1, 0, 1],
         "score": [1.0, 1.0, 0.0, 0.0], "sizes": [1] * 4}
    ).to_csv(folder / "scores.csv", index=False)
    assert "Not run: no bsuite_deep_sea/solutions_unscored.csv" in report.render(tables, params)
    pd.DataFrame(
        {"agent": ["counting-bonus-natural"] * 2, "seed": [0, 1], "size": [100] * 2,
         "episode": [686, 10000], "solved": [True, False], "finished": [True] * 2,
         "wall_seconds": [30.0, 75.0]}
    ).to_csv(folder / "solutions_unscored.csv", index=False)
    text = report.render(tables, params)
    section = text[text.index("## Beyond the thesis") :]
    n100 = "| Counting + bonus, natural steps (ours) | 100 | 686, >10000 | 5343 | 1/2 | 52.5 |"
    assert n100 in section
    adam = "| Counting + bonus, Adam (ours) | 1.000 [1.00, 1.00]; 1 | 2/2 | 1/1 | 400 (2/2) |"
    assert adam in section
    assert "| Counting (thesis) | 0.000 [0.00, 0.00]; 1 | 0/2 | 0/1 | – (0/2) |" in section
    assert "| 20 | 400 | >10000 (0/2) |" in section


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
                records.append(_record(run_id, seed, label, objective, total_timesteps=steps))
                histories[run_id] = _history([0.0, 0.3 + 0.1 * seed, 0.5])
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


# --- every claim both ways: one synthetic table where it holds, its mirror where it fails ----

ADAPT_LABELS = (("adapt", "printed"), ("adapt", "consistent"))


Level = float | tuple[float, ...]


def _level_tables(tmp_path: Path, groups: dict[str, list[tuple[str, str, dict, Level]]]):
    """results/<group>/ tables: per (algorithm, objective, params, level) five seeds whose
    curve rises to ``level`` (area under the curve ordered as the levels), or follows the
    tuple ``level``; seed s ends 0.01·s lower (eval/exact_return = eval/return, J = 2×)."""
    for group, conditions in groups.items():
        records, histories = [], {}
        for i, (algorithm, objective, params, level) in enumerate(conditions):
            shape = list(level) if isinstance(level, tuple) else [0.0, level / 2, level]
            for seed in range(5):
                run_id = f"{group}-{i}-{seed}"
                records.append(_record(run_id, seed, algorithm, objective, **params))
                values = [*shape[:-1], shape[-1] - 0.01 * seed]
                histories[run_id] = _history(values)
                histories[run_id]["eval/return"] = histories[run_id]["eval/exact_return"]
        export.write_tables(export.curves_table(group, records, histories), tmp_path / group)
    return claims.Tables(tmp_path)


def _optimizer_tables(tmp_path: Path, holds: bool) -> claims.Tables:
    """Adam beats SGD, except for Counting on Cliff Walking (claim 1); mirrored if not ``holds``."""
    high, low = (0.9, 0.3) if holds else (0.3, 0.9)
    groups: dict[str, list] = {"fig4_01": [], "fig4_02": []}
    for env in claims.ENVS:
        for group, algorithms in (("fig4_01", ADAPT_LABELS), ("fig4_02", (("counting", "None"),))):
            exception = group == "fig4_02" and env == "CliffWalking-v1"
            for optimizer, level in (("Adam", high), ("SGD", low)):
                level = (high + low - level) if exception else level
                params = {"env.id": env, "optimizer._target_": f"torch.optim.{optimizer}"}
                groups[group] += [(a, o, params, level) for a, o in algorithms]
    return _level_tables(tmp_path, groups)


def _learning_rate_tables(tmp_path: Path, holds: bool) -> claims.Tables:
    """Rates ≥ 0.1 best on Frozen Lake and Cliff Walking, lr 1.0 hurts on Taxi (claim 3)."""
    groups: dict[str, list] = {}
    for group, env in claims.LR_GROUPS.items():
        groups[group] = []
        for lr in ("0.001", "0.01", "0.1", "1.0"):
            good = lr != "1.0" if env == "Taxi-v4" else float(lr) >= 0.1
            level = 0.9 if good == holds else 0.3
            params = {"env.id": env, "optimizer.lr": lr}
            groups[group] += [
                (a, o, params, level) for a, o in (*ADAPT_LABELS, ("counting", "None"))
            ]
    return _level_tables(tmp_path, groups)


FAST, SLOW = (0.0, 0.95, 0.95), (0.0, 0.2, 0.4)  # near-optimal early / never (optimum 1)
RISING, FALLING = (0.0, 0.5, 0.9), (0.9, 0.5, 0.1)


def _sample_efficiency_tables(tmp_path: Path, holds: bool) -> claims.Tables:
    """ADAPT improves faster than Counting at every size, near-optimal on Frozen Lake (claim 2)."""
    adapt, counting = (FAST, SLOW) if holds else (SLOW, FAST)
    groups = {
        group: [
            (a, o, {"env.id": env, "total_timesteps": size}, adapt if a == "adapt" else counting)
            for size in ("1000", "5000")
            for a, o in (*ADAPT_LABELS, ("counting", "None"))
        ]
        for group, env in claims.SAMPLE_GROUPS.items()
    }
    return _level_tables(tmp_path, groups)


def _online_tables(tmp_path: Path, holds: bool) -> claims.Tables:
    """ADAPT most sample-efficient, A2C ends near-optimal, PPO does not (claim 5)."""
    late = (0.0, 0.2, 0.95)  # near-optimal at the end only
    levels = {"adapt": FAST, "a2c": late, "ppo": SLOW, "counting": SLOW, "reinforce": SLOW}
    if not holds:
        levels = {**levels, "adapt": SLOW, "a2c": SLOW, "ppo": FAST}
    conditions = [
        (a, o, {"offline": False}, levels[a])
        for a, o in (*ADAPT_LABELS, *((b, "None") for b in claims.OTHERS))
    ]
    groups = {
        group: [(a, o, {**p, "env.id": env}, v) for a, o, p, v in conditions]
        for group, env in claims.ONLINE_GROUPS.items()
    }
    return _level_tables(tmp_path, groups)


def _temperature_offline_tables(tmp_path: Path, holds: bool) -> claims.Tables:
    """J and reward improve for every RFF variant; lr 0.001/0.01 stable, 0.1/1.0 worse."""
    up, down = (RISING, FALLING) if holds else (FALLING, RISING)
    variants = [
        (a, o, {"features.kernel": k, "features.sine": s}, up)
        for a, o in ADAPT_LABELS
        for k in ("gaussian", "laplace", "cauchy")
        for s in ("False", "True")
    ]
    rates = [
        (a, o, {"optimizer.lr": lr}, up if float(lr) < 0.1 else (0.0, 0.2, 0.3) if holds else down)
        for a, o in ADAPT_LABELS
        for lr in ("0.001", "0.01", "0.1", "1.0")
    ]
    return _level_tables(tmp_path, {"fig4_35": variants, "fig4_37": rates})


def _temperature_online_tables(tmp_path: Path, holds: bool) -> claims.Tables:
    """ADAPT near the optimum within 10,000 steps, PPO and A2C not (claim 12)."""
    adapt, baselines = (FAST, SLOW) if holds else (SLOW, FAST)
    conditions = [(a, o, {"offline": False}, adapt) for a, o in ADAPT_LABELS]
    conditions += [(b, "None", {"offline": False}, baselines) for b in ("ppo", "a2c")]
    return _level_tables(tmp_path, {"fig4_40": conditions})


def _frozenlake_trials(root: Path, holds: bool) -> claims.Tables:
    """Claim 4: ADAPT near-optimal in 18 of 20 trials and Counting in 2 (the mirror: swapped)."""
    adapt, counting = (18, 2) if holds else (2, 18)
    rows = []
    for panel, objective, good in (
        ("Counting (x)", "-", counting),
        ("ADAPT, consistent J (x)", "consistent J", adapt),
        ("ADAPT, printed J (x)", "printed J", adapt),
    ):
        for number in range(20):
            value = 0.74 if number < good else 0.1
            row = (panel, objective, panel, number, 100 + 37 * (number % 5), 1 + number, value)
            rows.append(_trial("fig4_09", *row, 0.744))
    (root / "fig4_09").mkdir(parents=True)
    pd.DataFrame(rows).to_csv(root / "fig4_09" / "trials.csv", index=False)
    return claims.Tables(root)


def _deep_sea_trials(holds: bool) -> pd.DataFrame:
    """Claim 6's studies (text: Counting, ADAPT both J; thesis code: Counting, ADAPT printed),
    40 trials each. Holds: more epochs and batches of 3,000–4,000 do
    better, Counting is near-optimal in 8/40 trials (both, inside and many epochs), ADAPT in
    28/40 (either). Mirror: fewer epochs and other batches do better, Counting is near-optimal
    in every trial, ADAPT in none."""
    rows = []
    for protocol, studies in claims.CONTOUR_STUDIES.items():
        optimum = 0.99 if protocol == "text" else 0.991
        for panel, objective in studies:
            for number in range(40):
                batch = (1000, 2000, 3200, 3800, 4800)[number % 5]
                epochs = (10, 30, 60, 90)[number // 5 % 4]
                inside, many = 3000 <= batch <= 4000, epochs >= 60
                if holds:
                    good = (inside and many) if panel == "Counting" else (inside or many)
                    value = optimum if good else 0.3 + 0.001 * epochs
                elif panel == "Counting":  # near-optimal everywhere, less so with epochs
                    value = optimum - 0.0005 * epochs - 0.01 * inside
                else:
                    value = 0.3 - 0.001 * epochs - 0.1 * inside
                title = f"{panel}, {objective} (x)" if panel == "ADAPT" else panel
                row = (title, objective, f"{protocol}/{panel}/{objective}", number, batch, epochs)
                rows.append(_trial("fig4_21", *row, value, optimum, protocol=protocol))
    return pd.DataFrame(rows)


def _contour_deep_sea_tables(root: Path, holds: bool) -> claims.Tables:
    """:func:`_deep_sea_trials` as the trials table of every Deep Sea contour figure."""
    for figure in {f for pair in claims.DEEP_SEA_CONTOURS.values() for f in pair}:
        (root / figure).mkdir(parents=True)
        _deep_sea_trials(holds).to_csv(root / figure / "trials.csv", index=False)
    return claims.Tables(root)


def _success_tables(thesis: dict[tuple[str, str], int], mirror: dict[tuple[str, str], int]):
    """The Deep Sea tables of a success-count claim: the thesis' counts where it holds, the
    ``mirror`` counts (each contradicting its rule) where it fails."""

    def tables(root: Path, holds: bool) -> claims.Tables:
        counts = thesis if holds else mirror
        return _deep_sea_tables(root, lambda group, label, protocol: counts.get((group, label), 5))

    return tables


ADAPTS = ("adapt-printed", "adapt-consistent")
SMALL_HOLDS = {("fig4_27", a): 10 for a in (*ADAPTS, "ppo")} | {("fig4_28", a): 10 for a in ADAPTS}
SMALL_HOLDS |= {("fig4_28", "counting"): 0}
SMALL_MIRROR = {k: 10 - v for k, v in SMALL_HOLDS.items()}
FAILING = ("a2c", "reinforce", "counting")
LARGE_HOLDS = {(g, b): 0 for g in ("fig4_31", "fig4_32") for b in FAILING}
LARGE_HOLDS |= {("fig4_32", a): 6 for a in ADAPTS} | {("fig4_32", "ppo"): 4}
LARGE_MIRROR = {k: 10 if k[1] in FAILING else 0 for k in LARGE_HOLDS}
PRINTED_NEVER = {(g, "adapt-printed"): 0 for g in claims.DEEP_SEA_GROUPS}
PRINTED_ALWAYS = {k: 10 for k in PRINTED_NEVER}


def _thesis_code_tables(root: Path, holds: bool) -> claims.Tables:
    """Claim 14: the thesis code's ADAPT-printed ends optimal 10, 10, 5, 6 of 10 times at
    N = 9–12; the mirror: never."""
    counts = dict(zip(claims.DEEP_SEA_GROUPS, (10, 10, 5, 6) if holds else (0,) * 4, strict=True))
    return _deep_sea_tables(
        root,
        lambda group, label, protocol: (
            counts[group] if (label, protocol) == ("adapt-printed", "thesis_code") else 5
        ),
    )


def _river_swim_claim_tables(root: Path, holds: bool) -> claims.Tables:
    """Claim 9: ADAPT and Counting converge, PPO does not, REINFORCE fails; mirrored."""
    finals = {"adapt": 1.0, "counting": 1.0, "ppo": 0.3, "reinforce": 0.05}
    if not holds:
        finals = {"adapt": 0.2, "counting": 0.2, "ppo": 1.0, "reinforce": 1.0}
    return _river_swim_tables(root, finals=finals)


@pytest.mark.parametrize(
    ("number", "tables"),
    [
        (1, _optimizer_tables),
        (2, _sample_efficiency_tables),
        (3, _learning_rate_tables),
        (4, _frozenlake_trials),
        (5, _online_tables),
        (6, _contour_deep_sea_tables),
        (7, _success_tables(SMALL_HOLDS, SMALL_MIRROR)),
        (8, _success_tables(LARGE_HOLDS, LARGE_MIRROR)),
        (9, _river_swim_claim_tables),
        (10, _temperature_offline_tables),
        (11, _temperature_trials),
        (12, _temperature_online_tables),
        (13, _success_tables(PRINTED_NEVER, PRINTED_ALWAYS)),
        (14, _thesis_code_tables),
    ],
    ids=lambda value: f"claim{value}" if isinstance(value, int) else "",
)
def test_claim_holds_on_its_table_and_fails_on_the_mirror(number, tables, tmp_path: Path) -> None:
    """Every claim's every check: True on a table built for it, False on the same builder's
    mirror; so every check of every claim can be decided both ways."""
    claim = claims.claim(number)
    holds = claim.evaluate(tables(tmp_path / "holds", True))
    fails = claim.evaluate(tables(tmp_path / "fails", False))
    assert not holds.missing and not fails.missing
    assert holds.checks and all(c.outcome is True for c in holds.checks), holds.checks
    assert len(fails.checks) == len(holds.checks)
    assert all(c.outcome is False for c in fails.checks), fails.checks
    assert set(claim.verdicts(holds).values()) - {claims.NOT_RUN} == {claims.REPRODUCED}
    assert set(claim.verdicts(fails).values()) - {claims.NOT_RUN} == {claims.NOT_REPRODUCED}
