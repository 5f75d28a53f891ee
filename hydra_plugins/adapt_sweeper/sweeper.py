"""The Hydra plugin class; the work is done by :class:`adapt.sweep.ResumableOptunaSweep`.

Heavy imports (optuna, mlflow, torch) happen in ``setup``/``sweep`` only, because Hydra imports
every plugin module whenever any app starts.
"""

from __future__ import annotations

from typing import Any

from hydra.types import HydraContext, TaskFunction
from hydra_plugins.hydra_optuna_sweeper.optuna_sweeper import OptunaSweeper
from omegaconf import DictConfig


class AdaptOptunaSweeper(OptunaSweeper):
    """``OptunaSweeper`` with resume, stale-trial recovery, no repeated trials and MLflow runs."""

    def __init__(
        self, heartbeat_interval: int, grace_period: int | None, **optuna_kwargs: Any
    ) -> None:
        from adapt.sweep import ResumableOptunaSweep

        self.sweeper = ResumableOptunaSweep(
            heartbeat_interval=heartbeat_interval, grace_period=grace_period, **optuna_kwargs
        )

    def setup(
        self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig
    ) -> None:
        self.sweeper.setup(hydra_context=hydra_context, task_function=task_function, config=config)

    def sweep(self, arguments: list[str]) -> None:
        return self.sweeper.sweep(arguments)
