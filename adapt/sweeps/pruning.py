"""Pruning a sweep's trials between their seeds (docs/guide/sweeper.md, "Pruners").

A trial runs ``sweep.seeds`` seeds one after another (:func:`adapt.run.cli.run_trial`). With a
pruner configured (``hydra/sweeper/pruner=median|percentile|...``), the trial reports after
seed i the mean final return of seeds 0..i as its intermediate value at step i, and the
study's pruner decides whether to run its next seed. The sweeper records the pruner's config
in the study (user attr :data:`PRUNER_ATTR`) and hands each trial job a
:class:`TrialPruning` through its config (``sweep.pruning._target_``), so the trial builds the
same pruner without importing the sweeper.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

from adapt.run.tracking import redact
from adapt.sweeps.studies import STORAGE_ENV, SweepError, open_storage

#: study user attr: the config of the pruner its trials are pruned by (absent: none)
PRUNER_ATTR = "adapt:pruner"


def recorded_pruner(pruner_cfg: Any) -> dict | None:
    """The pruner config ``hydra.sweeper.pruner`` as a study records it (:data:`PRUNER_ATTR`)
    and the index hashes it into the study's identity; ``None`` for no pruning (a
    ``NopPruner``, the default). A config that does not build an Optuna pruner is a SweepError
    (one line)."""
    import optuna
    from hydra.utils import instantiate
    from omegaconf import OmegaConf

    if pruner_cfg is None:
        return None
    target = pruner_cfg.get("_target_")
    try:
        pruner = instantiate(pruner_cfg)
    except Exception as error:  # Hydra's InstantiationException, from the pruner's own error
        cause = " ".join(str(error.__cause__ or error).split())
        raise SweepError(f"hydra.sweeper.pruner: {target}: {cause}") from None
    if not isinstance(pruner, optuna.pruners.BasePruner):
        raise SweepError(f"hydra.sweeper.pruner: {target} is not an Optuna pruner")
    if isinstance(pruner, optuna.pruners.NopPruner):
        return None
    return OmegaConf.to_container(pruner_cfg, resolve=True)


@dataclass(frozen=True)
class Pruned:
    """What a pruned trial's job returns to the sweeper: the step (seed index) it was pruned
    after and its intermediate value there."""

    step: int
    value: float


class TrialPruning:
    """A trial job's link to its study's pruner: :meth:`report` stores the trial's
    intermediate value and asks the pruner. ``storage``: the study's storage URL as the job
    got it (its password masked); ``$ADAPT_SWEEP_STORAGE`` gives the one with the password."""

    def __init__(self, storage: str, study: str, trial: int) -> None:
        import optuna
        from hydra.utils import instantiate

        given = os.environ.get(STORAGE_ENV)
        url = given if given and redact(given) == storage else storage
        self.storage = open_storage(url)
        study_id = self.storage.get_study_id_from_name(study)
        self.trial_id = self.storage.get_trial_id_from_study_id_trial_number(study_id, trial)
        config: Any = self.storage.get_study_user_attrs(study_id).get(PRUNER_ATTR)
        self.pruner = instantiate(config) if config else optuna.pruners.NopPruner()
        self.study = optuna.load_study(study_name=study, storage=self.storage, pruner=self.pruner)

    def report(self, step: int, value: float) -> bool:
        """Store ``value`` as the trial's intermediate value at ``step``; whether the pruner
        prunes the trial there."""
        self.storage.set_trial_intermediate_value(self.trial_id, step, float(value))
        return bool(self.pruner.prune(self.study, self.storage.get_trial(self.trial_id)))

    def pruned(self, step: int, value: float) -> Pruned:
        """The job's return value for the sweeper: pruned after ``step`` at ``value``."""
        return Pruned(step, float(value))
