"""One run from Python (a script, a notebook): the same checks, build, training and MLflow
tracking as ``python -m adapt.train``, returning what the run measured::

    from adapt.api import train

    result = train(["env=deepsea", "n=5", "total_timesteps=2000", "progress=false"])
    result.metrics["eval/exact_return"], result.run_id

A user's config folder is Hydra's own ``hydra.searchpath=[file://<dir>]`` among the overrides,
as on the command line. Sweeps: :func:`adapt.sweeps.api.sweep`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from omegaconf import DictConfig, OmegaConf, open_dict

from adapt.run.config import (
    Command,
    ConfigError,
    check_command,
    compose_overrides,
    run_config,
    searchpath_overrides,
)


@dataclass(frozen=True)
class RunResult:
    """What one run measured and where MLflow keeps it."""

    #: the MLflow run's id (``MlflowClient(tracking_uri).get_run(run_id)``)
    run_id: str
    #: ``adapt-consistent/deepsea-n10/seed0``
    run_name: str
    #: the final evaluation: ``eval/return`` and, on envs with a table ``P``,
    #: ``eval/exact_return``
    metrics: dict[str, float]
    #: one row per evaluation checkpoint, with its ``step``
    history: list[dict[str, float]] = field(repr=False)
    #: the MLflow store the run is in
    tracking_uri: str = ""
    #: the run's composed config
    config: DictConfig | None = field(default=None, repr=False)

    @property
    def value(self) -> float | None:
        """The final greedy return: exact where the env has a table ``P``, else sampled."""
        return self.metrics.get("eval/exact_return", self.metrics.get("eval/return"))


def compose(overrides: Sequence[str] = ()) -> tuple[DictConfig, dict[str, str]]:
    """The checked config of one run (``adapt/conf/train.yaml`` with ``overrides``, as
    ``python -m adapt.train`` composes it) and its config-group choices; a bad override raises
    :class:`~adapt.run.config.ConfigError` with the CLI's one line."""
    argv = [str(o) for o in overrides]
    command = Command.parse(argv)
    if command is None or command.multirun or not command.runs:
        raise ConfigError(
            f"{' '.join(argv)}: train() takes the overrides of one run (no Hydra flags); "
            "sweeps: adapt.api.sweep"
        )
    check_command(argv)
    search = searchpath_overrides(argv)
    rest = [o for o in argv if o not in search]
    full = compose_overrides(rest, search, hydra=True)
    choices = {str(k): str(v) for k, v in full.hydra.runtime.choices.items() if v is not None}
    cfg = full.copy()
    with open_dict(cfg):
        cfg.pop("hydra")
    return run_config(cfg), choices


def train(
    overrides: Sequence[str] | DictConfig = (), tags: Mapping[str, str] | None = None
) -> RunResult:
    """Check, build, train and track one run, as ``python -m adapt.train <overrides>`` does.

    Args:
        overrides: the command line's overrides (``["env=deepsea", "n=5"]``, with
            ``hydra.searchpath=[file://<dir>]`` for a user's configs), or a composed config
            (:func:`compose`, ``hydra.compose``, a run's logged ``config.yaml``).
        tags: extra MLflow tags of the run.

    Returns the final metrics, the evaluation history and the MLflow run id
    (:class:`RunResult`). Raises :class:`~adapt.run.config.ConfigError` on bad input (before
    any compute) and :class:`~adapt.core.algorithms.base.NumericalError` on a diverging run.
    """
    from adapt.run.cli import describe, run_tracked
    from adapt.run.tracking import tracking_uri

    if isinstance(overrides, DictConfig):
        cfg, choices = run_config(overrides), {}
        if "hydra" in cfg:  # hydra.compose(..., return_hydra_config=True): its choices
            found = OmegaConf.select(cfg, "hydra.runtime.choices", default=None) or {}
            choices = {str(k): str(v) for k, v in found.items() if v is not None}
            with open_dict(cfg):
                cfg.pop("hydra")
    else:
        cfg, choices = compose(overrides)
    run_tags = dict(tags or {})
    if "experiment" in choices:
        run_tags.setdefault("experiment", choices["experiment"])
    final, history, run_id = run_tracked(cfg, tags=run_tags)
    return RunResult(
        run_id=run_id,
        run_name=describe(cfg, choices)[0],
        metrics=dict(final),
        history=list(history),
        tracking_uri=tracking_uri(),
        config=OmegaConf.create(OmegaConf.to_container(cfg)),
    )
