"""The sweep: plan and check (one-line errors before any trial), then batches of asked,
claimed and launched trials until the study holds ``n_trials`` COMPLETE ones (README, "Sweeps").
"""

from __future__ import annotations

import copy
import logging
import math
import os
import signal
import sys
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import optuna
import sqlalchemy.exc
from hydra.core.utils import JobReturn
from hydra.plugins.launcher import Launcher
from hydra.types import HydraContext
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf, open_dict, read_write
from optuna.distributions import BaseDistribution
from optuna.samplers import BaseSampler
from optuna.trial import TrialState

from adapt.run.config import ConfigError, validate
from adapt.run.tracking import TrackingError, ensure_experiment, redact
from adapt.sweeps.pruning import Pruned, recorded_pruner
from adapt.sweeps.studies import (
    SweepError,
    check_study_name,
    hydra_quoted,
    resolve_storage,
    schema_lock,
    storage_error,
    study_name_for,
)
from hydra_plugins.adapt_sweeper import _runs, _space
from hydra_plugins.adapt_sweeper._owners import OWNER_ATTR, Heartbeat, current_owner
from hydra_plugins.adapt_sweeper._sampler import SamplerFactory, TrialSeededSampler
from hydra_plugins.adapt_sweeper._study import (
    DONE_STATES,
    Settler,
    claimed,
    open_storage,
    open_study,
    study_config,
)
from hydra_plugins.adapt_sweeper.config import validate_sweeper

log = logging.getLogger(__name__)


@dataclass
class Plan:
    """What a sweep runs: checked before any storage or compute is touched."""

    name: str
    job_cfg: DictConfig
    space: dict[str, BaseDistribution]
    fixed: dict[str, str]
    storage_url: str
    sampler: TrialSeededSampler
    #: the pruner's config (None: no pruning), recorded in the study and built by each trial
    pruner: dict | None = None

    @property
    def fixed_overrides(self) -> list[str]:
        return [f"{k}={v}" for k, v in self.fixed.items()]

    @property
    def described(self) -> dict[str, str]:
        return {k: _space.describe(d) for k, d in self.space.items()}


def _raise_keyboard_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def sampler_factory(sampler_cfg: DictConfig) -> SamplerFactory:
    """Builds the configured sampler with a given seed (``hydra.utils.instantiate``)."""
    target = str(sampler_cfg.get("_target_", ""))
    if target.endswith("GridSampler") or sampler_cfg.get("_partial_") or "seed" not in sampler_cfg:
        raise SweepError(
            "hydra.sweeper.sampler: the grid sampler is not supported by adapt_optuna; "
            "use tpe, random, cmaes, gp, qmc or nsgaii"
        )

    def build(seed: int | None) -> BaseSampler:
        sampler = instantiate(sampler_cfg, seed=seed)
        if not isinstance(sampler, BaseSampler):
            raise SweepError(f"hydra.sweeper.sampler: {target} is not an Optuna sampler")
        return sampler

    return build


def done_text(trials: Sequence[optuna.trial.FrozenTrial], n_trials: int) -> str:
    """``3/5 trials COMPLETE``, or with pruned trials ``4/5 trials COMPLETE or PRUNED (1
    PRUNED)``: the trials that ended with a result, of the ``n_trials`` the sweep runs."""
    pruned = sum(t.state == TrialState.PRUNED for t in trials)
    done = pruned + sum(t.state == TrialState.COMPLETE for t in trials)
    text = f"{done}/{n_trials} trials COMPLETE"
    return f"{text} or PRUNED ({pruned} PRUNED)" if pruned else text


class Sweep:
    """One sweep process over one study."""

    def __init__(
        self,
        config: DictConfig,
        hydra_context: HydraContext,
        launcher: Launcher,
        options: Mapping[str, Any],
    ) -> None:
        self.config = config
        self.config_loader = hydra_context.config_loader
        self.launcher = launcher
        self.n_trials = int(options["n_trials"])
        self.n_jobs = options.get("n_jobs")
        self.direction = str(options["direction"])
        self.storage = options.get("storage")
        self.study_name = options.get("study_name")
        self.max_failure_rate = float(options["max_failure_rate"])
        self.params = options.get("params") or {}
        self.heartbeat_interval = int(options["heartbeat_interval"])
        self.grace = float(options.get("grace_period") or 3 * self.heartbeat_interval)
        self.sweep_dir = Path(str(config.hydra.sweep.dir))
        self.job_idx = 0

    # ------------------------------------------------------------------ plan and checks

    def compose(self, overrides: Sequence[str]) -> DictConfig:
        """The composed config of a job with ``overrides`` (as the launcher will compose it)."""
        return self.config_loader.load_sweep_config(self.config, list(overrides))

    def _batch_size(self) -> int:
        if self.n_jobs is not None:
            return int(self.n_jobs)
        launcher_jobs = OmegaConf.select(self.config, "hydra.launcher.n_jobs", default=None)
        if isinstance(launcher_jobs, int) and launcher_jobs != 0:
            return launcher_jobs if launcher_jobs > 0 else max(1, os.cpu_count() or 1)
        return 1

    def plan(self, arguments: Sequence[str]) -> Plan:
        sweeper = self.config.hydra.sweeper
        validate_sweeper(sweeper)
        try:
            space, fixed = _space.parse(
                [f"{k}={v}" for k, v in self.params.items()] + list(arguments)
            )
        except Exception as error:
            raise SweepError(f"hydra.sweeper.params: {error}".splitlines()[0]) from None
        factory = sampler_factory(sweeper.sampler)
        pruner = recorded_pruner(sweeper.get("pruner"))
        try:
            job_cfg = self.compose([f"{k}={v}" for k, v in fixed.items()])
        except Exception as error:
            raise SweepError(str(error).splitlines()[0]) from None
        self._check(job_cfg, space)
        storage_url = resolve_storage(self.storage)
        if self.study_name:
            name = check_study_name(str(self.study_name))
        else:
            name = check_study_name(study_name_for(job_cfg), "experiment_name")
        seed = sweeper.sampler.get("seed")
        sampler = TrialSeededSampler(factory, list(space), None if seed is None else int(seed))
        return Plan(name, job_cfg, space, fixed, storage_url, sampler, pruner)

    def _check(self, job_cfg: DictConfig, space: Mapping[str, BaseDistribution]) -> None:
        """One-line errors for bad sweep input, before any storage or compute is touched."""
        if not space:
            raise SweepError(
                "hydra.sweeper.params: no search space (e.g. algorithm.epochs: "
                "int(interval(1, 100)))"
            )
        validate(job_cfg)
        choices = OmegaConf.select(job_cfg, "hydra.runtime.choices", default={}) or {}
        absent = object()
        for key, dist in space.items():
            if key in choices:
                continue
            if OmegaConf.select(job_cfg, key, default=absent) is absent:
                raise SweepError(f"hydra.sweeper.params.{key}: {key} is not a key of the config")
            for value in _space.extremes(dist):
                probe = copy.deepcopy(job_cfg)
                OmegaConf.update(probe, key, value, merge=False)
                try:
                    validate(probe)
                except ConfigError as error:
                    raise SweepError(
                        f"hydra.sweeper.params.{key}={_space.describe(dist)}: {error}"
                    ) from None

    # ------------------------------------------------------------------ trials

    def _ask(self, study: optuna.Study, plan: Plan, n: int) -> list[optuna.Trial]:
        """Up to ``n`` new trials, each owned by this sweep, claimed, then suggested."""
        asked: list[optuna.Trial] = []
        for _ in range(n):
            trial = study.ask()
            plan.sampler.record_slot(study, trial)
            trial.set_user_attr(OWNER_ATTR, self.owner)
            self.heartbeat.add(trial)
            if not claimed(study, trial.number, self.n_trials):
                trial.set_user_attr("skipped", "other sweep processes hold the n_trials places")
                study.tell(trial, state=TrialState.FAIL)
                self.heartbeat.discard([trial.number])
                break
            for name, dist in plan.space.items():
                _space.suggest(trial, name, dist)
            asked.append(trial)
        return asked

    def _job_overrides(self, trial: optuna.Trial, plan: Plan, study: optuna.Study) -> list[str]:
        params = {**trial.params, **plan.fixed}
        return [
            *(f"{k}={v}" for k, v in params.items()),
            f"++sweep.trial={trial.number}",
            f"++sweep.study={hydra_quoted(study.study_name)}",  # data, never override syntax
            f"++sweep.parent_run_id={hydra_quoted(self.parent_run_id)}",
            f"++sweep.swept=[{','.join(trial.params)}]",
            *self._pruning_overrides(plan),
        ]

    @staticmethod
    def _pruning_overrides(plan: Plan) -> list[str]:
        """A trial's link to its study's pruner (:class:`adapt.sweeps.pruning.TrialPruning`),
        built by the trial from its config; none without a pruner."""
        if plan.pruner is None:
            return []
        return [
            "++sweep.pruning._target_=adapt.sweeps.pruning.TrialPruning",
            f"++sweep.pruning.storage={hydra_quoted(redact(plan.storage_url))}",
        ]

    def _tell(
        self, study: optuna.Study, asked: Sequence[optuna.Trial], returns: Sequence[JobReturn]
    ) -> int:
        """Tell every trial its value, PRUNED if its pruner stopped it, or FAIL with its
        ``error``; the number of failures."""
        failures = 0
        for trial, ret in zip(asked, returns, strict=True):
            try:
                returned = ret.return_value
                if isinstance(returned, Pruned):
                    study.tell(trial, state=TrialState.PRUNED)
                    log.info(
                        "trial %d: %s PRUNED after seed %d (%.4f)",
                        trial.number,
                        trial.params,
                        returned.step,
                        returned.value,
                    )
                    continue
                value = float(returned)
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

    def _launch(self, study: optuna.Study, plan: Plan, asked: list[optuna.Trial]) -> int:
        """Run one batch; the number of its failures."""
        overrides = [self._job_overrides(t, plan, study) for t in asked]
        try:
            returns = self.launcher.launch(overrides, initial_job_idx=self.job_idx)
        except BaseException:
            for trial in asked:
                self.settler.settle(study, trial, "the sweep was interrupted")
            raise
        finally:
            self.heartbeat.discard([t.number for t in asked])
        self.job_idx += len(returns)
        return self._tell(study, asked, returns)

    # ------------------------------------------------------------------ the loop

    def run(self, study: optuna.Study, created: bool, plan: Plan) -> None:
        log.info(
            "Study %s in %s (%s)",
            study.study_name,
            redact(plan.storage_url),
            "new" if created else "resumed",
        )
        self.owner = current_owner()
        self.heartbeat = Heartbeat(self.heartbeat_interval)
        self.settler.settle_stale(study)
        self.parent_run_id = _runs.parent_run(
            study, created, plan.job_cfg, plan.storage_url, plan.sampler.kind, self.n_trials
        )
        batch_size = self._batch_size()
        launched = failed_here = 0
        budget: int | None = None
        try:
            while True:
                self.settler.settle_stale(study)
                trials = study.get_trials(deepcopy=False)
                complete = sum(t.state in DONE_STATES for t in trials)
                running = sum(t.state == TrialState.RUNNING for t in trials)
                missing = self.n_trials - complete - running
                if budget is None:
                    budget = max(missing, 0)
                    log.info(
                        "%s, %d running elsewhere: %d to run here",
                        done_text(trials, self.n_trials),
                        running,
                        budget,
                    )
                n = min(batch_size, missing, budget - launched)
                if n <= 0:
                    break
                asked = self._ask(study, plan, n)
                if not asked:
                    break
                failures = self._launch(study, plan, asked)
                launched += len(asked)
                failed_here += failures
                if failures / len(asked) > self.max_failure_rate:
                    raise SweepError(
                        f"{failures} of {len(asked)} trials failed "
                        f"(hydra.sweeper.max_failure_rate={self.max_failure_rate})"
                    )
        except BaseException:
            self.heartbeat.stop()
            self._summarise(study, plan, "KILLED")
            raise
        self.heartbeat.stop()
        trials = study.get_trials(deepcopy=False, states=DONE_STATES)
        complete = len(trials)
        log.info(
            "Study %s: %s (%d failed in this run, %d repeats avoided)",
            study.study_name,
            done_text(trials, self.n_trials),
            failed_here,
            plan.sampler.repeats_avoided,
        )
        if complete < self.n_trials:
            log.warning(
                "%d trials missing: re-run the same command to run them", self.n_trials - complete
            )
        self._summarise(study, plan, "FINISHED")

    def _summarise(self, study: optuna.Study, plan: Plan, status: str) -> None:
        drawn: list[Path] = []
        try:
            from adapt.sweeps.contour import PARAMS, draw_for_sweep

            if set(PARAMS) <= set(plan.space):  # the contour is of batch size x epochs
                drawn = draw_for_sweep(
                    self.compose, plan.fixed_overrides, self.sweep_dir, plan.storage_url
                )
                log.info("Contour plot: %s", " ".join(str(p) for p in drawn))
        except Exception as error:  # the study is safe; the plot can be redrawn later
            log.warning(
                "contour plot failed: %s (python -m adapt.sweeps.contour redraws it)",
                redact(str(error)),
            )
        _runs.summarise(study, self.parent_run_id, self.sweep_dir, drawn, status)

    def open(self, plan: Plan) -> tuple[optuna.Study, bool]:
        """Open (or create, under :func:`schema_lock`) the plan's study; sets up the settler.
        An MLflow store or study storage that cannot be reached or refuses the credentials is
        a one-line SweepError, before any trial."""
        try:
            ensure_experiment(str(plan.job_cfg.experiment_name))  # before workers race for it
        except TrackingError as error:
            raise SweepError(redact(str(error))) from None
        recorded = study_config(plan.job_cfg, plan.described)
        try:
            with schema_lock(plan.storage_url):
                storage = open_storage(plan.storage_url)
                study, created = open_study(
                    plan.name,
                    storage,
                    plan.storage_url,
                    self.direction,
                    plan.sampler,
                    recorded,
                    plan.described,
                    plan.pruner,
                )
        except sqlalchemy.exc.SQLAlchemyError as error:
            raise storage_error(plan.storage_url, error) from None
        self.settler = Settler(storage, str(plan.job_cfg.experiment_name), self.grace)
        return study, created


def mask_secrets(config: DictConfig) -> None:
    """Mask URL passwords in the sweep's Hydra config (``hydra.sweeper.storage`` and the
    recorded ``hydra.overrides.hydra``) before any job is composed from it, so that no job's
    ``.hydra/`` files, log or (pickled, for remote launchers) config carries one; the sweep
    connects with the URL it read into its options."""
    hydra_cfg = config.hydra
    with read_write(hydra_cfg), open_dict(hydra_cfg):
        overrides = [str(o) for o in hydra_cfg.overrides.hydra]
        if any(redact(o) != o for o in overrides):
            hydra_cfg.overrides.hydra = [redact(o) for o in overrides]
        storage = hydra_cfg.sweeper.get("storage")
        if storage and redact(storage) != storage:
            hydra_cfg.sweeper.storage = redact(storage)


def run_sweep(
    config: DictConfig,
    hydra_context: HydraContext,
    launcher: Launcher,
    options: Mapping[str, Any],
    arguments: list[str],
) -> None:
    """The sweep of ``arguments``; exits 2 on bad input, 1 on too many failures, 130 on Ctrl-C."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _raise_keyboard_interrupt)
    sweep = Sweep(config, hydra_context, launcher, options)
    mask_secrets(config)
    try:
        plan = sweep.plan(arguments)
        study, created = sweep.open(plan)
    except ConfigError as error:
        print(f"error: {error}", file=sys.stderr)
        sys.exit(2)
    try:
        sweep.run(study, created, plan)
    except SweepError as error:  # too many failures: the study keeps what was done
        print(f"error: {error}", file=sys.stderr)
        sys.exit(1)
    except KeyboardInterrupt:
        print(
            "interrupted: completed trials are stored; re-run the same command to continue",
            file=sys.stderr,
        )
        sys.exit(130)
