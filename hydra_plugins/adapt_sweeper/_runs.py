"""The study's MLflow parent run: created once per study and tracking store, re-used on resume,
and its summary (trial counts, best trial, the contour PNG and HTML); MLflow calls via
adapt.run.tracking."""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Sequence
from pathlib import Path

import optuna
from omegaconf import DictConfig, OmegaConf
from optuna.trial import TrialState

from adapt.run.tracking import (
    TrackedRun,
    log_run_artifact,
    log_run_metrics,
    redact,
    run_exists,
    set_run_status,
    set_run_tags,
    tracking_uri,
)
from adapt.sweeps.studies import parent_attr
from hydra_plugins.adapt_sweeper._study import CREATED_ATTR, SPACE_ATTR, study_config

log = logging.getLogger(__name__)

#: how long a sweep that did not create a study waits for its creator's parent run
PARENT_WAIT_SECONDS = 30.0


def parent_run(
    study: optuna.Study,
    created: bool,
    job_cfg: DictConfig,
    storage_url: str,
    sampler_kind: str,
    n_trials: int,
) -> str:
    """The id of the study's parent run in the current store (made RUNNING again if re-used)."""
    key = parent_attr(tracking_uri())
    run_id = study.user_attrs.get(key)
    born = float(study.user_attrs.get(CREATED_ATTR, 0.0))
    if run_id is None and not created and time.time() - born < PARENT_WAIT_SECONDS:
        deadline = born + PARENT_WAIT_SECONDS  # its creator is making the parent run now
        while run_id is None and time.time() < deadline:
            time.sleep(0.5)
            run_id = study.user_attrs.get(key)
    if run_id is not None and not run_exists(run_id):
        run_id = None
    if run_id is None:
        space = study.user_attrs.get(SPACE_ATTR, {})
        parent = TrackedRun(
            str(job_cfg.experiment_name),
            study.study_name,
            tags={
                "sweep.role": "parent",
                "optuna.study": study.study_name,
                "optuna.storage": redact(storage_url),
                "optuna.sampler": sampler_kind,
                "experiment": str(job_cfg.experiment_name),
            },
            params={
                **{f"search.{k}": v for k, v in space.items()},
                **study_config(job_cfg, space),
            },
        )
        run_id = parent.run_id
        study.set_user_attr(key, run_id)
    else:
        set_run_status(run_id, "RUNNING")
    set_run_tags(run_id, {"n_trials": n_trials})
    return run_id


def summarise(
    study: optuna.Study, run_id: str, sweep_dir: Path, contours: Sequence[Path], status: str | None
) -> None:
    """Trial counts and the best trial on the parent run (and ``optimization_results.yaml``),
    the contour files as its artifacts; the run ends with ``status`` unless trials of other
    sweeps still run."""
    trials = study.get_trials(deepcopy=False)
    complete = [t for t in trials if t.state == TrialState.COMPLETE]
    failed = [t for t in trials if t.state == TrialState.FAIL]
    metrics = {"trials/complete": len(complete), "trials/failed": len(failed)}
    pruned = sum(t.state == TrialState.PRUNED for t in trials)
    if pruned:  # a study with a pruner (hydra/sweeper/pruner)
        metrics["trials/pruned"] = pruned
    if complete:
        best = study.best_trial
        metrics["best/value"] = best.value
        metrics.update(
            {f"best/{k}": v for k, v in best.params.items() if isinstance(v, int | float)}
        )
        set_run_tags(run_id, {"best.trial": best.number, "best.params": json.dumps(best.params)})
        results = {
            "name": "optuna",
            "study": study.study_name,
            "best_params": best.params,
            "best_value": best.value,
            "complete": len(complete),
            "failed": len(failed),
            **({"pruned": pruned} if pruned else {}),
            "parent_run_id": run_id,  # the sweep's MLflow run (adapt.sweeps.api reads it)
        }
        sweep_dir.mkdir(parents=True, exist_ok=True)  # a re-run of a complete study ran no job
        OmegaConf.save(OmegaConf.create(results), sweep_dir / "optimization_results.yaml")
        log.info("Best parameters: %s  value: %.4f", best.params, best.value)
    log_run_metrics(run_id, metrics, step=len(complete))
    for contour in contours:
        log_run_artifact(run_id, contour)
    running = study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
    if status is not None and not running:
        set_run_status(run_id, status)
