"""Resumable Optuna sweeps over Hydra jobs, every trial an MLflow run (README, "Sweeps").

``hydra/sweeper=adapt_optuna`` (hydra_plugins/adapt_sweeper) builds on the Hydra Optuna sweeper
(same search-space syntax, samplers, ``hydra.sweeper.params``) and adds:

* **resume**: the study lives in an RDB storage; a run asks only the trials still missing to
  reach ``n_trials`` COMPLETE ones, so re-running the same command continues the same study;
* **stale trials**: a trial left RUNNING by a dead sweep (``kill -9``, lost node) is found by its
  owner (host, pid and start time of the sweep process) or by its heartbeat, and marked FAIL with
  a ``fail_reason``; if its MLflow run had already finished with an objective it is told COMPLETE
  instead (nothing that finished is lost);
* **no repeats**: the sampler is re-seeded from ``sampler.seed`` and the trial number, and a
  proposal equal to a COMPLETE or RUNNING trial's parameters is drawn again;
* **shared studies**: several sweep processes may work on one study; each new trial claims a
  place among the first ``n_trials`` live trials or is dropped (FAIL, ``skipped``) unrun;
* **failures**: a trial that raises (or returns a non-finite objective) is FAIL in Optuna with its
  ``error``, FAILED in MLflow, and the sweep goes on;
* **MLflow**: one parent run per study (reused on resume), one child run per trial holding the
  per-seed curves and the objective, one grandchild run per seed (a complete single run).

A trial (:func:`run_trial`, in the launcher's worker) trains ``sweep.seeds`` seeds and returns
the mean final ``eval/exact_return`` (tabular envs) or ``eval/return``.
"""

from __future__ import annotations

import copy
import hashlib
import json
import logging
import math
import os
import signal
import socket
import sys
import threading
import time
from collections.abc import Iterable, Mapping, Sequence
from datetime import datetime, timedelta
from pathlib import Path
from typing import Any

import numpy as np
import optuna
from hydra.types import HydraContext, TaskFunction
from hydra_plugins.hydra_optuna_sweeper._impl import (
    OptunaSweeperImpl,
    create_params_from_overrides,
)
from omegaconf import DictConfig, OmegaConf, open_dict
from optuna.distributions import BaseDistribution, CategoricalDistribution
from optuna.samplers import BaseSampler
from optuna.trial import FrozenTrial, TrialState

from adapt.config import ConfigError, validate, validate_sweeper
from adapt.tracking import (
    PROJECT_ROOT,
    TrackedRun,
    client,
    ensure_experiment,
    flatten,
    sqlite_lock,
)
from adapt.tracking import tracking_uri as current_tracking_uri

log = logging.getLogger(__name__)

STORAGE_ENV = "ADAPT_SWEEP_STORAGE"
OWNER_ATTR = "adapt:owner"
CONFIG_ATTR = "adapt:config"
SPACE_ATTR = "adapt:search_space"
PARENT_ATTR = "adapt:mlflow_parent"
#: root keys that do not change a trial's result, left out of the study's recorded config
NEUTRAL_KEYS = (
    "progress",
    "threads",
    "sweep.trial",
    "sweep.study",
    "sweep.parent_run_id",
    "sweep.swept",
    "sweep.panels",
)
CREATED_ATTR = "adapt:created"
#: how long a sweep that did not create a study waits for its creator's parent run
PARENT_WAIT_SECONDS = 30.0


class SweepError(ConfigError):
    """Bad sweep input, reported in one line before any trial runs."""


# --------------------------------------------------------------------------- identity


def default_storage() -> str:
    """``$ADAPT_SWEEP_STORAGE`` or SQLite at ``<project root>/optuna.db``."""
    return os.environ.get(STORAGE_ENV) or f"sqlite:///{PROJECT_ROOT / 'optuna.db'}"


def resolve_storage(storage: str | None) -> str:
    """A usable SQLAlchemy URL; relative SQLite paths become absolute (one store, any cwd)."""
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError

    url = str(storage) if storage else default_storage()
    try:
        parsed = make_url(url)
    except ArgumentError as error:
        raise SweepError(f"hydra.sweeper.storage={url}: not a SQLAlchemy URL ({error})") from None
    if parsed.get_backend_name() == "sqlite":
        if not parsed.database or parsed.database == ":memory:":
            raise SweepError(f"hydra.sweeper.storage={url}: needs a file (a study must persist)")
        path = Path(parsed.database).expanduser()
        if not path.is_absolute():
            path = Path.cwd() / path
        if not path.parent.is_dir():
            raise SweepError(f"hydra.sweeper.storage={url}: folder {path.parent} does not exist")
        url = f"sqlite:///{path.resolve()}"
    return url


def redact(url: str) -> str:
    """The storage URL without its password (for logs and MLflow tags)."""
    from sqlalchemy.engine import make_url

    parsed = make_url(url)
    return parsed.render_as_string(hide_password=True) if parsed.password else url


def study_name_for(job_cfg: DictConfig) -> str:
    """``<experiment_name>/<algorithm>[-<objective>]/<env>[-n<N>]``, e.g.
    ``fig4_15/adapt-consistent/deepsea-n5``: the two ADAPT objectives never share a study."""
    from adapt.train import describe

    choices = dict(OmegaConf.select(job_cfg, "hydra.runtime.choices", default={}) or {})
    choices = {k: v for k, v in choices.items() if v is not None}
    run_name, _ = describe(job_cfg, choices)
    return f"{job_cfg.experiment_name}/{run_name.rsplit('/', 1)[0]}"


def study_config(job_cfg: DictConfig, swept: Iterable[str]) -> dict[str, str]:
    """The trial config a study's results depend on: everything but the swept keys."""
    flat = flatten(OmegaConf.to_container(without_hydra(job_cfg), resolve=True))
    drop = set(swept) | set(NEUTRAL_KEYS)
    return {k: v for k, v in flat.items() if k not in drop}


def without_hydra(cfg: DictConfig) -> DictConfig:
    """A copy of a composed config without its ``hydra`` node (whose job keys are unset)."""
    body = copy.deepcopy(cfg)
    with open_dict(body):
        body.pop("hydra", None)
    return body


def _open_storage(
    url: str, heartbeat_interval: int, grace_period: int
) -> optuna.storages.RDBStorage:
    engine_kwargs: dict[str, Any] = {}
    if url.startswith("sqlite"):
        engine_kwargs["connect_args"] = {"timeout": 120}
    return optuna.storages.RDBStorage(
        url,
        engine_kwargs=engine_kwargs,
        heartbeat_interval=heartbeat_interval,
        grace_period=grace_period,
    )


# --------------------------------------------------------------------------- sampler


def reseed(sampler: BaseSampler, seed: int) -> None:
    """Seed every numpy RandomState of ``sampler`` and of the samplers it holds."""
    for name, value in vars(sampler).items():
        if isinstance(value, np.random.RandomState):
            setattr(sampler, name, np.random.RandomState(seed))
        elif isinstance(value, BaseSampler):
            reseed(value, _derived_seed(seed, 1))


def _derived_seed(*parts: int) -> int:
    return int(np.random.SeedSequence([abs(int(p)) for p in parts]).generate_state(1)[0])


class NoRepeatSampler(BaseSampler):
    """Delegates to ``base``; a complete proposal equal to the parameters of a COMPLETE, RUNNING
    or WAITING trial is drawn again (re-seeded), at most ``max_draws`` times."""

    def __init__(
        self, base: BaseSampler, names: Sequence[str], seed: int | None, max_draws: int = 50
    ) -> None:
        self.base = base
        self.names = list(names)
        self.seed = seed
        self.max_draws = max_draws
        self.repeats_avoided = 0

    def _taken(self, study: optuna.Study, trial: FrozenTrial) -> set[tuple]:
        states = (TrialState.COMPLETE, TrialState.RUNNING, TrialState.WAITING)
        taken = set()
        for other in study.get_trials(deepcopy=False, states=states):
            if other.number != trial.number and all(n in other.params for n in self.names):
                taken.add(tuple(other.params[n] for n in self.names))
        return taken

    def _redraw_seed(self, trial: FrozenTrial, draw: int) -> int:
        return _derived_seed(self.seed if self.seed is not None else 0, trial.number, draw + 1)

    def infer_relative_search_space(
        self, study: optuna.Study, trial: FrozenTrial
    ) -> dict[str, BaseDistribution]:
        return self.base.infer_relative_search_space(study, trial)

    def sample_relative(
        self, study: optuna.Study, trial: FrozenTrial, search_space: dict[str, BaseDistribution]
    ) -> dict[str, Any]:
        params = self.base.sample_relative(study, trial, search_space)
        if not all(n in params for n in self.names):
            return params
        taken = self._taken(study, trial)
        for draw in range(self.max_draws):
            if tuple(params[n] for n in self.names) not in taken:
                break
            self.repeats_avoided += 1
            reseed(self.base, self._redraw_seed(trial, draw))
            params = self.base.sample_relative(study, trial, search_space)
        return params

    def sample_independent(
        self,
        study: optuna.Study,
        trial: FrozenTrial,
        param_name: str,
        param_distribution: BaseDistribution,
    ) -> Any:
        value = self.base.sample_independent(study, trial, param_name, param_distribution)
        others = [n for n in self.names if n != param_name]
        if param_name not in self.names or not all(n in trial.params for n in others):
            return value
        taken = self._taken(study, trial)

        def key(v: Any) -> tuple:
            return tuple(v if n == param_name else trial.params[n] for n in self.names)

        fallback = optuna.samplers.RandomSampler()
        for draw in range(self.max_draws):
            if key(value) not in taken:
                return value
            self.repeats_avoided += 1
            sampler = self.base if draw < self.max_draws // 2 else fallback
            reseed(sampler, self._redraw_seed(trial, draw))
            value = sampler.sample_independent(study, trial, param_name, param_distribution)
        log.warning(
            "trial %d repeats %s: the search space looks exhausted", trial.number, key(value)
        )
        return value

    def after_trial(self, study, trial, state, values) -> None:  # noqa: ANN001
        self.base.after_trial(study, trial, state, values)

    def reseed_rng(self) -> None:
        self.base.reseed_rng()


# --------------------------------------------------------------------------- ownership


def _owner() -> dict[str, Any]:
    import psutil

    return {
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "started": psutil.Process().create_time(),
    }


def _process_alive(pid: int, started: float) -> bool:
    import psutil

    try:
        return abs(psutil.Process(pid).create_time() - started) < 1.0
    except (psutil.NoSuchProcess, psutil.AccessDenied, ValueError):
        return False


class Heartbeat:
    """Records a heartbeat of every in-flight trial every ``interval`` seconds (daemon thread)."""

    def __init__(self, storage: optuna.storages.RDBStorage, interval: int) -> None:
        self.storage = storage
        self.interval = interval
        self.trial_ids: set[int] = set()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="adapt-heartbeat", daemon=True)
        self._thread.start()

    def _beat(self, ids: Iterable[int]) -> None:
        for trial_id in ids:
            try:
                self.storage.record_heartbeat(trial_id)
            except Exception as error:  # a missed beat is not fatal; the next one may pass
                log.warning("heartbeat of trial id %d failed: %s", trial_id, error)

    def _loop(self) -> None:
        while not self._stop.wait(self.interval):
            with self._lock:
                ids = list(self.trial_ids)
            self._beat(ids)

    def add(self, ids: Iterable[int]) -> None:
        ids = list(ids)
        self._beat(ids)
        with self._lock:
            self.trial_ids.update(ids)

    def discard(self, ids: Iterable[int]) -> None:
        with self._lock:
            self.trial_ids.difference_update(ids)

    def stop(self) -> None:
        self._stop.set()


# --------------------------------------------------------------------------- MLflow lookups


def _trial_runs(experiment: str, study_name: str, number: int | None = None) -> list:
    """MLflow runs (trial and seed runs) tagged with this study [and trial number]."""
    mlflow_client = client()
    found = mlflow_client.get_experiment_by_name(experiment)
    if found is None:
        return []
    query = f"tags.`optuna.study` = '{study_name}'"
    if number is not None:
        query += f" and tags.`optuna.trial` = '{number}'"
    return mlflow_client.search_runs([found.experiment_id], query, max_results=5000)


def _kill_runs(runs: Iterable, reason: str) -> None:
    mlflow_client = client()
    for run in runs:
        if run.info.status == "RUNNING":
            mlflow_client.set_tag(run.info.run_id, "error", reason[:5000])
            mlflow_client.set_terminated(run.info.run_id, status="KILLED")


# --------------------------------------------------------------------------- the sweeper


class ResumableOptunaSweep(OptunaSweeperImpl):
    """The Optuna sweeper's implementation with resume, recovery, no repeats and MLflow runs."""

    def __init__(self, heartbeat_interval: int, grace_period: int | None, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.heartbeat_interval = heartbeat_interval
        self.grace_period = grace_period

    def setup(
        self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig
    ) -> None:
        super().setup(hydra_context=hydra_context, task_function=task_function, config=config)
        self.config_loader = hydra_context.config_loader

    # ------------------------------------------------------------------ plan and checks

    def _compose(self, overrides: Sequence[str]) -> DictConfig:
        return self.config_loader.load_sweep_config(self.config, list(overrides))

    def _batch_size(self) -> int:
        if self.n_jobs is not None:
            return int(self.n_jobs)
        launcher_jobs = OmegaConf.select(self.config, "hydra.launcher.n_jobs", default=None)
        if isinstance(launcher_jobs, int) and launcher_jobs != 0:
            return launcher_jobs if launcher_jobs > 0 else max(1, os.cpu_count() or 1)
        return 1

    def _check(self, job_cfg: DictConfig, distributions: Mapping[str, BaseDistribution]) -> None:
        """One-line errors for bad sweep input, before any storage or compute is touched."""
        sweeper = self.config.hydra.sweeper
        validate_sweeper(sweeper)
        if isinstance(self.sampler, type) or not isinstance(self.sampler, BaseSampler):
            raise SweepError(
                "hydra.sweeper.sampler: the grid sampler is not supported by adapt_optuna; "
                "use tpe, random or cmaes"
            )
        if not distributions:
            raise SweepError(
                "hydra.sweeper.params: no search space (e.g. algorithm.epochs: "
                "int(interval(1, 100)))"
            )
        validate(job_cfg)
        choices = OmegaConf.select(job_cfg, "hydra.runtime.choices", default={}) or {}
        absent = object()
        for key, distribution in distributions.items():
            if key in choices:
                continue
            current = OmegaConf.select(job_cfg, key, default=absent)
            if current is absent:
                raise SweepError(f"hydra.sweeper.params.{key}: {key} is not a key of the config")
            for value in _extremes(distribution):
                probe = copy.deepcopy(job_cfg)
                OmegaConf.update(probe, key, value, merge=False)
                try:
                    validate(probe)
                except ConfigError as error:
                    raise SweepError(
                        f"hydra.sweeper.params.{key}={_describe(distribution)}: {error}"
                    ) from None

    # ------------------------------------------------------------------ study

    def _open_study(
        self, name: str, storage_url: str, job_cfg: DictConfig, space: dict[str, str]
    ) -> tuple[optuna.Study, bool]:
        grace = self.grace_period or 3 * self.heartbeat_interval
        storage = self.rdb = _open_storage(storage_url, self.heartbeat_interval, grace)
        direction = optuna.study.StudyDirection[str(self.direction).upper()]
        recorded = study_config(job_cfg, space)
        try:
            study_id = storage.create_new_study(name)
            storage.set_study_directions(study_id, [direction])
            storage.set_study_user_attr(study_id, CONFIG_ATTR, recorded)
            storage.set_study_user_attr(study_id, SPACE_ATTR, space)
            storage.set_study_user_attr(study_id, CREATED_ATTR, time.time())
            created = True
        except optuna.exceptions.DuplicatedStudyError:
            created = False
        study = optuna.load_study(study_name=name, storage=storage, sampler=self.sampler)
        if not created:
            where = f"study {name} in {redact(storage_url)}"
            if study.direction not in (direction, optuna.study.StudyDirection.NOT_SET):
                raise SweepError(
                    f"hydra.sweeper.direction={self.direction}: {where} "
                    f"{study.direction.name.lower()}s its objective"
                )
            old_space = study.user_attrs.get(SPACE_ATTR)
            if old_space is not None and old_space != space:
                raise SweepError(
                    f"hydra.sweeper.params: {where} searched {old_space}, this sweep {space}; "
                    "name another study (hydra.sweeper.study_name=...)"
                )
            old = study.user_attrs.get(CONFIG_ATTR) or {}
            differ = [k for k in sorted(set(old) & set(recorded)) if old[k] != recorded[k]]
            if differ:
                shown = ", ".join(f"{k}={old[k]} (now {recorded[k]})" for k in differ[:3])
                raise SweepError(
                    f"{where} was run with {shown}; re-run with its settings or name another "
                    "study (hydra.sweeper.study_name=...)"
                )
        return study, created

    def _stale_reason(self, trial: FrozenTrial, heartbeat_stale: set[int], now: datetime) -> str:
        owner = trial.system_attrs.get(OWNER_ATTR)
        grace = self.grace_period or 3 * self.heartbeat_interval
        if owner and owner.get("host") == socket.gethostname():
            if owner.get("pid") == os.getpid() or _process_alive(owner["pid"], owner["started"]):
                return ""
            return f"its sweep process {owner['pid']} on {owner['host']} is gone"
        if trial._trial_id in heartbeat_stale:
            host = owner.get("host", "?") if owner else "?"
            return f"no heartbeat for over {grace} s from its sweep on {host}"
        started = trial.datetime_start
        if not owner and started is not None and now - started > timedelta(seconds=grace):
            return f"RUNNING for over {grace} s without an owner"
        return ""

    def _settle(self, study: optuna.Study, trial: FrozenTrial, reason: str) -> str:
        """End a trial nobody runs any more: COMPLETE if its MLflow run finished, else FAIL."""
        runs = _trial_runs(self.experiment, study.study_name, trial.number)
        trial_run = next((r for r in runs if r.data.tags.get("sweep.role") == "trial"), None)
        storage = study._storage
        value = None
        if trial_run is not None and trial_run.info.status == "FINISHED":
            value = trial_run.data.metrics.get("objective")
        try:
            if value is not None and math.isfinite(value):
                storage.set_trial_user_attr(trial._trial_id, "recovered", trial_run.info.run_id)
                study.tell(trial.number, value)
                log.info(
                    "trial %d finished before %s: COMPLETE (%.4f)", trial.number, reason, value
                )
                return "COMPLETE"
            storage.set_trial_user_attr(trial._trial_id, "fail_reason", reason)
            study.tell(trial.number, state=TrialState.FAIL)
        except RuntimeError:  # another sweep process settled it first
            return "settled elsewhere"
        _kill_runs(runs, f"trial marked FAIL: {reason}")
        log.warning("trial %d marked FAIL: %s", trial.number, reason)
        return "FAIL"

    def _settle_stale(self, study: optuna.Study) -> None:
        heartbeat_stale = set(self.rdb._get_stale_trial_ids(study._study_id))
        now = datetime.now()
        for trial in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
            reason = self._stale_reason(trial, heartbeat_stale, now)
            if reason:
                self._settle(study, trial, reason)

    # ------------------------------------------------------------------ MLflow parent

    def _parent_run(self, study: optuna.Study, created: bool, job_cfg: DictConfig) -> str:
        key = f"{PARENT_ATTR}:{hashlib.sha1(current_tracking_uri().encode()).hexdigest()[:10]}"
        mlflow_client = client()
        run_id = study.user_attrs.get(key)
        born = float(study.user_attrs.get(CREATED_ATTR, 0.0))
        if run_id is None and not created and time.time() - born < PARENT_WAIT_SECONDS:
            deadline = born + PARENT_WAIT_SECONDS  # its creator is making the parent run now
            while run_id is None and time.time() < deadline:
                time.sleep(0.5)
                run_id = study.user_attrs.get(key)
        if run_id is not None:
            try:
                run = mlflow_client.get_run(run_id)
                if run.info.lifecycle_stage == "deleted":
                    run_id = None
            except Exception:  # deleted for good, or another store under the same URI
                run_id = None
        if run_id is None:
            parent = TrackedRun(
                self.experiment,
                study.study_name,
                tags={
                    "sweep.role": "parent",
                    "optuna.study": study.study_name,
                    "optuna.storage": redact(self.storage_url),
                    "optuna.sampler": type(self.sampler.base).__name__,
                    "experiment": str(job_cfg.experiment_name),
                },
                params={
                    **{f"search.{k}": v for k, v in study.user_attrs.get(SPACE_ATTR, {}).items()},
                    **study_config(job_cfg, study.user_attrs.get(SPACE_ATTR, {})),
                },
            )
            run_id = parent.run_id
            study.set_user_attr(key, run_id)
        else:
            mlflow_client.update_run(run_id, status="RUNNING")
        mlflow_client.set_tag(run_id, "n_trials", str(self.n_trials))
        return run_id

    def _summarise(self, study: optuna.Study, parent_run_id: str, status: str | None) -> None:
        from mlflow.entities import Metric

        mlflow_client = client()
        trials = study.get_trials(deepcopy=False)
        complete = [t for t in trials if t.state == TrialState.COMPLETE]
        failed = [t for t in trials if t.state == TrialState.FAIL]
        stamp = int(time.time() * 1000)
        metrics = [
            Metric("trials/complete", len(complete), stamp, len(complete)),
            Metric("trials/failed", len(failed), stamp, len(complete)),
        ]
        if complete:
            best = study.best_trial
            metrics.append(Metric("best/value", best.value, stamp, len(complete)))
            metrics += [
                Metric(f"best/{k}", float(v), stamp, len(complete))
                for k, v in best.params.items()
                if isinstance(v, int | float)
            ]
            mlflow_client.set_tag(parent_run_id, "best.trial", str(best.number))
            mlflow_client.set_tag(parent_run_id, "best.params", json.dumps(best.params))
            OmegaConf.save(
                OmegaConf.create(
                    {
                        "name": "optuna",
                        "study": study.study_name,
                        "best_params": best.params,
                        "best_value": best.value,
                        "complete": len(complete),
                        "failed": len(failed),
                    }
                ),
                Path(str(self.config.hydra.sweep.dir)) / "optimization_results.yaml",
            )
            log.info("Best parameters: %s  value: %.4f", best.params, best.value)
        mlflow_client.log_batch(parent_run_id, metrics=metrics)
        try:
            from adapt.contour import draw_for_sweep

            png = draw_for_sweep(self._compose, self.fixed_overrides, self.sweep_dir)
            mlflow_client.log_artifact(parent_run_id, str(png))
            log.info("Contour plot: %s", png)
        except Exception as error:  # the study is safe; the plot can be redrawn later
            log.warning("contour plot failed: %s (python -m adapt.contour redraws it)", error)
        running = [t for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))]
        if status is not None and not running:
            mlflow_client.set_terminated(parent_run_id, status=status)

    # ------------------------------------------------------------------ the loop

    def sweep(self, arguments: list[str]) -> None:
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGTERM, _raise_keyboard_interrupt)
        try:
            name, job_cfg, distributions, fixed, space = self._plan(arguments)
            ensure_experiment(self.experiment)  # before the workers race to create it
            with sqlite_lock(self.storage_url):
                study, created = self._open_study(name, self.storage_url, job_cfg, space)
        except ConfigError as error:
            print(f"error: {error}", file=sys.stderr)
            sys.exit(2)
        try:
            self._run(study, created, job_cfg, distributions, fixed)
        except SweepError as error:  # too many failures: the study keeps what was done
            print(f"error: {error}", file=sys.stderr)
            sys.exit(1)
        except KeyboardInterrupt:
            print(
                "interrupted: completed trials are stored; re-run the same command to continue",
                file=sys.stderr,
            )
            sys.exit(130)

    def _plan(self, arguments: list[str]) -> tuple:
        self._process_searchspace_config()
        params_conf = self._parse_sweeper_params_config() + list(arguments)
        try:
            distributions, fixed = create_params_from_overrides(params_conf)
        except Exception as error:
            raise SweepError(f"hydra.sweeper.params: {error}".splitlines()[0]) from None
        if self.search_space_distributions:
            distributions = {**self.search_space_distributions, **distributions}
        for name in fixed:
            distributions.pop(name, None)
        self.fixed_overrides = [f"{k}={v}" for k, v in fixed.items()]
        try:
            job_cfg = self._compose(self.fixed_overrides)
        except Exception as error:
            raise SweepError(str(error).splitlines()[0]) from None
        self._check(job_cfg, distributions)
        self.storage_url = resolve_storage(self.storage)
        name = str(self.study_name) if self.study_name else study_name_for(job_cfg)
        self.experiment = str(job_cfg.experiment_name)
        base_seed = OmegaConf.select(self.config, "hydra.sweeper.sampler.seed", default=None)
        self.base_seed = None if base_seed is None else int(base_seed)
        self.sampler = NoRepeatSampler(self.sampler, list(distributions), self.base_seed)
        space = {k: _describe(d) for k, d in distributions.items()}
        return name, job_cfg, distributions, fixed, space

    def _claim(self, study: optuna.Study, trial: optuna.Trial) -> bool:
        """Whether ``trial`` is among the first ``n_trials`` live (COMPLETE or RUNNING) trials."""
        live = (TrialState.COMPLETE, TrialState.RUNNING, TrialState.WAITING)
        ahead = [
            t for t in study.get_trials(deepcopy=False, states=live) if t.number < trial.number
        ]
        return len(ahead) < self.n_trials

    def _ask(
        self,
        study: optuna.Study,
        distributions: Mapping[str, BaseDistribution],
        fixed: Mapping[str, Any],
        n: int,
    ) -> tuple[list[optuna.Trial], Sequence[Sequence[str]]]:
        """Up to ``n`` new trials with their parameters, each claimed and owned by this sweep."""
        asked: list[optuna.Trial] = []
        overrides: list[Sequence[str]] = []
        for _ in range(n):
            if self.base_seed is not None:
                upcoming = len(study.get_trials(deepcopy=False))
                reseed(self.sampler.base, _derived_seed(self.base_seed, upcoming))
            trial = study.ask()
            trial.set_system_attr(OWNER_ATTR, self.owner)
            self.heartbeat.add([trial._trial_id])
            if not self._claim(study, trial):
                trial.set_user_attr("skipped", "other sweep processes hold the n_trials places")
                study.tell(trial, state=TrialState.FAIL)
                self.heartbeat.discard([trial._trial_id])
                break
            if self.base_seed is not None:
                reseed(self.sampler.base, _derived_seed(self.base_seed, trial.number))
            # suggest now, before the next ask re-seeds the sampler
            overrides.append(self._configure_trials([trial], distributions, fixed)[0])
            asked.append(trial)
        return asked, overrides

    def _trial_overrides(
        self, trial: optuna.Trial, overrides: Sequence[str], study: optuna.Study
    ) -> list[str]:
        swept = ",".join(trial.params)
        return [
            *overrides,
            f"++sweep.trial={trial.number}",
            f"++sweep.study='{study.study_name}'",
            f"++sweep.parent_run_id='{self.parent_run_id}'",
            f"++sweep.swept=[{swept}]",
        ]

    def _run(
        self,
        study: optuna.Study,
        created: bool,
        job_cfg: DictConfig,
        distributions: dict[str, BaseDistribution],
        fixed: dict[str, Any],
    ) -> None:
        name = study.study_name
        log.info(
            "Study %s in %s (%s)", name, redact(self.storage_url), "new" if created else "resumed"
        )
        self.owner = _owner()
        self.heartbeat = Heartbeat(self.rdb, self.heartbeat_interval)
        self._settle_stale(study)
        self.parent_run_id = self._parent_run(study, created, job_cfg)
        batch_size = self._batch_size()
        launched = failed_here = 0
        budget: int | None = None
        try:
            while True:
                self._settle_stale(study)
                trials = study.get_trials(deepcopy=False)
                complete = sum(t.state == TrialState.COMPLETE for t in trials)
                running = sum(t.state == TrialState.RUNNING for t in trials)
                missing = self.n_trials - complete - running
                if budget is None:
                    budget = max(missing, 0)
                    log.info(
                        "%d/%d trials COMPLETE, %d running elsewhere: %d to run here",
                        complete,
                        self.n_trials,
                        running,
                        budget,
                    )
                n = min(batch_size, missing, budget - launched)
                if n <= 0:
                    break
                asked, overrides = self._ask(study, distributions, fixed, n)
                if not asked:
                    break
                job_overrides = [
                    self._trial_overrides(t, o, study)
                    for t, o in zip(asked, overrides, strict=True)
                ]
                try:
                    returns = self.launcher.launch(job_overrides, initial_job_idx=self.job_idx)
                except BaseException:
                    for trial in asked:
                        self._settle(
                            study,
                            study._storage.get_trial(trial._trial_id),
                            "the sweep was interrupted",
                        )
                    raise
                finally:
                    self.heartbeat.discard(t._trial_id for t in asked)
                self.job_idx += len(returns)
                launched += len(asked)
                failures = self._tell(study, asked, returns)
                failed_here += failures
                if failures / len(asked) > self.max_failure_rate:
                    raise SweepError(
                        f"{failures} of {len(asked)} trials failed "
                        f"(hydra.sweeper.max_failure_rate={self.max_failure_rate})"
                    )
        except BaseException:
            self.heartbeat.stop()
            self._summarise(study, self.parent_run_id, "KILLED")
            raise
        self.heartbeat.stop()
        complete = len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
        log.info(
            "Study %s: %d/%d trials COMPLETE (%d failed in this run, %d repeats avoided)",
            name,
            complete,
            self.n_trials,
            failed_here,
            self.sampler.repeats_avoided,
        )
        if complete < self.n_trials:
            log.warning(
                "%d trials missing: re-run the same command to run them", self.n_trials - complete
            )
        self._summarise(study, self.parent_run_id, "FINISHED")

    def _tell(self, study: optuna.Study, asked: Sequence[optuna.Trial], returns) -> int:
        failures = 0
        for trial, ret in zip(asked, returns, strict=True):
            try:
                value = float(ret.return_value)
                if not math.isfinite(value):
                    raise ValueError(f"objective is {value}")
            except Exception as error:
                failures += 1
                message = f"{type(error).__name__}: {error}"[:2000]
                trial.set_user_attr("error", message)
                study.tell(trial, state=TrialState.FAIL)
                log.warning("trial %d FAILED: %s", trial.number, message)
                continue
            study.tell(trial, value)
            log.info("trial %d: %s -> %.4f", trial.number, trial.params, value)
        return failures


def _raise_keyboard_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def _extremes(distribution: BaseDistribution) -> list[Any]:
    if isinstance(distribution, CategoricalDistribution):
        return list(distribution.choices)
    return [distribution.low, distribution.high]


def _describe(distribution: BaseDistribution) -> str:
    """A distribution as sweep syntax, e.g. ``int(interval(100, 5000))``."""
    name = type(distribution).__name__
    if isinstance(distribution, CategoricalDistribution):
        return "choice(" + ", ".join(str(c) for c in distribution.choices) + ")"
    step = getattr(distribution, "step", None) or getattr(distribution, "q", None)
    log_scale = "Log" in name
    kind = "int" if "Int" in name else "float"
    text = f"{kind}(interval({distribution.low}, {distribution.high}))"
    if step not in (None, 1):
        text = f"range({distribution.low}, {distribution.high}, step={step})"
    return f"tag(log, {text})" if log_scale else text


# --------------------------------------------------------------------------- the trial


def run_trial(cfg: DictConfig) -> float:
    """One Optuna trial (in the launcher's worker): ``sweep.seeds`` single runs, tracked as
    children of the trial's run, itself a child of the sweep's parent run; returns the mean
    final ``eval/exact_return`` (tabular envs) or ``eval/return``."""
    import torch

    from adapt.algorithms.base import NumericalError
    from adapt.train import describe, run_tracked

    validate(cfg)
    meta = cfg.sweep
    seeds = int(OmegaConf.select(cfg, "sweep.seeds", default=3))
    swept = [str(k) for k in (meta.get("swept") or [])]
    values = {k: OmegaConf.select(cfg, k) for k in swept}
    run_name, tags = describe(cfg)
    tags.pop("seed", None)
    trial_tags = {
        **tags,
        "sweep.role": "trial",
        "optuna.study": str(meta.study),
        "optuna.trial": str(meta.trial),
        "seeds": ",".join(str(cfg.seed + i) for i in range(seeds)),
    }
    label = " ".join(f"{k.rsplit('.', 1)[-1]}={v}" for k, v in values.items())
    params = flatten(OmegaConf.to_container(cfg, resolve=True))
    finals, means, metric = [], [], "eval/return"
    with TrackedRun(
        cfg.experiment_name,
        f"trial{int(meta.trial):03d} {label}",
        tags=trial_tags,
        params=params,
        parent_run_id=str(meta.parent_run_id),
    ) as tracked:
        for i in range(seeds):
            seed_cfg = copy.deepcopy(cfg)
            seed_cfg.seed = int(cfg.seed) + i
            seed_tags = {
                "sweep.role": "seed",
                "optuna.study": str(meta.study),
                "optuna.trial": str(meta.trial),
            }
            final, history, _ = run_tracked(seed_cfg, parent_run_id=tracked.run_id, tags=seed_tags)
            metric = "eval/exact_return" if "eval/exact_return" in final else "eval/return"
            value = final.get(metric)
            if value is None or not math.isfinite(value):
                raise NumericalError(f"seed {seed_cfg.seed}: final {metric} is {value}")
            curve = [(int(row["step"]), float(row[metric])) for row in history if metric in row]
            for step, point in curve:
                tracked.log_metric(f"seed{i}/{metric}", point, step)
            finals.append(float(value))
            means.append(float(np.mean([p for _, p in curve])))
            tracked.log_metric(f"seed{i}/final", value, 0)
            tracked.log_metric(f"seed{i}/mean_over_training", means[-1], 0)
        objective = float(np.mean(finals))
        tracked.log_metric("objective", objective, 0)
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
