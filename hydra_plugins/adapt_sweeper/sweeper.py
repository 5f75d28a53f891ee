"""The Hydra plugin class, on Hydra's public :class:`hydra.plugins.sweeper.Sweeper` interface.

Light on purpose: Hydra imports every plugin module whenever any app starts; the work (and
optuna, mlflow, torch) is in :mod:`hydra_plugins.adapt_sweeper._loop`, imported by ``sweep``.
"""

from __future__ import annotations

from typing import Any

from hydra.plugins.sweeper import Sweeper
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig


class AdaptOptunaSweeper(Sweeper):
    """Optuna sweeps with resume, stale-trial recovery, no repeated trials and MLflow runs."""

    def __init__(self, **options: Any) -> None:
        # ``sampler`` arrives instantiated by Hydra; each trial builds its own from the config
        options.pop("sampler", None)
        options.pop("pruner", None)  # likewise: the sweep and its trials build it from the config
        self.options = options

    def setup(
        self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig
    ) -> None:
        from hydra.core.plugins import Plugins

        self.config = config
        self.hydra_context = hydra_context
        self.launcher = Plugins.instance().instantiate_launcher(
            hydra_context=hydra_context, task_function=task_function, config=config
        )

    def sweep(self, arguments: list[str]) -> None:
        from hydra_plugins.adapt_sweeper._loop import run_sweep

        run_sweep(self.config, self.hydra_context, self.launcher, self.options, arguments)
