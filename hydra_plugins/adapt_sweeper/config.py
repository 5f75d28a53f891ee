"""Structured config of ``hydra/sweeper=adapt_optuna``, registered in Hydra's ConfigStore.

The samplers are the Optuna sweeper plugin's public ConfigStore entries
(``hydra/sweeper/sampler=tpe|random|cmaes|...``). No ``from __future__ import annotations``:
OmegaConf reads these annotations at run time.
"""

from dataclasses import dataclass, field
from typing import Any

import hydra_plugins.hydra_optuna_sweeper.config  # noqa: F401  (registers the sampler configs)
from hydra.core.config_store import ConfigStore
from omegaconf import MISSING


@dataclass
class AdaptOptunaSweeperConf:
    _target_: str = "hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper"
    defaults: list[Any] = field(default_factory=lambda: [{"sampler": "tpe"}])

    # an Optuna sampler config (``_target_`` and its arguments); ``seed`` seeds every trial's
    sampler: Any = MISSING

    # the thesis maximises the average reward
    direction: str = "maximize"

    # SQLAlchemy URL; null: $ADAPT_SWEEP_STORAGE or sqlite:///<home>/optuna.db (adapt.tracking.home)
    storage: str | None = None

    # null: <experiment_name>/<algorithm>-<objective>/<env>-n<N> of the composed trial config
    study_name: str | None = None

    # trials that must end COMPLETE in the study; a re-run only runs the missing ones
    n_trials: int = 20

    # trials asked and launched together; null: hydra.launcher.n_jobs if set, else 1
    n_jobs: int | None = None

    # stop the sweep when more than this fraction of one batch fails (1.0: never stop)
    max_failure_rate: float = 1.0

    # the search space, in Hydra's sweep syntax: key -> "int(interval(1, 100))", "choice(a,b)"
    params: dict[str, str] | None = None

    # seconds between heartbeats of running trials; a RUNNING trial without a heartbeat for
    # grace_period seconds (null: 3 x heartbeat_interval) belongs to a dead sweep: FAIL
    heartbeat_interval: int = 10
    grace_period: int | None = None


ConfigStore.instance().store(
    group="hydra/sweeper",
    name="adapt_optuna",
    node=AdaptOptunaSweeperConf,
    provider="adapt",
)
