"""Config schema: every rule a value must obey, checked in one place before any compute.

A violation raises :class:`ConfigError` whose message is one line naming the key, the value
and what is allowed, e.g. ``algorithm.gamma=1.5: must be a number in [0, 1)``.
Also registers the OmegaConf resolvers the configs use.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
from hydra.utils import get_class
from omegaconf import DictConfig, OmegaConf

import adapt.envs  # noqa: F401  (registers the adapt/ ids checked by env.id)

CONF_DIR = Path(__file__).resolve().parents[1] / "conf"


class ConfigError(ValueError):
    """An invalid configuration value."""


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


@dataclass(frozen=True)
class Rule:
    check: Callable[[Any], bool]
    allowed: str


def integer(minimum: int, optional: bool = False) -> Rule:
    text = f"an integer >= {minimum}" + (" or null" if optional else "")
    return Rule(lambda v: (optional and v is None) or (_is_int(v) and v >= minimum), text)


def number(
    low: float, high: float = math.inf, low_open: bool = False, high_open: bool = True
) -> Rule:
    def check(v: Any) -> bool:
        if not _is_number(v):
            return False
        above = v > low if low_open else v >= low
        below = v < high if high_open else v <= high
        return above and below

    left, right = "(" if low_open else "[", ")" if high_open else "]"
    high_text = "inf" if math.isinf(high) else f"{high:g}"
    return Rule(check, f"a number in {left}{low:g}, {high_text}{right}")


def one_of(options: Sequence[str]) -> Rule:
    return Rule(lambda v: v in options, "one of " + ", ".join(options))


BOOLEAN = Rule(lambda v: isinstance(v, bool), "true or false")

#: Rules by dotted key; a key absent from the composed config is not checked.
SCHEMA: dict[str, Rule] = {
    "seed": integer(0),
    "experiment_name": Rule(lambda v: isinstance(v, str) and bool(v), "a non-empty string"),
    "env.id": Rule(lambda v: isinstance(v, str) and v in gym.registry,
                   "a registered gymnasium env id (see gymnasium.pprint_registry())"),
    "n": integer(1, optional=True),
    "total_timesteps": integer(1),
    "threads": integer(1),
    "progress": BOOLEAN,
    "env_sized": BOOLEAN,
    "eval.every": integer(1),
    "eval.episodes": integer(1),
    "eval.max_steps": integer(1),
    "eval.every_epochs": integer(1),
    "algorithm.gamma": number(0.0, 1.0),
    "algorithm.batch_size": integer(1),
    "algorithm.epochs": integer(1),
    "algorithm.temperature": number(0.0, low_open=True),
    "algorithm.ridge": number(0.0, low_open=True),
    "algorithm.buffer_size": integer(1, optional=True),
    "algorithm.pseudo_count": number(0.0),
    "algorithm.pseudo_count_per_batch": BOOLEAN,
    "algorithm.buffer_trim_excess": BOOLEAN,
    "algorithm.max_episode_steps": integer(1, optional=True),
    "algorithm.absorbing_terminal": BOOLEAN,
    "algorithm.objective": one_of(("consistent", "printed")),
    "algorithm.offline": BOOLEAN,
    "algorithm.perfect_model": BOOLEAN,
    "algorithm.eval_every": integer(1),
    "algorithm.n_envs": integer(1),
    "optimizer.lr": number(0.0, low_open=True),
    "features.num_features": integer(1),
    "features.kernel": one_of(("gaussian", "laplace", "cauchy")),
    "features.sine": BOOLEAN,
    "features.bandwidth": number(0.0, low_open=True),
    "features.seed": integer(0),
    "features.dense": BOOLEAN,
    "sweep.seeds": integer(1),
    "features.max_transitions": integer(1),
}


#: Rules of the Optuna sweeper's own options (``hydra.sweeper.<key>``, hydra_plugins/adapt_sweeper).
SWEEPER_SCHEMA: dict[str, Rule] = {
    "n_trials": integer(1),
    "n_jobs": integer(1, optional=True),
    "direction": one_of(("maximize", "minimize")),
    "max_failure_rate": number(0.0, 1.0, high_open=False),
    "heartbeat_interval": integer(1),
    "grace_period": integer(1, optional=True),
}


def validate_sweeper(sweeper: DictConfig) -> None:
    """Check ``hydra.sweeper`` against :data:`SWEEPER_SCHEMA` (one-line :class:`ConfigError`)."""
    for key, rule in SWEEPER_SCHEMA.items():
        value = sweeper.get(key)
        if key in sweeper and not rule.check(value):
            raise ConfigError(f"hydra.sweeper.{key}={value}: must be {rule.allowed}")


def _missing() -> object:
    return object()


def validate(cfg: DictConfig) -> None:
    """Check the composed config against :data:`SCHEMA` and the cross-key rules."""
    for key, rule in SCHEMA.items():
        absent = _missing()
        value = OmegaConf.select(cfg, key, default=absent, throw_on_missing=False)
        if value is absent:
            parent, _, leaf = key.rpartition(".")
            node = OmegaConf.select(cfg, parent) if parent else cfg
            if isinstance(node, DictConfig) and OmegaConf.is_missing(node, leaf):
                raise ConfigError(f"{key}=???: must be set to {rule.allowed}")
            continue
        if not rule.check(value):
            raise ConfigError(f"{key}={value}: must be {rule.allowed}")
    features = cfg.get("features")
    if features is not None and features.get("sine") and features.num_features % 2:
        raise ConfigError(
            f"features.num_features={features.num_features}: must be even with features.sine=true"
        )
    if cfg.get("n") is not None and not cfg.get("env_sized", False):  # the env file says
        raise ConfigError(f"n={cfg.n}: env {cfg.env.get('id', '?')} has no size parameter; drop n")


def validate_spaces(cfg: DictConfig, env: gym.Env) -> None:
    """Rules that need the env's spaces: tabular features and algorithms need Discrete ones."""
    if not isinstance(env.action_space, gym.spaces.Discrete):
        raise ConfigError(f"env.id={env.spec.id if env.spec else env}: needs Discrete actions")
    features_class = get_class(cfg.features._target_)
    if getattr(features_class, "tabular", False) and not isinstance(
        env.observation_space, gym.spaces.Discrete
    ):
        raise ConfigError(
            f"features={cfg.features._target_.split('.')[-2]}: needs a Discrete observation "
            f"space, {env.spec.id if env.spec else 'env'} has {env.observation_space}; use "
            "features=rff"
        )


def check_group_choices(argv: Sequence[str]) -> None:
    """Reject ``group=option`` overrides naming no file in ``conf/<group>/``, in one line.

    Hydra itself reports a missing option over several lines; sweep syntax and Hydra's own
    groups (``hydra/launcher=joblib``, from its plugins) are left to Hydra.
    """
    for arg in argv:
        key, sep, value = arg.partition("=")
        key = key.lstrip("+~")
        group_dir = CONF_DIR / key
        if key.startswith("hydra/"):
            continue
        if not sep or not group_dir.is_dir() or any(c in value for c in ",()[]*"):
            continue
        if value in ("", "null"):
            continue
        if not (group_dir / f"{value}.yaml").is_file():
            options = sorted(p.stem for p in group_dir.glob("*.yaml"))
            raise ConfigError(f"{key}={value}: unknown {key}; choose one of {', '.join(options)}")


def _frozenlake_map(n: int) -> list[str]:
    from adapt.envs import frozenlake_map

    return frozenlake_map(int(n))


OmegaConf.register_new_resolver("adapt.mul", lambda a, b: int(a) * int(b), replace=True)
OmegaConf.register_new_resolver("adapt.sub", lambda a, b: int(a) - int(b), replace=True)
OmegaConf.register_new_resolver("adapt.frozenlake_map", _frozenlake_map, replace=True)
