"""Structured config of ``hydra/sweeper=adapt_optuna``, registered in Hydra's ConfigStore;
its fields' rules (``metadata``) are what :func:`validate_sweeper` checks.

The samplers and pruners are this plugin's own ``_target_`` configs,
``hydra/sweeper/sampler=tpe|random|cmaes|gp|qmc|nsgaii`` (the keys hydra-optuna-sweeper 1.3
documents: a config written for it runs unchanged) and ``hydra/sweeper/pruner=none|median|
percentile|successive_halving|hyperband|threshold`` (hydra-optuna-sweeper has none), on the
arguments of Optuna's samplers and pruners today. ``null`` leaves an argument at Optuna's
default. No ``from __future__ import annotations``: OmegaConf reads these annotations at run
time.
"""

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig

from adapt.core.checks import integer, number, one_of, rule, rules_of
from adapt.run.config import check_node


@dataclass
class TPESamplerConf:
    """optuna.samplers.TPESampler (the default)."""

    _target_: str = "optuna.samplers.TPESampler"
    seed: int | None = None
    # null: Optuna's default (Optuna 4 deprecates setting these four)
    consider_prior: bool | None = None
    prior_weight: float | None = None
    consider_magic_clip: bool | None = None
    consider_endpoints: bool | None = None
    n_startup_trials: int = 10
    n_ei_candidates: int = 24
    multivariate: bool = False
    group: bool = False
    warn_independent_sampling: bool | None = None
    # proposals of a batch's parallel trials kept apart (Optuna's advice for n_jobs > 1)
    constant_liar: bool = False


@dataclass
class RandomSamplerConf:
    """optuna.samplers.RandomSampler."""

    _target_: str = "optuna.samplers.RandomSampler"
    seed: int | None = None


@dataclass
class CmaEsSamplerConf:
    """optuna.samplers.CmaEsSampler."""

    _target_: str = "optuna.samplers.CmaEsSampler"
    seed: int | None = None
    x0: dict[str, Any] | None = None
    sigma0: float | None = None
    n_startup_trials: int = 1
    warn_independent_sampling: bool = True
    consider_pruned_trials: bool = False
    restart_strategy: str | None = None
    popsize: int | None = None
    inc_popsize: int = -1
    use_separable_cma: bool = False
    with_margin: bool = False
    lr_adapt: bool = False


@dataclass
class GPSamplerConf:
    """optuna.samplers.GPSampler (Gaussian-process Bayesian optimisation; torch)."""

    _target_: str = "optuna.samplers.GPSampler"
    seed: int | None = None
    n_startup_trials: int = 10
    deterministic_objective: bool = False
    warn_independent_sampling: bool = True


@dataclass
class QMCSamplerConf:
    """optuna.samplers.QMCSampler (a quasi-random Sobol or Halton sequence)."""

    _target_: str = "optuna.samplers.QMCSampler"
    seed: int | None = None
    qmc_type: str = "sobol"
    scramble: bool = False
    warn_asynchronous_seeding: bool = True
    warn_independent_sampling: bool = True


@dataclass
class NSGAIISamplerConf:
    """optuna.samplers.NSGAIISampler."""

    _target_: str = "optuna.samplers.NSGAIISampler"
    seed: int | None = None
    population_size: int = 50
    mutation_prob: float | None = None
    crossover_prob: float = 0.9
    swapping_prob: float = 0.5


SAMPLERS = {
    "tpe": TPESamplerConf,
    "random": RandomSamplerConf,
    "cmaes": CmaEsSamplerConf,
    "gp": GPSamplerConf,
    "qmc": QMCSamplerConf,
    "nsgaii": NSGAIISamplerConf,
}


@dataclass
class NopPrunerConf:
    """optuna.pruners.NopPruner (the default): no trial is pruned."""

    _target_: str = "optuna.pruners.NopPruner"


@dataclass
class MedianPrunerConf:
    """optuna.pruners.MedianPruner: pruned below the median of the other trials at a step."""

    _target_: str = "optuna.pruners.MedianPruner"
    n_startup_trials: int = 5
    n_warmup_steps: int = 0
    interval_steps: int = 1
    n_min_trials: int = 1


@dataclass
class PercentilePrunerConf(MedianPrunerConf):
    """optuna.pruners.PercentilePruner: the median pruner's arguments and a ``percentile``."""

    _target_: str = "optuna.pruners.PercentilePruner"
    percentile: float = 25.0


@dataclass
class SuccessiveHalvingPrunerConf:
    """optuna.pruners.SuccessiveHalvingPruner (asynchronous successive halving)."""

    _target_: str = "optuna.pruners.SuccessiveHalvingPruner"
    min_resource: Any = "auto"
    reduction_factor: int = 4
    min_early_stopping_rate: int = 0
    bootstrap_count: int = 0


@dataclass
class HyperbandPrunerConf:
    """optuna.pruners.HyperbandPruner."""

    _target_: str = "optuna.pruners.HyperbandPruner"
    min_resource: int = 1
    max_resource: Any = "auto"
    reduction_factor: int = 3
    bootstrap_count: int = 0


@dataclass
class ThresholdPrunerConf:
    """optuna.pruners.ThresholdPruner: pruned outside [lower, upper]."""

    _target_: str = "optuna.pruners.ThresholdPruner"
    lower: float | None = None
    upper: float | None = None
    n_warmup_steps: int = 0
    interval_steps: int = 1


#: ``hydra/sweeper/pruner=<name>``: a trial's steps are its seeds (adapt.sweeps.pruning)
PRUNERS = {
    "none": NopPrunerConf,
    "median": MedianPrunerConf,
    "percentile": PercentilePrunerConf,
    "successive_halving": SuccessiveHalvingPrunerConf,
    "hyperband": HyperbandPrunerConf,
    "threshold": ThresholdPrunerConf,
}


@dataclass
class AdaptOptunaSweeperConf:
    _target_: str = "hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper"
    defaults: list[Any] = field(default_factory=lambda: [{"sampler": "tpe"}, {"pruner": "none"}])

    # an Optuna sampler config (``_target_`` and its arguments); ``seed`` seeds every trial's
    sampler: Any = MISSING

    # an Optuna pruner config; a trial's steps are its seeds (sweep.seeds): after each seed but
    # the last it reports the mean final return so far, and a pruned trial runs no more seeds
    pruner: Any = MISSING

    # the thesis maximises the average reward
    direction: str = field(default="maximize", metadata=rule(one_of(("maximize", "minimize"))))

    # SQLAlchemy URL or an Optuna journal file (a path ending in .log); null:
    # $ADAPT_SWEEP_STORAGE or sqlite:///<home>/optuna.db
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


for _group, _nodes in (("sampler", SAMPLERS), ("pruner", PRUNERS)):
    for _name, _node in _nodes.items():
        ConfigStore.instance().store(
            group=f"hydra/sweeper/{_group}", name=_name, node=_node, provider="adapt"
        )
ConfigStore.instance().store(
    group="hydra/sweeper",
    name="adapt_optuna",
    node=AdaptOptunaSweeperConf,
    provider="adapt",
)
