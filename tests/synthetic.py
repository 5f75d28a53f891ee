"""Small synthetic tables and trials for the pipeline tests (no MLflow, no runs)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from pipelines import export
from pipelines.claims.tables import Tables


def record(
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


def history(values, optimum=1.0, objective=True):
    history = {
        "eval/exact_return": list(enumerate(values)),
        "eval/optimal_return": [(0, optimum)],
    }
    if objective:
        history["train/objective"] = [(i, v * 2) for i, v in enumerate(values)]
    return history


def synthetic_curves() -> pd.DataFrame:
    records = [
        record("a0", 0, **{"optimizer.lr": "0.1"}),
        record("a1", 1, **{"optimizer.lr": "0.1"}),
        record("p0", 0, objective="printed", **{"optimizer.lr": "0.1"}),
        record("p1", 1, objective="printed", **{"optimizer.lr": "0.1"}),
        record("c0", 0, label="counting", objective="None", **{"optimizer.lr": "0.01"}),
    ]
    histories = {
        "a0": history([0.0, 0.5, 0.95]),
        "a1": history([0.0, 0.7, 1.0]),
        "p0": history([0.0, 0.0, 0.0]),
        "p1": history([0.0, 0.1, 0.2]),
        "c0": history([0.0, 0.2, 0.4]),
    }
    return export.curves_table("g", records, histories)


def deep_sea_record(run_id, seed, label, protocol, n=9):
    """A Deep Sea run of ``label`` (adapt-printed, counting, ppo…) under ``protocol``."""
    algorithm, _, objective = label.partition("-")
    env = "adapt/DeepSea-v0" if protocol == "text" else "adapt/DeepSeaThesisCode-v0"
    steps = 10_000 * (n if protocol == "text" else n - 1)
    extra = {"env.id": env, "n": str(n), "total_timesteps": str(steps), "protocol.name": protocol}
    return record(run_id, seed, algorithm, objective or "None", offline=False, **extra)


def trial(figure, panel, objective, study, number, batch, epochs, value, optimum, **extra):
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


def contour_trials() -> pd.DataFrame:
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
                trial("fig4_09", panel, objective, panel, number, batch, epochs, value, 0.744)
            )
    return pd.DataFrame(rows)


def river_swim_tables(
    tmp_path: Path, adapt_final: float = 1.0, finals: dict[str, float] | None = None
) -> Tables:
    records, histories = [], {}
    finals = finals or {"adapt": adapt_final, "counting": 1.0, "ppo": 0.3, "reinforce": 0.05}
    for label, final in finals.items():
        for seed in range(5):
            run_id = f"{label}{seed}"
            objectives = ("printed", "consistent") if label == "adapt" else ("None",)
            for objective in objectives:
                rid = f"{run_id}{objective}"
                records.append(record(rid, seed, label=label, objective=objective, offline=False))
                noise = 0.01 * seed
                histories[rid] = history([0.0, final / 2, final - noise], optimum=1.0)
    export.write_tables(export.curves_table("fig4_34", records, histories), tmp_path / "fig4_34")
    return Tables(tmp_path)
