"""The DVC pipeline (pipelines/): statistics, export, planning and resuming runs, figures, claims.

The fast tests use small synthetic tables and hand-made numbers (every claim rule is shown to
be able to come out each way); the slow one reproduces two figures end to end with ``dvc repro``
in a copy of the project and checks that a second ``dvc repro`` does nothing.
"""

from __future__ import annotations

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

from pipelines import claims, export, plot, report, run, spec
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
    assert {p.name for p in paths.values()} == {"curves.csv", "runs.csv", "summary.csv"}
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


def test_code_fingerprint_follows_the_code(tmp_path: Path) -> None:
    (tmp_path / "adapt").mkdir()
    (tmp_path / "adapt" / "a.py").write_text("x = 1\n")
    (tmp_path / "pyproject.toml").write_text("[project]\n")
    before = run.code_fingerprint(tmp_path)
    (tmp_path / "adapt" / "a.py").write_text("x = 2\n")
    assert run.code_fingerprint(tmp_path) != before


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
    assert plot.format_value("env.randomize_actions", "False") == "fixed mapping (thesis code)"
    assert plot.natural_key("800") < plot.natural_key("10000")


# --- claim rules: each can come out every way -------------------------------------------------


def _e(low, high, value=None, n=10):
    return Estimate((low + high) / 2 if value is None else value, low, high, n)


def test_better_rule() -> None:
    assert claims.better_outcome(_e(0.1, 0.5)) is True
    assert claims.better_outcome(_e(-0.5, -0.1)) is False
    assert claims.better_outcome(_e(0.0, 0.0)) is False  # equal is not better
    assert claims.better_outcome(_e(-0.1, 0.3)) is None
    assert claims.better_outcome(Estimate(1.0, np.nan, np.nan, 1)) is None
    assert claims.worse_outcome(_e(-0.5, -0.1)) is True
    assert claims.worse_outcome(_e(0.1, 0.5)) is False
    assert claims.worse_outcome(_e(0.0, 0.0)) is False  # equal is not worse
    assert claims.worse_outcome(_e(-0.1, 0.3)) is None
    assert claims.worse_outcome(Estimate(-1.0, np.nan, np.nan, 1)) is None


def test_near_optimal_rule() -> None:
    assert claims.near_optimal_outcome(_e(0.9, 0.99), 0.99) is True
    assert claims.near_optimal_outcome(_e(0.1, 0.5), 0.99) is False
    assert claims.near_optimal_outcome(_e(0.5, 0.95), 0.99) is None
    assert claims.near_optimal_outcome(_e(-14.0, -13.0), -13.0) is True  # negative optimum
    assert claims.fails_outcome(_e(0.0, 0.1), 1.0) is True
    assert claims.fails_outcome(_e(0.95, 1.0), 1.0) is False
    assert claims.fails_outcome(_e(0.4, 0.95), 1.0) is None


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
    assert claims.mostly_outcome(rate) is mostly
    assert claims.sometimes_outcome(rate, 0.6) is sometimes_60
    assert claims.rarely_outcome(rate) is rarely


def test_share_rules_for_contour_trials() -> None:
    assert claims.share_outcome(binomial_ci(45, 50), binomial_ci(5, 50)) is True
    assert claims.share_outcome(binomial_ci(5, 50), binomial_ci(45, 50)) is False
    assert claims.share_outcome(binomial_ci(0, 3), binomial_ci(0, 3)) is None
    assert claims.majority_outcome(binomial_ci(40, 50)) is True
    assert claims.majority_outcome(binomial_ci(10, 50)) is False
    assert claims.majority_outcome(binomial_ci(2, 3)) is None


def _contour_trials() -> pd.DataFrame:
    """Three studies of 20 trials: 2, 18 and 0 of them near-optimal (optimum 0.744)."""
    rows = []
    for panel, objective, good in (
        ("Counting (x)", "-", 2),
        ("ADAPT, consistent J (x)", "consistent J", 18),
        ("ADAPT, printed J (x)", "printed J", 0),
    ):
        for number in range(20):
            rows.append(
                {
                    "figure": "fig4_09",
                    "panel": panel,
                    "objective": objective,
                    "study": panel,
                    "number": number,
                    "state": "COMPLETE",
                    "algorithm.batch_size": 100 + 37 * (number % 5),
                    "algorithm.epochs": 1 + 9 * (number // 5),
                    "value": 0.74 if number < good else 0.1,
                    "seeds": 3,
                    "optimal_return": 0.744,
                }
            )
    return pd.DataFrame(rows)


def test_contour_claim_from_a_trials_table(tmp_path: Path) -> None:
    (tmp_path / "fig4_09").mkdir()
    _contour_trials().to_csv(tmp_path / "fig4_09" / "trials.csv", index=False)
    result = claims.claim_contour_frozenlake(claims.Tables(tmp_path))
    assert result.verdicts() == {"printed J": "not reproduced", "consistent J": "reproduced"}
    assert result.trials == "20 complete trials × 3 seed(s) per study"


@pytest.mark.parametrize("small_batches_worse", [True, False])
def test_temperature_batch_claim_follows_the_sign(tmp_path: Path, small_batches_worse) -> None:
    """Claim 11: trials with batches under 3,000 doing worse than the rest support it."""
    rows = []
    for objective in ("consistent J", "printed J"):
        for number in range(40):
            batch = 500 + 110 * number  # 500 … 4,790: 23 trials under 3,000
            small = batch < 3000
            low = small if small_batches_worse else not small
            value = (-30.0 if low else -15.0) + 0.1 * (number % 3)
            rows.append(
                {
                    "figure": "fig4_39",
                    "panel": f"ADAPT, {objective} (x)",
                    "objective": objective,
                    "study": f"fig4_39/{objective}",
                    "number": number,
                    "state": "COMPLETE",
                    "algorithm.batch_size": batch,
                    "algorithm.epochs": 50,
                    "value": value,
                    "seeds": 3,
                    "optimal_return": -12.6,
                }
            )
    (tmp_path / "fig4_39").mkdir()
    pd.DataFrame(rows).to_csv(tmp_path / "fig4_39" / "trials.csv", index=False)
    result = claims.claim_contour_temperature(claims.Tables(tmp_path))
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


def test_verdicts_per_objective_and_mapping() -> None:
    assert claims.verdict([True, True]) == claims.REPRODUCED
    assert claims.verdict([True, False, None]) == claims.NOT_REPRODUCED
    assert claims.verdict([True, None]) == claims.INCONCLUSIVE
    assert claims.verdict([]) == claims.INCONCLUSIVE
    result = claims.Result(
        [
            claims.Check("shared", True),
            claims.Check("p", False, "printed", "fixed mapping"),
            claims.Check("c", True, "consistent"),
        ]
    )
    assert result.verdicts() == {"printed J": "not reproduced", "consistent J": "reproduced"}
    by_mapping = result.verdicts(by_mapping=True)
    assert by_mapping["randomised mapping, printed J"] == "reproduced"
    assert by_mapping["fixed mapping, printed J"] == "not reproduced"


def _river_swim_tables(tmp_path: Path, adapt_final: float) -> claims.Tables:
    records, histories = [], {}
    finals = {"adapt": adapt_final, "counting": 1.0, "ppo": 0.3, "reinforce": 0.05}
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


def test_a_mapping_without_checks_is_not_run_not_a_changed_verdict() -> None:
    """Claim 6's sweeps use the randomised mapping only: the fixed one has no verdict to change."""
    result = claims.Result()
    result.add("a sweep check", False, "all", claims.MAPPINGS["True"])
    verdicts = result.verdicts(by_mapping=True)
    assert verdicts["randomised mapping, consistent J"] == claims.NOT_REPRODUCED
    assert verdicts["fixed mapping, consistent J"] == claims.NOT_RUN
    assert result.verdicts() == {
        "printed J": claims.NOT_REPRODUCED,
        "consistent J": "not reproduced",
    }
    rows = report.mapping_section({c.number: result for c in claims.CLAIMS})
    row = next(r for r in rows if r.startswith("| 6 | consistent J"))
    assert row.endswith("| not reproduced | not run | — (not run with both) |")


def test_river_swim_claim_can_be_reproduced_or_not(tmp_path: Path) -> None:
    good = claims.claim_river_swim(_river_swim_tables(tmp_path / "good", adapt_final=1.0))
    assert good.verdicts() == {"printed J": "reproduced", "consistent J": "reproduced"}
    bad = claims.claim_river_swim(_river_swim_tables(tmp_path / "bad", adapt_final=0.2))
    assert bad.verdicts() == {"printed J": "not reproduced", "consistent J": "not reproduced"}
    assert good.seeds == {0, 1, 2, 3, 4}
    missing = claims.claim_river_swim(claims.Tables(tmp_path / "none"))
    assert missing.verdicts() == {"printed J": "inconclusive", "consistent J": "inconclusive"}


def test_report_renders_every_claim_and_warns_on_smoke(tmp_path: Path) -> None:
    tables = _river_swim_tables(tmp_path, adapt_final=1.0)
    params = spec.load_params() | {"profile": "smoke"}
    text = report.render(tables, params)
    assert "not evidence" in text
    rows = [
        line for line in text.splitlines() if line.startswith("| ") and line[2:4].strip().isdigit()
    ]
    numbers = [int(line.split("|")[1]) for line in rows if "Thesis" not in line]
    assert sorted(set(numbers)) == list(range(1, 14))
    assert "Fig. 4.34" in text and "**reproduced**" in text
    full = report.render(tables, params | {"profile": "full"})
    assert "not evidence" not in full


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
    from adapt.tracking import experiment_runs

    monkeypatch.setenv("MLFLOW_TRACKING_URI", env["MLFLOW_TRACKING_URI"])
    figures = experiment_runs("figures")
    assert sorted(r["tags"]["figure"] for r in figures) == ["fig4_03", "fig4_37"]
    assert int(figures[0]["tags"]["source_run_count"]) > 0
