"""MLflow runs to tidy tables (pipelines/export.py): curves, runs, summary."""

from __future__ import annotations

import gzip
from pathlib import Path

import pandas as pd
import pytest

from pipelines import export
from pipelines.stats import (
    area_under_curve,
    binomial_ci,
)
from tests.synthetic import history, record, synthetic_curves

# --- synthetic tables -----------------------------------------------------------------------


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
    records = [record("o0", 0, offline=False)]
    curves = export.curves_table("g", records, {"o0": history([0.0, 1.0])})
    assert curves["train/objective"].isna().all()


def test_each_run_has_its_wall_time_and_an_old_table_reads_without_it(tmp_path: Path) -> None:
    """``wall_seconds``: MLflow's end − start (ms) of each run, on each of its rows; empty for
    a run without an end. A table written before the column existed still reads."""
    ended = {**record("e0", 0, offline=False), "start_time": 1_000, "end_time": 3_500}
    running = {**record("r0", 1, offline=False), "start_time": 2_000, "end_time": None}
    curves = export.curves_table("g", [ended, running], {
        "e0": history([0.0, 1.0]), "r0": history([0.0])})
    walls = curves.groupby("run_id")["wall_seconds"].agg(list).to_dict()
    assert walls["e0"] == [2.5, 2.5] and len(walls["r0"]) == 1 and pd.isna(walls["r0"][0])
    assert export.config_columns(curves) == export.config_columns(
        curves.drop(columns="wall_seconds"))  # not a config column
    export.write_curves(curves.drop(columns="wall_seconds"), tmp_path / "old")
    old = export.read_curves("old", tmp_path)
    assert "wall_seconds" not in old and len(old) == 3
    export.write_curves(curves, tmp_path / "new")
    assert export.read_curves("new", tmp_path)["wall_seconds"].tolist()[:2] == [2.5, 2.5]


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
    assert {p.name for p in paths.values()} == {"curves.csv.gz", "runs.csv", "summary.csv"}
    assert not (tmp_path / "g" / "curves.csv").exists()  # only the packed table is written
    text = gzip.decompress(paths["packed"].read_bytes()).decode()
    assert text.splitlines()[0].split(",") == list(curves.columns)
    assert len(text.splitlines()) == len(curves) + 1
    again = export.write_curves(curves, tmp_path / "again")
    assert again.read_bytes() == paths["packed"].read_bytes()  # no time stamp: the same bytes
    back = export.read_curves("g", tmp_path)
    assert len(back) == len(curves)
    assert back["optimizer.lr"].tolist() == curves["optimizer.lr"].tolist()
    assert back["eval/exact_return"].tolist() == pytest.approx(curves["eval/exact_return"].tolist())
    assert export.write_summaries(back, tmp_path / "back")["runs"].read_bytes() == (
        paths["runs"].read_bytes()
    )  # the tables stage's summaries from the packed table are the run stage's


def test_condition_columns_drop_keys_that_repeat_the_seed() -> None:
    records = [record(f"r{s}", s, **{"features.seed": str(s)}) for s in range(2)]
    curves = export.curves_table("g", records, {f"r{s}": history([0.0, 1.0]) for s in range(2)})
    assert "features.seed" in curves.columns
    assert "features.seed" not in export.condition_columns(curves)
