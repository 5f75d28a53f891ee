"""Structured config of ``hydra/sweeper=adapt_optuna``, registered in Hydra's ConfigStore;
its fields' rules (``metadata``) are what :func:`validate_sweeper` checks.

The samplers are the Optuna sweeper plugin's public ConfigStore entries
(``hydra/sweeper/sampler=tpe|random|cmaes|...``). No ``from __future__ import annotations``:
OmegaConf reads these annotations at run time.
"""

from dataclasses import dataclass, field
from typing import Any

import hydra_plugins.hydra_optuna_sweeper.config  # noqa: F401  (registers the sampler configs)
from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig

from adapt.core.checks import integer, number, one_of, rule, rules_of
from adapt.run.config import check_node


@dataclass
class AdaptOptunaSweeperConf:
    _target_: str = "hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper"
    defaults: list[Any] = field(default_factory=lambda: [{"sampler": "tpe"}])

    # an Optuna sampler config (``_target_`` and its arguments); ``seed`` seeds every trial's
    sampler: Any = MISSING

    # the thesis maximises the average reward
    direction: str = field(default="maximize", metadata=rule(one_of(("maximize", "minimize"))))

    # SQLAlchemy URL; null: $ADAPT_SWEEP_STORAGE or sqlite:///<home>/optuna.db
    # (adapt.run.tracking.home)
    storage: str | None = None

    # null: <experiment_name>/<algorithm>-<objective>/<env>-n<N> of the composed trial config
    study_name: str | None = None

    # trials that must end COMPLETE in the study; a re-run only runs the missing ones
    n_trials: int = field(default=20, metadata=rule(integer(1)))

    # trials asked and launched together; null: hydra.launcher.n_jobs if set, else 1
    n_jobs: int | None = field(default=None, metadata=rule(integer(1).or_null()))

    # stop the sweep when more than this fraction of one batch fails (1.0: never stop)
    max_failure_rate: float = field(
        default=1.0, metadata=rule(number(0.0, 1.0, high_open=False))
    )

    # the search space, in Hydra's sweep syntax: key -> "int(interval(1, 100))", "choice(a,b)"
    params: dict[str, str] | None = None

    # seconds between heartbeats of running trials; a RUNNING trial without a heartbeat for
    # grace_period seconds (null: 3 x heartbeat_interval) belongs to a dead sweep: FAIL
    heartbeat_interval: int = field(default=10, metadata=rule(integer(1)))
    grace_period: int | None = field(default=None, metadata=rule(integer(1).or_null()))


def validate_sweeper(sweeper: DictConfig) -> None:
    """Check ``hydra.sweeper`` against its fields' rules (one-line ``ConfigError``)."""
    check_node(sweeper, rules_of(AdaptOptunaSweeperConf), "hydra.sweeper.")


ConfigStore.instance().store(
    group="hydra/sweeper",
    name="adapt_optuna",
    node=AdaptOptunaSweeperConf,
    provider="adapt",
)
