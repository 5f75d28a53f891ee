"""Config checks, before any compute: each value against the rule of whoever takes it (the
algorithm's and the features' constructors, :mod:`adapt.core.checks`; the run's own keys, the
structured :data:`RUN_KEYS`).

A violation raises :class:`ConfigError` whose message is one line naming the key, the value
and what is allowed, e.g. ``algorithm.gamma=1.5: must be a number in [0, 1)``.
Also registers the OmegaConf resolvers the configs use.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
from hydra.utils import get_class
from omegaconf import DictConfig, OmegaConf, open_dict

import adapt.core.envs  # noqa: F401  (registers the adapt/ ids checked by env.id)
from adapt.core.checks import BOOLEAN, Rule, integer, joint_rules_of, number, rule, rules_of

CONF_DIR = Path(__file__).resolve().parents[1] / "conf"  # shipped with the package


#: the root key of a run group's pipeline block (CONTRIBUTING.md, "Run groups"): how the DVC
#: pipeline runs and draws the group; never part of a run's config
PIPELINE_KEY = "pipeline"


class ConfigError(ValueError):
    """An invalid configuration value."""


def run_config(cfg: DictConfig) -> DictConfig:
    """A copy of ``cfg`` without the preset's pipeline block (:data:`PIPELINE_KEY`): what a run
    is (its MLflow params, its job identity)."""
    out = cfg.copy()
    if PIPELINE_KEY in out:
        with open_dict(out):
            out.pop(PIPELINE_KEY)
    return out


def _registered(value: Any) -> bool:
    return isinstance(value, str) and value in gym.registry


def _text(value: Any) -> bool:
    return isinstance(value, str) and bool(value)


# The run's own keys, which no constructor takes (the algorithm's and the features' rules are
# their constructors' own, :func:`adapt.core.checks.rules_of`; optimizers are torch's).


@dataclass(frozen=True)
class RunKeys:
    """The root keys of ``conf/train.yaml`` and the env files."""

    seed: int = field(default=0, metadata=rule(integer(0)))
    experiment_name: str = field(default="adapt", metadata=rule(Rule(_text, "a non-empty string")))
    n: int | None = field(default=None, metadata=rule(integer(1).or_null()))
    env_sized: bool = field(default=False, metadata=rule(BOOLEAN))
    total_timesteps: int = field(default=1, metadata=rule(integer(1)))
    threads: int = field(default=1, metadata=rule(integer(1)))
    progress: bool = field(default=True, metadata=rule(BOOLEAN))


@dataclass(frozen=True)
class EvalKeys:
    """``eval.*``: the evaluation's schedule and episodes."""

    every: int = field(default=1000, metadata=rule(integer(1)))
    episodes: int = field(default=10, metadata=rule(integer(1)))
    max_steps: int = field(default=500, metadata=rule(integer(1)))
    every_epochs: int = field(default=10, metadata=rule(integer(1)))


@dataclass(frozen=True)
class EnvKeys:
    """``env.*`` that every env has (the rest are its constructor's)."""

    id: str = field(
        default="",
        metadata=rule(
            Rule(_registered, "a registered gymnasium env id (see gymnasium.pprint_registry())")
        ),
    )


@dataclass(frozen=True)
class OptimizerKeys:
    """``optimizer.*``: torch's optimizers allow lr = 0; a run with it would not learn."""

    lr: float = field(default=0.01, metadata=rule(number(0.0, low_open=True)))


@dataclass(frozen=True)
class SweepKeys:
    """``sweep.*`` of a sweep's trial (conf/experiment/_sweep.yaml)."""

    seeds: int = field(default=3, metadata=rule(integer(1)))


#: config node → the structured keys checked there
RUN_KEYS: dict[str, type] = {
    "": RunKeys,
    "eval": EvalKeys,
    "env": EnvKeys,
    "optimizer": OptimizerKeys,
    "sweep": SweepKeys,
}


def check_node(node: DictConfig, rules: dict[str, Rule], prefix: str) -> None:
    """Check the keys of ``node`` that ``rules`` name (absent keys are not checked)."""
    for key, checked in rules.items():
        if key not in node.keys():  # (``in node`` is false for a missing ``???`` value)
            continue
        if OmegaConf.is_missing(node, key):
            raise ConfigError(f"{prefix}{key}=???: must be set to {checked.allowed}")
        value = node[key]
        if not checked.check(value):
            raise ConfigError(f"{prefix}{key}={value}: must be {checked.allowed}")


def _constructor_class(node: DictConfig) -> type | None:
    target = node.get("_target_")
    if not isinstance(target, str):
        return None
    try:
        return get_class(target)
    except (ImportError, AttributeError, ValueError, TypeError):
        return None  # e.g. gymnasium.make, a function: its kwargs are the env's


def validate(cfg: DictConfig) -> None:
    """Check the composed config: the run's keys (:data:`RUN_KEYS`), the algorithm's and the
    features' against their constructors' own rules, and the cross-key rules."""
    for path, keys in RUN_KEYS.items():
        node = OmegaConf.select(cfg, path) if path else cfg
        if isinstance(node, DictConfig):
            check_node(node, rules_of(keys), f"{path}." if path else "")
    for path in ("algorithm", "features"):
        node = cfg.get(path)
        if isinstance(node, DictConfig):
            klass = _constructor_class(node)
            check_node(node, rules_of(klass) if klass else {}, f"{path}.")
            for joint in joint_rules_of(klass) if klass else ():
                complaint = joint.breach(node, f"{path}.")
                if complaint:
                    raise ConfigError(complaint)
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
    """Reject ``group=option`` overrides naming no file in ``adapt/conf/<group>/``, in one line.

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
            options = ", ".join(group_options(key))
            raise ConfigError(f"{key}={value}: unknown {key}; choose one of {options}")


def group_options(group: str) -> list[str]:
    """The choices of a config group (``adapt/conf/<group>/*.yaml``) but its bases (``_*``)."""
    return sorted(p.stem for p in (CONF_DIR / group).glob("*.yaml") if not p.stem.startswith("_"))


def _frozenlake_map(n: int) -> list[str]:
    from adapt.core.envs import frozenlake_map

    return frozenlake_map(int(n))


OmegaConf.register_new_resolver("adapt.mul", lambda a, b: int(a) * int(b), replace=True)
OmegaConf.register_new_resolver("adapt.sub", lambda a, b: int(a) - int(b), replace=True)
OmegaConf.register_new_resolver("adapt.frozenlake_map", _frozenlake_map, replace=True)


def _tracking_uri() -> str:
    """The MLflow store of this process (``${adapt.tracking_uri:}``: remote launchers hand it to
    their workers)."""
    from adapt.run.tracking import tracking_uri

    return tracking_uri()


OmegaConf.register_new_resolver("adapt.tracking_uri", _tracking_uri, replace=True)
