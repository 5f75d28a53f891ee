"""What adapt reads of the stores in a folder (``mlflow.db``, ``optuna.db``), as plain JSON data.

Run by make_old_stores.sh with the old pins right after writing the stores (``expected.json``)
and by tests/test_store_upgrade.py with the current ones after the upgrade: the two must agree.
Only adapt's readers (:func:`adapt.run.tracking.experiment_runs`, ``metric_histories``) and
Optuna's public API; no artifacts (they are not committed).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

#: the experiments make_old_stores.sh writes: one training run; a sweep's parent and trial runs
EXPERIMENTS = ("old-train", "old-sweep")
STUDY = "old-sweep/adapt-consistent/deepsea-n3"
HISTORY_KEYS = ("eval/return", "eval/exact_return")


def read_runs(folder: Path) -> dict:
    """Every run of :data:`EXPERIMENTS` (by run name): status, params, tags, latest metrics and
    the :data:`HISTORY_KEYS` histories."""
    from mlflow.tracking import MlflowClient

    from adapt.run.tracking import experiment_runs, metric_histories

    client = MlflowClient(tracking_uri=f"sqlite:///{folder / 'mlflow.db'}")
    out: dict = {}
    for experiment in EXPERIMENTS:
        for run in experiment_runs(experiment, client):
            out[f"{experiment}/{run['run_name']}"] = {
                "run_id": run["run_id"],
                "status": run["status"],
                "start_time": run["start_time"],
                "params": run["params"],
                "tags": run["tags"],
                "metrics": run["metrics"],
                "histories": metric_histories(run["run_id"], HISTORY_KEYS, client),
            }
    return out


def read_study(folder: Path, storage=None) -> dict:
    """The sweep's study: direction, user attrs and every trial (state, values, params and their
    ranges, user attrs, start time)."""
    import optuna

    study = optuna.load_study(
        study_name=STUDY, storage=storage or f"sqlite:///{folder / 'optuna.db'}"
    )
    return {
        "direction": study.direction.name,
        "user_attrs": study.user_attrs,
        "trials": [
            {
                "number": t.number,
                "state": t.state.name,
                "values": t.values,
                "params": t.params,
                "ranges": {k: [d.low, d.high] for k, d in t.distributions.items()},
                "user_attrs": t.user_attrs,
                "datetime_start": t.datetime_start.isoformat() if t.datetime_start else None,
            }
            for t in study.get_trials(deepcopy=False)
        ],
    }


def snapshot(folder: Path) -> dict:
    return json.loads(json.dumps({"runs": read_runs(folder), "study": read_study(folder)}))


if __name__ == "__main__":
    json.dump(snapshot(Path(sys.argv[1])), sys.stdout, indent=1, sort_keys=True)
    print()
