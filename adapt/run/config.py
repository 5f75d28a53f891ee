"""Config checks, before any compute: each value against the rule of whoever takes it (the
algorithm's and the features' constructors, :mod:`adapt.core.checks`; the run's own keys, the
structured :data:`RUN_KEYS`).

A violation raises :class:`ConfigError` whose message is one line naming the key, the value
and what is allowed, e.g. ``algorithm.gamma=1.5: must be a number in [0, 1)``; a key of a preset
that nothing declares or takes names its file (:func:`check_file_keys`).
Also registers the OmegaConf resolvers the configs use.
"""

from __future__ import annotations

import functools
import importlib
import itertools
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from difflib import get_close_matches
from pathlib import Path
from typing import Any

import gymnasium as gym
from hydra.utils import get_class
from omegaconf import DictConfig, ListConfig, OmegaConf, open_dict

import adapt.core.envs  # noqa: F401  (registers the adapt/ ids checked by env.id)
from adapt.core.checks import (
    BOOLEAN,
    Rule,
    integer,
    joint_rules_of,
    number,
    parameters_of,
    rule,
    rules_of,
)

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
    """A registered id, or gymnasium's ``module:EnvId`` whose module (imported first, as
    ``gymnasium.make`` does: :func:`import_env_module`) registers ``EnvId``."""
    return isinstance(value, str) and value.rpartition(":")[2] in gym.registry


def import_env_module(env_id: Any) -> None:
    """Import the module of a ``module:EnvId`` id (what ``gymnasium.make`` does before it looks
    the id up), so that the ids it registers are checked; one line if it cannot be imported."""
    if not isinstance(env_id, str) or ":" not in env_id:
        return
    module = env_id.split(":", 1)[0]
    try:
        importlib.import_module(module)
    except ImportError as error:
        raise ConfigError(
            f"env.id={env_id}: cannot import module {module} ({error}); put the folder that "
            "holds it on PYTHONPATH"
        ) from None


def _text(value: Any) -> bool:
    return isinstance(value, str) and bool(value)


# The run's own keys, which no constructor takes (the algorithm's and the features' rules are
# their constructors' own, :func:`adapt.core.checks.rules_of`; optimizers are torch's).


#: the largest run seed: :func:`adapt.run.build.build` seeds ``np.random.seed(seed)``, which takes
#: [0, 2**32 - 1] (``torch.manual_seed`` takes [-2**63, 2**64), numpy's generators any int >= 0)
MAX_SEED = 2**32 - 1
SEED_BOUND = "np.random.seed takes seeds below 2**32"


@dataclass(frozen=True)
class RunKeys:
    """The root keys of ``conf/train.yaml`` and the env files."""

    seed: int = field(default=0, metadata=rule(integer(0, MAX_SEED, SEED_BOUND)))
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
            Rule(
                _registered,
                "a registered gymnasium env id, or module:EnvId with a module that registers it "
                "(see gymnasium.pprint_registry())",
            )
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
    #: label -> overrides of each study drawn in the contour PNG (any labels)
    panels: Any = field(default=None, metadata={"open": True})


@dataclass(frozen=True)
class NamesKeys:
    """``names.*``: the names of the choices that group files (or a preset, for a user's own
    group file that sets none) declare; read by :mod:`adapt.run.names`."""

    size: str | None = None
    objective: str | None = None
    env: str | None = None
    env_title: str | None = None
    algorithm: str | None = None
    algorithm_title: str | None = None
    exploration: str | None = None
    features: str | None = None
    optimizer: str | None = None


#: config node → the structured keys checked there (and, for a preset's keys, the keys there)
RUN_KEYS: dict[str, type] = {
    "": RunKeys,
    "eval": EvalKeys,
    "env": EnvKeys,
    "optimizer": OptimizerKeys,
    "sweep": SweepKeys,
    "names": NamesKeys,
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


def constructor_class(node: DictConfig) -> type | None:
    """The class a config node's ``_target_`` names; None for a function or what won't import."""
    from hydra.utils import get_object

    target = node.get("_target_")
    if not isinstance(target, str):
        return None
    try:
        found = get_object(target)
    except (ImportError, AttributeError, ValueError, TypeError):
        return None
    return found if isinstance(found, type) else None  # gymnasium.make: its kwargs are the env's


#: the nodes whose ``_target_`` a run instantiates, and a user's file may name (its own class)
TARGETS = ("env", "algorithm", "features")


def check_targets(cfg: DictConfig) -> None:
    """Every ``_target_`` of :data:`TARGETS` imports (a user's ``mypkg.MyAgent`` on
    PYTHONPATH); one line naming the fix where it does not."""
    from hydra.utils import get_object

    for path in TARGETS:
        target = OmegaConf.select(cfg, f"{path}._target_", default=None)
        if not isinstance(target, str):
            continue
        try:
            get_object(target)
        except Exception as error:  # noqa: BLE001  (Hydra wraps the import's own error)
            cause = error.__cause__ or error
            reason = str(cause).splitlines()[0] if str(cause) else type(cause).__name__
            raise ConfigError(
                f"{path}._target_={target}: cannot import it ({reason}); put the folder of its "
                "package on PYTHONPATH"
            ) from None


def validate(cfg: DictConfig) -> None:
    """Check the composed config: the run's keys (:data:`RUN_KEYS`), the algorithm's and the
    features' against their constructors' own rules, and the cross-key rules."""
    check_targets(cfg)
    env = cfg.get("env")
    if isinstance(env, DictConfig) and "id" in env.keys() and not OmegaConf.is_missing(env, "id"):
        import_env_module(env.id)
    for path, keys in RUN_KEYS.items():
        node = OmegaConf.select(cfg, path) if path else cfg
        if isinstance(node, DictConfig):
            check_node(node, rules_of(keys), f"{path}." if path else "")
    check_constructor_keys(cfg)
    for path in ("algorithm", "features"):
        node = cfg.get(path)
        if isinstance(node, DictConfig):
            klass = constructor_class(node)
            check_node(node, rules_of(klass) if klass else {}, f"{path}.")
            for joint in joint_rules_of(klass) if klass else ():
                complaint = joint.breach(node, f"{path}.")
                if complaint:
                    raise ConfigError(complaint)
    check_size(cfg)
    check_sweep_seeds(cfg)


def check_seed(cfg: DictConfig) -> None:
    """``seed`` (where it is a value) and a sweep's last seed within [0, :data:`MAX_SEED`]."""
    if "seed" in cfg.keys() and not OmegaConf.is_missing(cfg, "seed"):
        if not OmegaConf.is_interpolation(cfg, "seed"):
            check_node(cfg, {"seed": rules_of(RunKeys)["seed"]}, "")
            check_sweep_seeds(cfg)


def check_sweep_seeds(cfg: DictConfig) -> None:
    """A sweep's trial runs seeds ``seed`` to ``seed + sweep.seeds - 1``: the last within
    :data:`MAX_SEED` too."""
    seeds, seed = OmegaConf.select(cfg, "sweep.seeds"), cfg.get("seed")
    if not isinstance(seeds, int) or not isinstance(seed, int) or seed + seeds - 1 <= MAX_SEED:
        return
    raise ConfigError(
        f"seed={seed}: with sweep.seeds={seeds} a trial runs seeds up to {seed + seeds - 1}; "
        f"must be at most {MAX_SEED - seeds + 1} ({SEED_BOUND})"
    )


#: how an env file sizes its env by ``n`` (README, "Your own env"), in the errors' words
SIZED_BY = "env_sized: true and the constructor argument n sets as <argument>: ${n} under env:"


def size_arguments(cfg: DictConfig) -> list[str]:
    """The env's constructor arguments that ``n`` sets: the keys of ``env`` whose value refers
    to ``${n}`` (``size: ${n}``, FrozenLake's ``desc: ${adapt.frozenlake_map:${n}}``)."""
    env = cfg.get("env")
    if not isinstance(env, DictConfig):
        return []
    raw = OmegaConf.to_container(env, resolve=False)
    return [str(k) for k, v in raw.items() if isinstance(v, str) and "${n}" in v.replace(" ", "")]


def env_name(cfg: DictConfig) -> str:
    """The env as errors and tags name it: its ``env.id``, else its constructor (``_target_``)."""
    env = cfg.get("env")
    if not isinstance(env, DictConfig):
        return "?"
    if "id" in env.keys() and not OmegaConf.is_missing(env, "id"):
        return str(env.id)
    return str(env.get("_target_", "?"))


def default_env_name(cfg: DictConfig) -> str | None:
    """The name of an env whose file declares no ``names.env`` (a user's own): its id
    (``mymodule:EnvId`` → ``EnvId``), else its constructor's (``_target_``) last part."""
    env = cfg.get("env")
    if not isinstance(env, DictConfig):
        return None
    if "id" in env.keys() and not OmegaConf.is_missing(env, "id"):
        return str(env.id).rsplit(":", 1)[-1]
    target = env.get("_target_")
    return str(target).rsplit(".", 1)[-1] if target else None


def check_size(cfg: DictConfig) -> None:
    """``n`` sizes an env whose file says so (:data:`SIZED_BY`): ``env_sized: true`` and the
    constructor argument it sets, ``<argument>: ${n}`` under ``env:``."""
    sized, arguments = bool(cfg.get("env_sized", False)), size_arguments(cfg)
    if cfg.get("n") is not None and not sized:
        raise ConfigError(
            f"n={cfg.n}: env {env_name(cfg)} has no size parameter; drop n, or size the env in "
            f"its env file: {SIZED_BY}"
        )
    if sized and not arguments:
        raise ConfigError(
            f"env_sized=true: no key of env refers to n (env {env_name(cfg)}); write the "
            "constructor argument n sets as <argument>: ${n} under env:"
        )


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


SEARCHPATH = "hydra.searchpath"


def searchpath_overrides(argv: Sequence[str]) -> list[str]:
    """The ``hydra.searchpath=[file://<dir>, ...]`` items of a command line: the user's config
    folders that Hydra searches after the packaged ``adapt/conf`` (Hydra's own override)."""
    return [a for a in argv if a.split("=", 1)[0].lstrip("+~") == SEARCHPATH]


def _check_searchpath(search: Sequence[str]) -> None:
    """A ``file://`` entry of ``hydra.searchpath`` must be a folder (Hydra only warns)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    for override in OverridesParser.create().parse_overrides(list(search)):
        value = override.value()
        for entry in value if isinstance(value, list) else [value]:
            text = str(entry)
            if text.startswith("file://") and not Path(text[len("file://") :]).is_dir():
                raise ConfigError(
                    f"{SEARCHPATH}: {text} is not a folder; give an existing config folder as "
                    f"{SEARCHPATH}=[file:///absolute/path]"
                )


class ConfigGroups:
    """The config groups and options that Hydra sees: the packaged ``adapt/conf`` and the
    folders of ``hydra.searchpath`` (``search``: its overrides), through Hydra's config loader
    (``ConfigLoader.get_group_options``, what Hydra's ``--help`` and tab completion list)."""

    def __init__(self, search: Sequence[str] = ()) -> None:
        self.search = list(search)
        self._options: dict[str, list[str]] = {}
        if self.search:
            _check_searchpath(self.search)

    def options(self, group: str) -> list[str]:
        """Every option of ``group`` (bases ``_*`` included); [] where it is no group."""
        if group not in self._options:
            if not self.search:
                folder = CONF_DIR / group
                found = sorted(p.stem for p in folder.glob("*.yaml")) if folder.is_dir() else []
            else:
                found = self._search(group)
            self._options[group] = found
        return self._options[group]

    def _search(self, group: str) -> list[str]:
        from hydra import initialize_config_dir
        from hydra.core.global_hydra import GlobalHydra

        def listed() -> list[str]:
            loader = GlobalHydra.instance().config_loader()
            return sorted(
                loader.get_group_options(group, config_name="train", overrides=self.search)
            )

        if GlobalHydra.instance().is_initialized():
            return listed()
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            return listed()

    def is_group(self, key: str) -> bool:
        return bool(key) and "." not in key and bool(self.options(key))

    def choices(self, group: str) -> list[str]:
        """The choices of ``group`` but its bases (``_*``)."""
        return [o for o in self.options(group) if not o.rsplit("/", 1)[-1].startswith("_")]


def check_group_choices(argv: Sequence[str], groups: ConfigGroups | None = None) -> None:
    """Reject ``group=option`` overrides naming no config of ``<group>/`` in the packaged
    ``adapt/conf`` or a folder of ``hydra.searchpath``, in one line.

    Hydra itself reports a missing option over several lines. A list of options
    (``algorithm=adapt,ppo``) has each checked; other sweep syntax and Hydra's own groups
    (``hydra/launcher=joblib``, from its plugins) are left to Hydra.
    """
    groups = groups or ConfigGroups(searchpath_overrides(argv))
    for arg in argv:
        key, sep, values = arg.partition("=")
        key = key.lstrip("+~")
        if key.startswith("hydra") or not sep or any(c in values for c in "()[]*"):
            continue
        if not groups.is_group(key):
            continue
        for value in values.split(","):  # a choice sweep: each of its options
            if value in ("", "null") or value in groups.options(key):
                continue
            options = ", ".join(groups.choices(key))
            where = " (adapt/conf and hydra.searchpath)" if groups.search else ""
            raise ConfigError(f"{key}={value}: unknown {key}{where}; choose one of {options}")


def group_options(group: str, search: Sequence[str] = ()) -> list[str]:
    """The choices of a config group (``adapt/conf/<group>/*.yaml``, and with ``search``, the
    ``hydra.searchpath`` overrides, its folders' too) but its bases (``_*``)."""
    return ConfigGroups(search).choices(group)


#: what :func:`adapt.run.build.build` passes the constructors itself: never config keys
BUILD_ARGUMENTS = {
    "algorithm": ("env", "features", "optimizer", "seed"),
    "features": ("observation_space", "action_space"),
}
#: a constructor that takes any keyword and hands it to the class a config names here
#: (``algorithm_class: stable_baselines3.PPO``) takes that class's keywords, but those it sets
FORWARDED_TO = "algorithm_class"
SET_BY_FORWARDER = ("policy", "env", "seed", "device", "verbose")


def constructor_keys(path: str, node: DictConfig) -> list[str] | None:
    """The keys node ``path`` (``algorithm``, ``features``) may hold: its constructor's keyword
    parameters but those the build passes; None if it takes any keyword (or has no class)."""
    klass = constructor_class(node)
    if klass is None:
        return None
    names, open_ = parameters_of(klass)
    names = [n for n in names if n not in BUILD_ARGUMENTS.get(path, ())]
    forwarded = node.get(FORWARDED_TO) if FORWARDED_TO in names else None
    if open_ and isinstance(forwarded, str):
        try:
            more, open_ = parameters_of(get_class(forwarded))
        except (ImportError, AttributeError, ValueError, TypeError):
            return None
        names += [n for n in more if n not in names and n not in SET_BY_FORWARDER]
    return None if open_ else names


def check_constructor_keys(cfg: DictConfig) -> None:
    """Refuse a key of ``algorithm`` or ``features`` (``+algorithm.bach_size=10``) that its
    constructor does not take, in one line naming the nearest it does take."""
    for path in BUILD_ARGUMENTS:
        node = cfg.get(path)
        if not isinstance(node, DictConfig):
            continue
        accepted = constructor_keys(path, node)
        if accepted is None:
            continue
        keys = [str(k) for k in node.keys()]
        for key in keys:
            if not key.startswith("_") and key not in accepted:
                ordered = [k for k in keys if k in accepted]
                ordered += [k for k in accepted if k not in ordered]
                raise ConfigError(no_such_key(f"{path}.{key}", ordered, listed=True))


def no_such_key(key: str, candidates: Sequence[str], listed: bool, hint: str = "") -> str:
    """``algorithm.bach_size: no such key; did you mean algorithm.batch_size? (algorithm's keys:
    batch_size, epochs, ...)``: the nearest of ``candidates`` (the keys beside the last part of
    ``key``, :func:`difflib.get_close_matches`) and, with ``listed``, all of them. ``hint``
    (``+``) goes before the suggestion: a key to add."""
    parent, _, leaf = key.rpartition(".")
    shown = [str(c) for c in candidates if not str(c).startswith("_")]
    match = get_close_matches(leaf, shown, n=1)
    text = f"{key}: no such key"
    if match:
        text += f"; did you mean {hint}{parent + '.' if parent else ''}{match[0]}?"
    if listed and shown:
        owner = "root" if not parent else f"{parent}'" if parent.endswith("s") else f"{parent}'s"
        text += f" ({owner} keys: {', '.join(shown)})"
    return text


def missing_key(cfg: DictConfig, key: str, value: str | None = None) -> str | None:
    """Why ``key`` (``algorithm.bach_size``) is not a key of ``cfg``, in one line naming the
    nearest one (:func:`no_such_key`); None if it is one. ``value``: the override's (None: a
    deletion), for the hint to add (``+key=value``) a keyword the constructor takes that the
    config leaves out."""
    node: Any = cfg
    parts = key.split(".")
    for i, part in enumerate(parts):
        if isinstance(node, ListConfig):
            return None  # an index: Hydra checks it
        if not isinstance(node, DictConfig):
            return f"{key}: no such key; {'.'.join(parts[:i])} is a value, not a group"
        if part in node.keys():
            unresolved = OmegaConf.is_interpolation(node, part) or OmegaConf.is_missing(node, part)
            node = None if unresolved else node[part]  # an interpolation counts as a value
            continue
        keys = [str(k) for k in node.keys()]
        if i < len(parts) - 1:  # a group that is not there: the nearest, with the rest of the key
            match = get_close_matches(part, keys, n=1)
            head = ".".join(parts[:i] + [match[0]] + parts[i + 1 :]) if match else None
            return f"{key}: no such key" + (f"; did you mean {head}?" if head else "")
        path = ".".join(parts[:i])
        if path in BUILD_ARGUMENTS and value is not None and not get_close_matches(part, keys, n=1):
            accepted = constructor_keys(path, node)  # imports the class: only on this error
            if accepted is not None and part in accepted:
                return f"{key}: not in the config; add it with +{key}={value}"
            if accepted is not None and get_close_matches(part, accepted, n=1):
                return no_such_key(key, accepted, listed=False, hint="+")
        return no_such_key(key, keys, listed=bool(path) or not get_close_matches(part, keys, n=1))
    return None


#: Hydra's flags after which there is nothing to check here (help, another config, completion)
_HYDRA_OWN = {
    "--help", "-h", "--hydra-help", "--version", "--info", "-i", "--shell-completion", "-sc",
    "--config-path", "-cp", "--config-name", "-cn", "--config-dir", "-cd", "--experimental-rerun",
}
#: at most this many combinations of the options of a multirun's config groups are checked
MAX_COMBINATIONS = 16


@dataclass(frozen=True)
class Command:
    """A ``python -m adapt.train`` command line: its overrides, and whether it is a multirun
    and whether it runs (``--cfg job`` prints the config only)."""

    overrides: tuple[str, ...]
    multirun: bool = False
    runs: bool = True

    @classmethod
    def parse(cls, argv: Sequence[str]) -> Command | None:
        """The command of ``argv``; None where Hydra's own flags leave nothing to check."""
        overrides, multirun, runs = [], False, True
        args = iter(argv)
        for arg in args:
            flag = arg.split("=", 1)[0]
            if flag in _HYDRA_OWN:
                return None
            if flag in ("--multirun", "-m"):
                multirun = True
            elif flag in ("--cfg", "-c", "--package", "-p"):
                runs = runs and flag not in ("--cfg", "-c")
                if "=" not in arg:
                    next(args, None)  # the flag's argument
            elif flag in ("--run", "-r", "--resolve"):
                continue
            elif arg.startswith("-"):
                return None  # a flag of a newer Hydra: its own
            else:
                overrides.append(arg)
        return cls(tuple(overrides), multirun, runs)


def compose_train(overrides: Sequence[str]) -> DictConfig:
    """``conf/train.yaml`` composed with ``overrides``: inside a Hydra app or compose context (a
    sweeper drawing its contour, the CLI) in that one, else on the packaged configs."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.hydra_config import HydraConfig

    overrides = list(overrides)
    if GlobalHydra.instance().is_initialized():
        if HydraConfig.initialized() and not searchpath_overrides(overrides):
            folders = list(HydraConfig.get().searchpath or [])  # the app's user config folders
            if folders:
                overrides.insert(0, f"{SEARCHPATH}=[{','.join(folders)}]")
        return compose("train", overrides=overrides)
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose("train", overrides=overrides)


def compose_overrides(
    overrides: Sequence[str], search: Sequence[str] = (), hydra: bool = False
) -> DictConfig:
    """``conf/train.yaml`` with ``overrides`` and the ``hydra.searchpath`` overrides ``search``
    (Hydra's compose API: what ``@hydra.main`` composes, without Hydra's own node unless
    ``hydra``); a composition error as a :class:`ConfigError`."""
    from hydra import compose, initialize_config_dir
    from hydra.errors import ConfigCompositionException

    try:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            return compose("train", overrides=[*search, *overrides], return_hydra_config=hydra)
    except ConfigCompositionException as error:
        lines = [line.strip() for line in str(error).splitlines() if line.strip()]
        raise ConfigError(" ".join(lines)) from None


def _bad_key(base: DictConfig, overrides: Sequence[Any]) -> str | None:
    """The first of ``overrides`` (Hydra's parsed ones) whose key ``base`` does not have (or
    has, for ``+key=value``), in one line; None if there is none."""
    added: set[str] = set()
    for override in overrides:
        key = override.key_or_group
        there = key in added or missing_key(base, key) is None
        if override.is_add() and there:
            line = override.input_line
            return f"{line}: {key} is already in the config; set it with {line[1:]}"
        if override.is_add() or override.is_force_add():
            added.add(key)
        elif not there:
            value = None if override.is_delete() else override.input_line.split("=", 1)[1]
            return missing_key(base, key, value)
    return None


#: the config group of the presets (the run groups, a user's experiments): each key of theirs
#: must be one that ``conf/train.yaml``, a group file, :data:`RUN_KEYS` or a constructor declares
PRESET_GROUP = "experiment"
#: root nodes whose keys are not the run's: Hydra's own, and a preset's pipeline block
OWN_NODES = ("hydra", PIPELINE_KEY)


@dataclass(frozen=True)
class ConfigFile:
    """One config file of a composition (an entry of Hydra's defaults list): its config path
    (``experiment/<preset>``), where it is, as errors name it, and its keys at its package
    (``algorithm.epochs``), parents before children."""

    name: str
    shown: str
    package: str
    keys: tuple[str, ...]

    @property
    def is_preset(self) -> bool:
        return self.name.split("/", 1)[0] == PRESET_GROUP


def _shown(where: str) -> str:
    """A ``file://`` or ``pkg://`` location as errors name it: ``adapt/conf/...`` for a packaged
    file, else its absolute path (or ``pkg://`` URI)."""
    packaged = f"file://{CONF_DIR}/"
    if where.startswith(packaged):
        return f"adapt/conf/{where[len(packaged) :]}"
    return where[len("file://") :] if where.startswith("file://") else where


def _dotted(node: Any, prefix: str) -> list[str]:
    """The keys of a plain mapping and of its mappings, dotted, parents first."""
    if not isinstance(node, dict):
        return []
    out: list[str] = []
    for key, value in node.items():
        path = f"{prefix}.{key}" if prefix else str(key)
        out += [path, *_dotted(value, path)]
    return out


def _read_file(sources: Sequence[Any], name: str, package: str) -> ConfigFile | None:
    """The file of config path ``name`` in the first of ``sources`` that holds it."""
    import io
    from importlib.resources import files

    group, _, option = name.rpartition("/")
    where = next((w for w in (_source_file(s, group, option) for s in sources) if w), None)
    if where is None:
        return None
    if where.startswith("file://"):
        text = Path(where[len("file://") :]).read_text()
    else:
        module, _, relative = where[len("pkg://") :].partition("/")
        text = files(module.replace("/", ".")).joinpath(relative).read_text()
    raw = OmegaConf.to_container(OmegaConf.load(io.StringIO(text)), resolve=False)
    raw = {k: v for k, v in raw.items() if k != "defaults"} if isinstance(raw, dict) else {}
    return ConfigFile(name, _shown(where), package, tuple(_dotted(raw, package)))


@functools.lru_cache(maxsize=8)
def _config_sources(search: tuple[str, ...]) -> list[Any]:
    """Hydra's config sources (``hydra.runtime.config_sources``) with the ``search`` overrides."""
    return list(compose_overrides([], search, hydra=True).hydra.runtime.config_sources)


def composition_files(overrides: Sequence[str], search: Sequence[str] = ()) -> list[ConfigFile]:
    """The files ``conf/train.yaml`` with ``overrides`` composes (Hydra's defaults list, without
    Hydra's own), in the order Hydra merges them, from the packaged configs and the folders of
    ``hydra.searchpath`` (``search``)."""
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.types import RunMode

    sources = _config_sources(tuple(search))
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        loader = GlobalHydra.instance().config_loader()
        found = loader.compute_defaults_list("train", [*search, *overrides], RunMode.RUN)
    out = []
    for entry in found.defaults:
        path = entry.config_path
        if path is None or path.split("/", 1)[0] == "hydra":
            continue
        read = _read_file(sources, path, entry.package or "")
        if read is not None:
            out.append(read)
    return out


def _references(cfg: DictConfig) -> set[str]:
    """The keys that an interpolation of ``cfg`` names (``${my_lr}``, ``${adapt.mul:${n},5}``)."""
    import re

    texts: list[str] = []

    def walk(value: Any) -> None:
        if isinstance(value, dict):
            [walk(v) for v in value.values()]
        elif isinstance(value, list):
            [walk(v) for v in value]
        elif isinstance(value, str) and "${" in value:
            texts.append(value)

    walk(OmegaConf.to_container(cfg, resolve=False))
    return {m for t in texts for m in re.findall(r"\$\{\s*([A-Za-z_][\w.]*)", t)}


def _read_by(path: str, references: set[str]) -> bool:
    """An interpolation names ``path`` or a key below it."""
    return any(r == path or r.startswith(f"{path}.") for r in references)


def _node(cfg: DictConfig, path: str) -> Any:
    if not path:
        return cfg
    try:
        return OmegaConf.select(cfg, path, throw_on_resolution_failure=False)
    except Exception:  # noqa: BLE001  (a key through a value: no node)
        return None


def _targeted(cfg: DictConfig, path: str) -> bool:
    node = _node(cfg, path)
    return isinstance(node, DictConfig) and "_target_" in node.keys()


def _open_fields() -> set[str]:
    """The fields of :data:`RUN_KEYS` that hold any keys (``metadata={"open": True}``)."""
    return {
        f"{node}.{f.name}" if node else f.name
        for node, keys in RUN_KEYS.items()
        for f in fields(keys)
        if f.metadata.get("open")
    }


def allowed_keys(cfg: DictConfig, parent: str, declared: Sequence[str]) -> list[str] | None:
    """The keys node ``parent`` of ``cfg`` may hold: its constructor's (a ``_target_`` node,
    :func:`constructor_keys`), else those the base files declare there (``declared``: the keys
    of ``conf/train.yaml`` and the group files) and :data:`RUN_KEYS` names; None where any key
    goes (a constructor taking any keyword, a function's, an env's, a constructor argument's)."""
    if _targeted(cfg, parent):
        return constructor_keys(parent, _node(cfg, parent))
    parts = parent.split(".") if parent else []
    if any(_targeted(cfg, ".".join(parts[:i])) for i in range(1, len(parts))):
        return None  # inside a constructor's argument (policy_kwargs: {...}): the class's
    if any(".".join(parts[:i]) in _open_fields() for i in range(1, len(parts) + 1)):
        return None  # sweep.panels: its labels
    here = [k.rpartition(".")[2] for k in declared if k.rpartition(".")[0] == parent]
    if not parent:
        here += [f.name for f in fields(RunKeys)] + [k for k in RUN_KEYS if k] + list(OWN_NODES)
    elif parent in RUN_KEYS:
        here += [f.name for f in fields(RUN_KEYS[parent])]
    return list(dict.fromkeys(here))


def check_file_keys(cfg: DictConfig, files: Sequence[ConfigFile]) -> None:
    """Refuse a key of a composed file that nothing takes, in one line naming the file, the key
    and the nearest key allowed there (:func:`no_such_key`): a key of a ``_target_`` node its
    constructor does not take (any file), and a key of a preset (:data:`PRESET_GROUP`) that no
    base file declares and :data:`RUN_KEYS` does not name, unless an interpolation reads it
    (``my_lr: 0.1`` beside ``optimizer: {lr: ${my_lr}}``). Hydra's node and the pipeline block
    are not checked here."""
    declared = list(dict.fromkeys(k for f in files if not f.is_preset for k in f.keys))
    declared += [f.package for f in files if f.package and not f.is_preset]
    references = _references(cfg)
    for file in files:
        if file.is_preset and file.package:
            raise ConfigError(
                f"{file.shown}: a preset's keys are the run's root keys; start the file with the "
                "line # @package _global_"
            )
    # the run's own keys first, then the constructors' (which imports their classes)
    for constructors in (False, True):
        for file in files:
            for path in file.keys:
                parent, _, leaf = path.rpartition(".")
                if path.split(".", 1)[0] in OWN_NODES or leaf.startswith("_"):
                    continue
                if _targeted(cfg, parent) != constructors:
                    continue
                if not constructors and (
                    not file.is_preset or path in declared or _read_by(path, references)
                ):
                    continue
                allowed = allowed_keys(cfg, parent, declared)
                if allowed is None or leaf in allowed:
                    continue
                node = _node(cfg, parent)
                keys = [str(k) for k in node.keys()] if isinstance(node, DictConfig) else []
                ordered = [k for k in keys if k in allowed] + [k for k in allowed if k not in keys]
                raise ConfigError(f"{file.shown}: {no_such_key(path, ordered, listed=True)}")


def check_command(argv: Sequence[str]) -> DictConfig | None:
    """Check a command line before Hydra composes it and before any heavy import: the group
    options (:func:`check_group_choices`), every overridden key (:func:`missing_key`: one line
    naming the nearest key, where Hydra prints six), the keys the constructors take
    (:func:`check_constructor_keys`) and, for a single run, every value (:func:`validate`).

    Returns the composed config of a single run; None for a multirun, or where the command is
    Hydra's to check (its flags, sweep syntax it alone reads). Raises :class:`ConfigError`.
    """
    from hydra.core.override_parser.overrides_parser import OverridesParser

    groups = ConfigGroups(searchpath_overrides(argv))
    check_group_choices(argv, groups)
    command = Command.parse(argv)
    if command is None:
        return None
    try:
        parsed = OverridesParser.create().parse_overrides(list(command.overrides))
    except Exception:  # Hydra's syntax errors are Hydra's to report
        return None
    ours = [o for o in parsed if o.key_or_group.split(".")[0].split("/")[0] != "hydra"]
    if any(o.package is not None for o in ours):
        return None
    group_overrides, values = [], []
    for override in ours:
        is_group = groups.is_group(override.key_or_group)
        (group_overrides if is_group else values).append(override)
    options = []
    for override in group_overrides:
        head = override.input_line.split("=", 1)[0]
        if not override.is_sweep_override():
            options.append([override.input_line])
        elif override.value_type is not None and override.value_type.name in (
            "CHOICE_SWEEP",
            "SIMPLE_CHOICE_SWEEP",
        ):
            options.append([f"{head}={v}" for v in override.sweep_string_iterator()])
        else:
            return None  # glob(...) over a group: Hydra's
    lines = []  # a value sweep composes as its first value (its key is what is checked)
    for override in values:
        if override.is_sweep_override() and not command.multirun:
            key = override.key_or_group
            raise ConfigError(
                f"{override.input_line}: several values need --multirun "
                f"(a list is {key}=[...], a string {key}='...')"
            )
        if not override.is_sweep_override():
            lines.append(override.input_line)
        elif "INTERVAL" not in override.value_type.name:
            first = next(iter(override.sweep_string_iterator()), None)
            prefix = override.input_line.split("=", 1)[0]
            lines += [f"{prefix}={first}"] if first is not None else []
    composed = None
    for chosen in itertools.islice(itertools.product(*options), MAX_COMBINATIONS):
        try:
            composed = run_config(compose_overrides([*chosen, *lines], groups.search))
        except ConfigError as error:  # which key: against the config of the groups alone
            base = compose_overrides(chosen, groups.search)
            raise ConfigError(_bad_key(base, values) or str(error)) from None
        check_file_keys(composed, composition_files(chosen, groups.search))
        if not command.multirun and command.runs:
            validate(composed)  # the run's own keys first: no constructor imported for them
        else:
            check_seed(composed)  # a multirun's other values may be the sweeper's to set
            check_constructor_keys(composed)
    return None if command.multirun else composed


def _source_file(source: Any, group: str, option: str) -> str | None:
    """``<source>/<group>/<option>.yaml`` if the config source (``file://`` or ``pkg://``, as
    ``hydra.runtime.config_sources`` lists them) holds it, else None."""
    from importlib.resources import files

    relative = f"{group}/{option}.yaml" if group else f"{option}.yaml"
    if source.schema == "file":
        found = Path(str(source.path)) / relative
        return f"file://{found}" if found.is_file() else None
    if source.schema == "pkg":
        try:
            found = files(str(source.path).replace("/", ".")).joinpath(relative)
        except (ModuleNotFoundError, TypeError):
            return None
        return f"pkg://{source.path}/{relative}" if found.is_file() else None
    return None


def config_origins(argv: Sequence[str]) -> list[tuple[str, str, str]]:
    """``(group, option, file)`` of every config group a single run's command composes: the
    first of Hydra's config sources that holds the option (the packaged ``pkg://adapt.conf``
    before the folders of ``hydra.searchpath``, as Hydra searches them)."""
    command = Command.parse(argv)
    if command is None or command.multirun:
        return []
    search = searchpath_overrides(command.overrides)
    rest = [o for o in command.overrides if o not in search]
    full = compose_overrides(rest, search, hydra=True)
    sources = list(full.hydra.runtime.config_sources)
    origins = []
    for key, value in full.hydra.runtime.choices.items():
        group, option = str(key), str(value)
        if value is None or group.startswith("hydra"):
            continue
        where = next((w for w in (_source_file(s, group, option) for s in sources) if w), None)
        if where is None:
            continue  # an optional default with no file (protocol_env=text_deepsea)
        packaged = f"file://{CONF_DIR}/"
        if where.startswith(packaged):
            where = f"packaged  adapt/conf/{where[len(packaged) :]}"
        else:
            where = f"{SEARCHPATH}  {where}"
        origins.append((str(group), str(option), where))
    return sorted(origins)


def origins_header(argv: Sequence[str]) -> str:
    """The lines ``--cfg job`` starts with (YAML comments): where each group's file came from."""
    rows = config_origins(argv)
    if not rows:
        return ""
    width = max(len(f"{g}={o}") for g, o, _ in rows)
    lines = [f"#   {f'{g}={o}':<{width}}  {where}" for g, o, where in rows]
    head = "# config groups and their files (the defaults tree: --info defaults-tree)"
    return "\n".join([head, *lines])


def _frozenlake_map(n: int) -> list[str]:
    from adapt.core.envs import frozenlake_map

    return frozenlake_map(int(n))


def _config_groups() -> str:
    """The config groups and their options, as ``--help`` lists them (``${adapt.config_groups:}``
    in ``conf/train.yaml``), without the bases (:func:`group_options`); with the command's
    ``hydra.searchpath`` (``python -m adapt.train hydra.searchpath=[...] --help``), its folders'
    options too."""
    found = ConfigGroups(searchpath_overrides(sys.argv[1:]))
    groups = sorted(p.name for p in CONF_DIR.iterdir() if p.is_dir() and p.name[0] not in "_.")
    return "\n".join(f"{g}: {', '.join(found.choices(g))}" for g in groups if g != "hydra")


OmegaConf.register_new_resolver("adapt.config_groups", _config_groups, replace=True)
OmegaConf.register_new_resolver(
    "adapt.env_name", lambda *, _root_: default_env_name(_root_) or "env", replace=True
)
OmegaConf.register_new_resolver("adapt.mul", lambda a, b: int(a) * int(b), replace=True)
OmegaConf.register_new_resolver("adapt.sub", lambda a, b: int(a) - int(b), replace=True)
OmegaConf.register_new_resolver("adapt.frozenlake_map", _frozenlake_map, replace=True)


def _tracking_uri() -> str:
    """The MLflow store of this process (``${adapt.tracking_uri:}``: remote launchers hand it to
    their workers)."""
    from adapt.run.tracking import tracking_uri

    return tracking_uri()


OmegaConf.register_new_resolver("adapt.tracking_uri", _tracking_uri, replace=True)


def _cpu_pin(name: str) -> str:
    """This process' value of one of :data:`adapt.cpu_dispatch.PINS` (``${adapt.cpu_pin:NAME}``:
    remote launchers start their workers with it, since a Ray worker loads numpy before adapt),
    else the pin itself: a cluster's workers run the AVX2 kernels even under a native driver."""
    from adapt.cpu_dispatch import PINS

    return os.environ.get(name, PINS[name])


OmegaConf.register_new_resolver("adapt.cpu_pin", _cpu_pin, replace=True)
