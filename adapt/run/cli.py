"""The command line ``python -m adapt.train env=<env> n=<size> algorithm=<alg> ...``: one run (or
one Optuna trial of a sweep), validated, built, trained and tracked in MLflow.

A command is checked before Hydra composes it and before torch, MLflow, SB3 or Optuna are
imported (:func:`adapt.run.config.check_command`): a refused one costs Hydra's start-up only.
The heavy modules are imported where a run needs them (SB3 by the PPO and A2C agents only,
Optuna by the sweeper only).
"""

from __future__ import annotations

import copy
import math
import os
import signal
import sys
from collections.abc import Sequence
from typing import Any

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

import adapt.core.envs  # noqa: F401  (registers the adapt/ envs)
from adapt.run.config import (
    ConfigError,
    check_command,
    env_name,
    origins_header,
    run_config,
    validate,
)
from adapt.run.names import run_names, trial_run_name
from adapt.version import job_key, job_version


def _choices() -> dict[str, str]:
    if not HydraConfig.initialized():
        return {}
    return {k: v for k, v in HydraConfig.get().runtime.choices.items() if v is not None}


def describe(cfg: DictConfig, choices: dict[str, str] | None = None) -> tuple[str, dict[str, str]]:
    """Run name (``adapt-consistent/deepsea-n10/seed0``; other protocols than ``text`` add
    theirs: ``counting/deepsea-n9/thesis_code/seed0``) and tags, from the config's names
    (:mod:`adapt.run.names`), the same from the CLI, ``hydra.compose`` and Python.

    ``choices`` are the config-group choices (default: those of the running Hydra job); only
    ``experiment`` is read from them.
    """
    from adapt.run.tracking import flatten

    choices = _choices() if choices is None else choices
    names = run_names(cfg)
    flat = flatten(OmegaConf.to_container(cfg, resolve=True))
    objective = names.label.objective
    tags = {
        "env": names.env_label,
        "env_id": env_name(cfg),
        "algorithm": names.label.algorithm,
        "label": names.label.key,
        "features": str(OmegaConf.select(cfg, "names.features", default="-")),
        "optimizer": str(OmegaConf.select(cfg, "names.optimizer", default="-")),
        "seed": str(cfg.seed),
        "objective": objective or "-",
        "mode": "exploitation-only" if names.offline else "online",
        "protocol": names.protocol,
        # what the run's numbers are keyed by, with its config (adapt/version.py)
        "results.version": job_version(flat),
        "job.key": job_key(flat),  # a FINISHED run of it lets a retried job end at once
    }
    if "experiment" in choices:
        tags["experiment"] = choices["experiment"]
    return names.run_name, tags


#: ``1``: a job whose FINISHED run (same config and results version: tags ``job.key``,
#: ``results.version``) is in its experiment ends at once. The pipeline's run stages set it
#: (``hydra.job.env_set``), so that a job a cluster re-runs after losing its worker (Ray retries
#: the task of a killed worker, even one whose run had finished) is not run twice.
SKIP_FINISHED_ENV = "ADAPT_SKIP_FINISHED"


def _finished_run(cfg: DictConfig) -> str | None:
    """The job's FINISHED run, after ending the runs of this host's dead processes: a worker
    killed while its finished run was still in its spool leaves it RUNNING until then."""
    from adapt.run.tracking import finished_run, reap_dead_runs

    reap_dead_runs()
    _, tags = describe(cfg)
    return finished_run(cfg.experiment_name, tags["job.key"], tags["results.version"])


def _raise_keyboard_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def run(cfg: DictConfig) -> dict[str, float]:
    """Validate, build, train and track one run; returns the final evaluation metrics."""
    return run_tracked(cfg)[0]


def run_tracked(
    cfg: DictConfig, parent_run_id: str | None = None, tags: dict[str, str] | None = None
) -> tuple[dict[str, float], list[dict[str, float]], str]:
    """:func:`run`, optionally as a child of ``parent_run_id`` (sweeps) with extra ``tags``.

    Returns the final evaluation metrics, the evaluation history (one row per checkpoint,
    with its ``step``) and the MLflow run id (:func:`adapt.run.build.execute`).
    """
    from adapt.run.build import execute

    validate(cfg)
    run_name, run_tags = describe(cfg)
    run_tags.update(tags or {})
    return execute(cfg, run_name, run_tags, parent_run_id)


def exact_mean(values: list[float]) -> float:
    """The mean of ``values`` rounded once, from their exact sum (``statistics.mean``): three
    finals of 0.99 average to 0.99, where ``np.mean`` rounds the sum, then the quotient, and
    gives 0.9899999999999999."""
    import statistics

    return float(statistics.mean(float(v) for v in values))


#: a trial run's seed means of its seeds' final evaluation metrics
SEED_MEANS = ("eval/return", "eval/exact_return", "eval/optimal_return")


def run_trial(cfg: DictConfig) -> Any:
    """One Optuna trial of a sweep (the job the sweeper launches, README "Sweeps"):
    ``sweep.seeds`` single runs, tracked as children of the trial's run, itself a child of the
    sweep's parent run; returns the mean final ``eval/exact_return`` (tabular envs) or
    ``eval/return``. With ``sweep.pruning`` (a ``_target_`` the sweeper sets when a pruner is
    configured) the mean over the seeds so far is reported after each seed but the last, and
    a trial its pruner prunes returns the pruning's marker instead, its later seeds not run."""
    import numpy as np
    import torch
    from hydra.utils import instantiate

    from adapt.core.algorithms.base import NumericalError
    from adapt.run.tracking import (
        TrackedRun,
        flatten,
        redact,
        run_exists,
        run_metrics,
        tracking_uri,
    )

    validate(cfg)
    meta = cfg.sweep
    seeds = int(OmegaConf.select(cfg, "sweep.seeds", default=3))
    swept = [str(k) for k in (meta.get("swept") or [])]
    values = {k: OmegaConf.select(cfg, k) for k in swept}
    _, tags = describe(cfg)
    tags.pop("seed", None)
    study_tags = {"optuna.study": str(meta.study), "optuna.trial": str(meta.trial)}
    trial_tags = {
        **tags,
        "sweep.role": "trial",
        **study_tags,
        "seeds": ",".join(str(cfg.seed + i) for i in range(seeds)),
    }
    if not run_exists(str(meta.parent_run_id)):  # a remote worker with another store
        raise RuntimeError(
            f"the sweep's parent run {meta.parent_run_id} is not in this worker's MLflow store "
            f"{redact(tracking_uri())}: give the workers the sweep's MLFLOW_TRACKING_URI"
        )
    params = flatten(OmegaConf.to_container(cfg, resolve=True))
    pruning_cfg = OmegaConf.select(cfg, "sweep.pruning")
    pruning = (
        instantiate(pruning_cfg, study=str(meta.study), trial=int(meta.trial))
        if pruning_cfg is not None
        else None
    )
    finals, means, metric = [], [], "eval/return"
    last: list[dict[str, float]] = []  # each seed's final evaluation metrics
    with TrackedRun(
        cfg.experiment_name,
        trial_run_name(int(meta.trial), values),
        tags=trial_tags,
        params=params,
        parent_run_id=str(meta.parent_run_id),
    ) as tracked:
        for i in range(seeds):
            seed_cfg = copy.deepcopy(cfg)
            seed_cfg.seed = int(cfg.seed) + i
            seed_tags = {"sweep.role": "seed", **study_tags}
            final, history, seed_run = run_tracked(
                seed_cfg, parent_run_id=tracked.run_id, tags=seed_tags
            )
            metric = "eval/exact_return" if "eval/exact_return" in final else "eval/return"
            value = final.get(metric)
            if value is None or not math.isfinite(value):
                raise NumericalError(f"seed {seed_cfg.seed}: final {metric} is {value}")
            curve = [(int(row["step"]), float(row[metric])) for row in history if metric in row]
            for step, point in curve:
                tracked.log_metric(f"seed{i}/{metric}", point, step)
            shown = run_metrics(seed_run)  # as the runs table shows it (the optimum: step 0)
            last.append({"step": float(history[-1]["step"]) if history else 0.0, **shown})
            finals.append(float(value))
            means.append(float(np.mean([p for _, p in curve])))
            tracked.log_metric(f"seed{i}/final", value, 0)
            tracked.log_metric(f"seed{i}/mean_over_training", means[-1], 0)
            if pruning is not None and i < seeds - 1:
                so_far = exact_mean(finals)
                tracked.log_metric("objective/intermediate", so_far, i)
                if pruning.report(i, so_far):
                    tracked.set_tags({"sweep.pruned": str(i), "objective_metric": metric})
                    return pruning.pruned(i, so_far)
        objective = exact_mean(finals)
        tracked.log_metric("objective", objective, 0)
        # beside the objective, the means of the seed runs' latest eval/* values, at their last
        # step: what the runs table compares with single runs
        step = int(max(row["step"] for row in last))
        for key in SEED_MEANS:
            if all(key in row for row in last):
                tracked.log_metric(key, exact_mean([row[key] for row in last]), step)
        tracked.log_metric("objective/std", float(np.std(finals)), 0)
        tracked.log_metric("objective/mean_over_training", float(np.mean(means)), 0)
        tracked.set_tags(
            {
                "objective_metric": metric,
                "torch_threads": str(torch.get_num_threads()),
                "worker_pid": str(os.getpid()),
            }
        )
    return objective


def fault_line(error: BaseException) -> tuple[str, int]:
    """The one line (and exit code) of a run's fault: a refused config (2), a numerical fault
    (1), an interrupt (1: ``interrupted: run <id> marked KILLED``), a store or OS fault (2:
    ``error: <store>: <cause> — <what to do>``, :func:`adapt.run.tracking.store_error`)."""
    from mlflow.exceptions import MlflowException
    from sqlalchemy.exc import SQLAlchemyError

    from adapt.core.algorithms.base import NumericalError
    from adapt.run.tracking import Interrupted, TrackingError, store_error

    notes = "".join(f"; {note}" for note in getattr(error, "__notes__", ()))
    if isinstance(error, Interrupted):
        if error.spooled:  # the store did not take its end either
            return f"interrupted: run {error.run_ids[0]} KILLED in its spool; {error.spooled}", 1
        return f"interrupted: {error}", 1
    if isinstance(error, KeyboardInterrupt):
        return "interrupted before the run started: nothing tracked", 1
    if isinstance(error, ConfigError):
        return f"error: {error}", 2
    if isinstance(error, NumericalError):
        return f"error: {error}{notes}", 1
    if isinstance(error, TrackingError | MlflowException | SQLAlchemyError | OSError):
        return f"error: {store_error(error)}{notes}", 2
    raise error


@hydra.main(version_base="1.3", config_path="../conf", config_name="train")
def main(cfg: DictConfig) -> float | None:
    from adapt.run.summary import summary

    signal.signal(signal.SIGTERM, _raise_keyboard_interrupt)
    cfg = run_config(cfg)
    if OmegaConf.select(cfg, "sweep.trial") is not None:
        return run_trial(cfg)  # an Optuna trial: errors go back to the sweeper, which goes on
    if os.environ.get(SKIP_FINISHED_ENV) == "1":
        done = _finished_run(cfg)
        if done:
            print(f"done     MLflow run {done} is this job's, FINISHED: not run again", flush=True)
            return None
    try:
        final, history, run_id = run_tracked(cfg)
        print(" ".join(f"{k}={v:.4f}" for k, v in final.items()))
        print(summary(cfg, describe(cfg)[0], final, history, run_id), flush=True)
    except (Exception, KeyboardInterrupt) as error:  # noqa: BLE001  (fault_line re-raises a bug)
        line, code = fault_line(error)
        print(line, file=sys.stderr, flush=True)
        sys.exit(code)
    return final.get("eval/exact_return", final.get("eval/return"))


def _shows_job_config(args: Sequence[str]) -> bool:
    """``--cfg job`` (or ``all``, ``-c job``): Hydra prints the composed config."""
    for i, arg in enumerate(args):
        flag, _, value = arg.partition("=")
        if flag in ("--cfg", "-c"):
            value = value or (args[i + 1] if i + 1 < len(args) else "")
            return value in ("job", "all")
    return False


def cli(argv: Sequence[str] | None = None) -> None:
    """``python -m adapt.train`` (and the ``adapt-train`` console script): the command checked
    (:func:`check_command`; a refusal is one line on stderr, exit 2), then Hydra's main.
    ``argv``: the arguments (default: the process's), so a user's launcher script in any
    folder can call ``cli()`` or ``cli(["env=deepsea", "n=5"])``."""
    args = sys.argv[1:] if argv is None else [str(a) for a in argv]
    try:
        check_command(args)
        if _shows_job_config(args):
            print(origins_header(args), flush=True)
    except ConfigError as error:
        print(f"error: {error}", file=sys.stderr)
        sys.exit(2)
    except Exception:  # noqa: BLE001  (anything else is Hydra's to report, as before)
        pass
    saved = sys.argv
    sys.argv = [saved[0] if saved else "adapt-train", *args]  # what Hydra's main parses
    try:
        main()
    finally:
        sys.argv = saved


if __name__ == "__main__":
    cli()
