"""A sweep from Python (a script, a notebook): ``python -m adapt.train --multirun <overrides>``
in this process (Hydra's own multirun, so the Optuna sweeper of a preset's
``hydra/sweeper: adapt_optuna`` runs as from the command line), returning its study's best trial
and its MLflow parent run::

    from adapt.api import sweep

    result = sweep(["experiment=<contour preset>", "hydra.sweeper.n_trials=4", "sweep.seeds=1"])
    result.best_value, result.best_params, result.parent_run_id
"""

from __future__ import annotations

import datetime
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import OmegaConf

from adapt.run.config import ConfigError
from adapt.sweeps.studies import hydra_quoted

#: what the sweeper writes into the sweep's folder (``hydra.sweep.dir``) when it ends
RESULTS_FILE = "optimization_results.yaml"


@dataclass(frozen=True)
class SweepResult:
    """An Optuna sweep's study, best trial and MLflow parent run."""

    study: str
    best_value: float
    best_params: dict[str, object]
    complete: int
    failed: int
    #: the sweep's MLflow parent run: trials and their seeds' runs are its children
    parent_run_id: str
    #: its folder (``hydra.sweep.dir``): each job's Hydra output, the contour PNG
    sweep_dir: Path


def sweep(overrides: Sequence[str]) -> SweepResult:
    """Run the Optuna sweep of ``overrides`` (an experiment preset extending ``_sweep``, or
    ``hydra/sweeper=adapt_optuna`` with ``hydra.sweeper.params``) as ``python -m adapt.train
    --multirun <overrides>`` does, in this process. Without ``hydra.sweep.dir`` among them, the
    sweep's folder is ``multirun/<date>/<time>`` in the current folder, as Hydra's default.

    Raises :class:`~adapt.run.config.ConfigError` on bad input (the CLI's one line) and
    RuntimeError where the sweep ended without a completed trial (its messages on stderr).
    """
    from adapt.run.cli import cli

    argv = [str(o) for o in overrides if str(o) not in ("--multirun", "-m")]
    given = [o for o in argv if o.split("=", 1)[0] == "hydra.sweep.dir"]
    if given:  # the user's override, in Hydra's syntax (quoted or not)
        sweep_dir = Path(str(OverridesParser.create().parse_override(given[-1]).value()))
    else:
        now = datetime.datetime.now()
        folder = Path("multirun") / now.strftime("%Y-%m-%d") / now.strftime("%H-%M-%S.%f")
        sweep_dir = folder.resolve()
        argv.append(f"hydra.sweep.dir={hydra_quoted(str(sweep_dir))}")  # a path is data
    try:
        cli(["--multirun", *argv])
    except SystemExit as stop:
        if stop.code == 2:
            raise ConfigError(f"{' '.join(argv)}: refused (the reason is on stderr)") from None
        if stop.code not in (0, None):
            raise RuntimeError(f"the sweep ended with exit status {stop.code}") from None
    results = sweep_dir / RESULTS_FILE
    if not results.is_file():
        raise RuntimeError(f"the sweep wrote no {RESULTS_FILE} in {sweep_dir}: no trial completed")
    found = OmegaConf.to_container(OmegaConf.load(results))
    return SweepResult(
        study=str(found["study"]),
        best_value=float(found["best_value"]),
        best_params=dict(found["best_params"]),
        complete=int(found["complete"]),
        failed=int(found["failed"]),
        parent_run_id=str(found["parent_run_id"]),
        sweep_dir=sweep_dir,
    )
