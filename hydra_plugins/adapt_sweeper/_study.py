"""Opening a study (and refusing a changed config), claiming places, settling stale trials."""

from __future__ import annotations

import copy
import logging
import math
import time
from collections.abc import Iterable
from typing import Any

import optuna
from omegaconf import DictConfig, OmegaConf, open_dict
from optuna.samplers import BaseSampler
from optuna.trial import FrozenTrial, TrialState

from adapt.run.config import run_config
from adapt.run.tracking import flatten, kill_running, redact, study_runs
from adapt.sweeps.pruning import PRUNER_ATTR
from adapt.sweeps.studies import (  # noqa: F401  (open_storage re-exported)
    SLOT_ATTR,
    SweepError,
    open_storage,
)
from hydra_plugins.adapt_sweeper._owners import stale_reason

log = logging.getLogger(__name__)

CONFIG_ATTR = "adapt:config"
SPACE_ATTR = "adapt:search_space"
CREATED_ATTR = "adapt:created"
#: the states of a trial that ended with a result: its objective, or pruned between its seeds
DONE_STATES = (TrialState.COMPLETE, TrialState.PRUNED)
LIVE_STATES = (*DONE_STATES, TrialState.RUNNING, TrialState.WAITING)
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


def without_hydra(cfg: DictConfig) -> DictConfig:
    """A copy of a composed config without its ``hydra`` node (whose job keys are unset)."""
    body = copy.deepcopy(cfg)
    with open_dict(body):
        body.pop("hydra", None)
    return body


def study_config(job_cfg: DictConfig, swept: Iterable[str]) -> dict[str, str]:
    """The trial config a study's results depend on: everything but the swept keys (and the
    preset's pipeline block, :func:`adapt.run.config.run_config`)."""
    flat = flatten(OmegaConf.to_container(run_config(without_hydra(job_cfg)), resolve=True))
    drop = set(swept) | set(NEUTRAL_KEYS)
    return {k: v for k, v in flat.items() if k not in drop}


def open_study(
    name: str,
    storage: optuna.storages.BaseStorage,
    url: str,
    direction: str,
    sampler: BaseSampler,
    recorded: dict[str, str],
    space: dict[str, str],
    pruner: dict | None = None,
) -> tuple[optuna.Study, bool]:
    """The study ``name`` (created with its config if new) and whether it was created; a
    different direction, search space, pruner (``pruner``: its config, None for none) or trial
    config of an existing one is a SweepError."""
    try:
        study = optuna.create_study(
            study_name=name, storage=storage, sampler=sampler, direction=direction
        )
    except optuna.exceptions.DuplicatedStudyError:
        study = optuna.load_study(study_name=name, storage=storage, sampler=sampler)
    else:
        study.set_user_attr(CONFIG_ATTR, recorded)
        study.set_user_attr(SPACE_ATTR, space)
        study.set_user_attr(CREATED_ATTR, time.time())
        if pruner is not None:
            study.set_user_attr(PRUNER_ATTR, pruner)
        return study, True
    where = f"study {name} in {redact(url)}"
    wanted = optuna.study.StudyDirection[direction.upper()]
    if study.direction not in (wanted, optuna.study.StudyDirection.NOT_SET):
        raise SweepError(
            f"hydra.sweeper.direction={direction}: {where} "
            f"{study.direction.name.lower()}s its objective"
        )
    old_space = study.user_attrs.get(SPACE_ATTR)
    if old_space is not None and old_space != space:
        raise SweepError(
            f"hydra.sweeper.params: {where} searched {old_space}, this sweep {space}; "
            "name another study (hydra.sweeper.study_name=...)"
        )
    old_pruner = study.user_attrs.get(PRUNER_ATTR)
    if old_pruner != pruner:
        raise SweepError(
            f"hydra.sweeper.pruner: {where} was pruned by {old_pruner or 'none'}, this sweep by "
            f"{pruner or 'none'}; re-run with its pruner or name another study "
            "(hydra.sweeper.study_name=...)"
        )
    old = study.user_attrs.get(CONFIG_ATTR) or {}
    differ = [k for k in sorted(set(old) & set(recorded)) if old[k] != recorded[k]]
    if differ:
        shown = ", ".join(f"{k}={old[k]} (now {recorded[k]})" for k in differ[:3])
        raise SweepError(
            f"{where} was run with {shown}; re-run with its settings or name another "
            "study (hydra.sweeper.study_name=...)"
        )
    return study, False


def claimed(study: optuna.Study, number: int, n_trials: int) -> bool:
    """Whether trial ``number`` is among the first ``n_trials`` live (COMPLETE, PRUNED,
    RUNNING or WAITING) trials of the study."""
    ahead = [t for t in study.get_trials(deepcopy=False, states=LIVE_STATES) if t.number < number]
    return len(ahead) < n_trials


class Settler:
    """Ends trials nobody runs any more: COMPLETE with the objective of their MLflow trial run if
    it FINISHED (user attr ``recovered``), else FAIL (user attr ``fail_reason``, and ``slot``:
    the slot it frees, its number for a trial asked before slots); their MLflow runs still
    RUNNING end KILLED."""

    def __init__(self, storage: optuna.storages.BaseStorage, experiment: str, grace: float) -> None:
        self.storage = storage
        self.experiment = experiment
        self.grace = grace

    def _storage_id(self, study: optuna.Study, number: int) -> int:
        """A trial of another process: the storage's public API addresses it by number."""
        study_id = self.storage.get_study_id_from_name(study.study_name)
        return self.storage.get_trial_id_from_study_id_trial_number(study_id, number)

    def _set_user_attr(
        self, study: optuna.Study, trial: optuna.Trial | FrozenTrial, key: str, value: Any
    ) -> None:
        if isinstance(trial, optuna.Trial):
            trial.set_user_attr(key, value)
            return
        self.storage.set_trial_user_attr(self._storage_id(study, trial.number), key, value)

    def settle(self, study: optuna.Study, trial: optuna.Trial | FrozenTrial, reason: str) -> str:
        """Settle RUNNING ``trial``: its Trial if this process asked it, else its FrozenTrial (as
        :meth:`settle_stale` read it; no further read of its user attrs)."""
        number = trial.number
        runs = study_runs(self.experiment, study.study_name, number)
        trial_run = next((r for r in runs if r.data.tags.get("sweep.role") == "trial"), None)
        value = None
        if trial_run is not None and trial_run.info.status == "FINISHED":
            value = trial_run.data.metrics.get("objective")
        try:
            if value is not None and math.isfinite(value):
                self._set_user_attr(study, trial, "recovered", trial_run.info.run_id)
                study.tell(number, value)
                log.info("trial %d finished before %s: COMPLETE (%.4f)", number, reason, value)
                return "COMPLETE"
            if SLOT_ATTR not in trial.user_attrs:  # asked before slots
                self._set_user_attr(study, trial, SLOT_ATTR, number)
            self._set_user_attr(study, trial, "fail_reason", reason)
            study.tell(number, state=TrialState.FAIL)
        except RuntimeError as error:  # another sweep process settled it first
            log.info("trial %d: %s", number, error)
            return "settled elsewhere"
        kill_running(runs, f"trial marked FAIL: {reason}")
        log.warning("trial %d marked FAIL: %s", number, reason)
        return "FAIL"

    def settle_stale(self, study: optuna.Study) -> None:
        """Settle every RUNNING trial whose sweep process is gone."""
        now = time.time()
        for trial in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
            reason = stale_reason(trial, self.grace, now)
            if reason:
                self.settle(study, trial, reason)
