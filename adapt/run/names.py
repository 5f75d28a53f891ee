"""The names of a run, all from its config: each group file declares its own under ``names:``
(``adapt/conf/algorithm/ppo.yaml``: ``names.algorithm: ppo``, ``names.algorithm_title: PPO``;
the env files: ``names.env``, ``names.env_title``; ``adapt/conf/protocol/*.yaml``:
``protocol.name``, ``protocol.title``), so a run is named the same from the CLI,
``hydra.compose`` and Python.

Run names (``adapt-consistent/deepsea-n10/seed0``), study names, export labels, plot legends
and claim texts are built here and nowhere else.
"""

from __future__ import annotations

import itertools
import typing
from dataclasses import dataclass
from functools import cache

from hydra.utils import get_class
from omegaconf import DictConfig, OmegaConf

from adapt.run.config import compose_train, default_env_name, group_options


@dataclass(frozen=True)
class Label:
    """An algorithm variant as tables name it (``adapt-printed``) and as text reads it."""

    algorithm: str
    title: str
    objective: str | None = None
    truemodel: bool = False
    exploration: str | None = None  # None or "none": the thesis' method (no exploration term)
    natural: bool = False  # natural policy gradient steps (algorithm.natural_step)

    @property
    def explores(self) -> bool:
        return self.exploration not in (None, "none")

    @property
    def key(self) -> str:
        """``adapt-printed``, ``counting-truemodel``, ``counting-bonus``,
        ``counting-bonus-natural``, ``ppo``: the ``label`` column of tables."""
        key = f"{self.algorithm}-{self.objective}" if self.objective else self.algorithm
        key += f"-{self.exploration}" if self.explores else ""
        key += "-natural" if self.natural else ""
        return key + ("-truemodel" if self.truemodel else "")

    @property
    def legend(self) -> str:
        """``ADAPT (printed J)``, ``Counting (true model)``: how a plot legend reads."""
        parts = [f"{self.objective} J"] if self.objective else []
        parts += [f"{self.exploration}"] if self.explores else []
        parts += ["natural steps"] if self.natural else []
        parts += ["true model"] if self.truemodel else []
        return f"{self.title} ({', '.join(parts)})" if parts else self.title

    @property
    def short(self) -> str:
        """``ADAPT-printed``, ``Counting (true model)``: how a sentence names it."""
        text = f"{self.title}-{self.objective}" if self.objective else self.title
        text += f"-{self.exploration}" if self.explores else ""
        text += "-natural" if self.natural else ""
        return text + (" (true model)" if self.truemodel else "")


@dataclass(frozen=True)
class RunNames:
    """Every name of one composed config."""

    label: Label
    env: str
    env_title: str
    size: str
    n: int | None
    protocol: str
    protocol_title: str
    offline: bool
    seed: int

    @property
    def env_label(self) -> str:
        """``deepsea-n10``, ``Taxi-v4``."""
        return self.env if self.n is None else f"{self.env}-n{self.n}"

    @property
    def env_text(self) -> str:
        """``Deep Sea N=5``, ``Frozen Lake n=4``: the env as a title names it."""
        return self.env_title if self.n is None else f"{self.env_title} {self.size}={self.n}"

    @property
    def where(self) -> str:
        """``deepsea-n10``; other protocols than ``text`` add theirs: ``deepsea-n9/thesis_code``."""
        return self.env_label if self.protocol == "text" else f"{self.env_label}/{self.protocol}"

    @property
    def algorithm_label(self) -> str:
        """The export label, with ``-offline`` for exploitation-only runs."""
        return self.label.key + ("-offline" if self.offline else "")

    @property
    def condition(self) -> str:
        """``adapt-consistent/deepsea-n10``: the run name without its seed (study names)."""
        return f"{self.algorithm_label}/{self.where}"

    @property
    def run_name(self) -> str:
        """``adapt-consistent/deepsea-n10/seed0``, ``counting/deepsea-n9/thesis_code/seed0``."""
        return f"{self.condition}/seed{self.seed}"


def trial_run_name(trial: int, values: typing.Mapping[str, typing.Any]) -> str:
    """A sweep trial's run name, short enough for the MLflow UI's name column: ``t21 b512 e4``
    (trial 21, ``algorithm.batch_size=512``, ``algorithm.epochs=4``). Each swept key is its last
    part's first letter, or that whole part where two would share a letter; floats as ``%g``."""
    parts = [str(key).rsplit(".", 1)[-1] for key in values]
    letters = [part[:1] for part in parts]
    shown = [p if letters.count(p[:1]) > 1 else p[:1] for p in parts]
    text = [
        f"{short}{value:g}" if isinstance(value, float) else f"{short}{value}"
        for short, value in zip(shown, values.values(), strict=True)
    ]
    return " ".join([f"t{int(trial)}", *text])


def _get(cfg: DictConfig, key: str, default: str | None = None) -> typing.Any:
    """``names.<key>`` of the config; ``default`` where a group file declares none (a user's
    own), else a KeyError naming it."""
    value = OmegaConf.select(cfg, key, throw_on_missing=True)
    if value is None:
        if default is None:
            raise KeyError(f"{key}: the config declares no such name")
        return default
    return value


def _class_name(cfg: DictConfig, node: str) -> str | None:
    """The class (or function) a node's ``_target_`` names, ``mypkg.agents.MyAgent`` →
    ``MyAgent``: a user's group file that declares no ``names`` is named by it."""
    target = OmegaConf.select(cfg, f"{node}._target_")
    return str(target).rsplit(".", 1)[-1] if target else None


def label_of(cfg: DictConfig) -> Label:
    """The algorithm variant the composed config runs; an algorithm file without ``names``
    (a user's agent) is named by its class: ``algorithm`` its name in lower case, ``title`` it."""
    objective = OmegaConf.select(cfg, "names.objective")
    klass = _class_name(cfg, "algorithm")
    return Label(
        algorithm=str(_get(cfg, "names.algorithm", klass.lower() if klass else None)),
        title=str(_get(cfg, "names.algorithm_title", klass)),
        objective=str(objective) if objective else None,
        truemodel=bool(OmegaConf.select(cfg, "algorithm.perfect_model", default=False)),
        exploration=OmegaConf.select(cfg, "names.exploration"),
        natural=OmegaConf.select(cfg, "algorithm.natural_step", default=None) is not None,
    )


def run_names(cfg: DictConfig) -> RunNames:
    """The names of a composed config (its ``names:`` node, ``protocol``, ``n`` and ``seed``)."""
    n = cfg.get("n")
    env = str(_get(cfg, "names.env", default_env_name(cfg)))
    return RunNames(
        label=label_of(cfg),
        env=env,
        env_title=str(_get(cfg, "names.env_title", env)),
        size=str(OmegaConf.select(cfg, "names.size", default="n")),
        n=None if n is None else int(n),
        protocol=str(OmegaConf.select(cfg, "protocol.name", default="text")),
        protocol_title=str(OmegaConf.select(cfg, "protocol.title", default="text")),
        offline=bool(OmegaConf.select(cfg, "algorithm.offline", default=False)),
        seed=int(cfg.seed),
    )


def _options(group: str) -> list[str]:
    return group_options(group)


@cache
def _compose(*overrides: str) -> DictConfig:
    """``train`` composed with ``overrides`` (:func:`adapt.run.config.compose_train`), once."""
    return compose_train(overrides)


def _objectives(target: str) -> tuple[str | None, ...]:
    """The values the algorithm's constructor allows for ``objective`` (none: ``(None,)``)."""
    hints = typing.get_type_hints(get_class(target).__init__)
    return typing.get_args(hints["objective"]) if "objective" in hints else (None,)


def _natural_objectives(target: str) -> tuple[str | None, ...]:
    """The objectives that take natural steps: the class's ``natural_objectives`` (ADAPT:
    the consistent J only), else all of :func:`_objectives`."""
    return getattr(get_class(target), "natural_objectives", None) or _objectives(target)


@cache
def labels() -> dict[str, Label]:
    """Every label an algorithm config can give a run (``label`` column → :class:`Label`)."""
    found: dict[str, Label] = {}
    for option in _options("algorithm"):
        cfg = _compose(f"algorithm={option}")
        variants = [False, True] if "perfect_model" in cfg.algorithm else [False]
        explorations = _options("exploration") if "exploration" in cfg.algorithm else [None]
        steps = [False, True] if "natural_step" in cfg.algorithm else [False]
        natural_objectives = _natural_objectives(cfg.algorithm._target_)
        for objective in _objectives(cfg.algorithm._target_):
            for truemodel, exploration, natural in itertools.product(variants, explorations, steps):
                if truemodel and (natural or exploration not in (None, "none")):
                    continue  # the true model is not explored
                if natural and objective not in natural_objectives:
                    continue  # e.g. ADAPT's printed J: no natural steps
                overrides = [f"algorithm={option}", f"algorithm.perfect_model={truemodel}"]
                overrides = overrides if "perfect_model" in cfg.algorithm else overrides[:1]
                if objective:
                    overrides.append(f"algorithm.objective={objective}")
                if exploration:
                    overrides.append(f"exploration={exploration}")
                if natural:
                    overrides.append("algorithm.natural_step=1.0")
                label = label_of(_compose(*overrides))
                found[label.key] = label
    return found


@cache
def protocol_titles() -> dict[str, str]:
    """``protocol.name`` → ``protocol.title``, in the order of ``adapt/conf/protocol/``."""
    cfgs = [_compose(f"protocol={p}").protocol for p in _protocols()]
    return {str(c.name): str(c.title) for c in cfgs}


@cache
def protocol_captions() -> dict[str, str]:
    """``protocol.name`` → ``protocol.caption`` (a legend's longer text)."""
    cfgs = [_compose(f"protocol={p}").protocol for p in _protocols()]
    return {str(c.name): str(c.caption) for c in cfgs}


def _protocols() -> list[str]:
    options = _options("protocol")
    return sorted(options, key=lambda p: p != "text")  # the thesis' text first


@cache
def env_titles() -> dict[str, str]:
    """``env.id`` → title: ``adapt/DeepSea-v0`` → ``Deep Sea``; an id that a protocol other
    than ``text`` substitutes adds that protocol's title: ``Deep Sea (thesis code)``."""
    found: dict[str, str] = {}
    for option in _options("env"):
        base = None
        for protocol in _protocols():
            cfg = _compose(f"env={option}", f"protocol={protocol}")
            if OmegaConf.is_missing(cfg.env, "id"):  # env=gym: the id is the user's
                break
            env_id, title = str(cfg.env.id), str(cfg.names.env_title)
            base = base or env_id
            found.setdefault(env_id, title if env_id == base else f"{title} ({cfg.protocol.title})")
    return found
