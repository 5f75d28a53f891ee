"""What a run group of the DVC pipeline runs: its sweeps, the profile's overrides and every job.

A run group ``g`` is one file, the preset ``adapt/conf/experiment/g.yaml``, one MLflow experiment
and one ``results/g/`` folder. The preset's ``pipeline`` block (:class:`GroupFile`; never part
of a run's config) says how the pipeline runs it: its ``sweeps`` (each one ``--multirun``
command's overrides), the overrides each profile adds (``smoke``, ``full``), the figures drawn
from it and, for a contour group, its contour figure. Presets whose name starts with ``_`` are
bases, and presets without a ``pipeline`` block are for the command line only. A group's
jobs are exactly those ``python -m adapt.train --multirun experiment=g <sweep> <profile>`` would
launch (Hydra's basic sweeper expands them here the same way), and each job's identity is its
resolved config, flattened as ``adapt.train`` logs it as MLflow params: a finished run whose
params equal a job's is that job's run.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import yaml
from hydra import compose, initialize_config_dir
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import OmegaConf

import adapt.core.envs  # noqa: F401  (env registration, used by resolvers)
from adapt.run.config import CONF_DIR, PIPELINE_KEY, run_config  # also registers the resolvers
from adapt.run.tracking import flatten
from adapt.version import job_key

PROJECT_ROOT = Path(__file__).resolve().parents[1]
PARAMS_FILE = PROJECT_ROOT / "params.yaml"
PROFILES = ("smoke", "full")
#: every run gets this override from the pipeline (no progress bars in logs)
PIPELINE_OVERRIDES = ("progress=false",)


class ParamsError(ValueError):
    """``params.yaml`` cannot be read: one line naming where and what to do."""


def _yaml_problem(error: yaml.YAMLError) -> str:
    """YAML's message in one line, its marks as 1-based line and column."""

    def at(mark: Any) -> str:
        return f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""

    problem = getattr(error, "problem", None)
    if problem is None:
        return " ".join(str(error).split())
    context = getattr(error, "context", None)
    head = f"{context}{at(getattr(error, 'context_mark', None))}: " if context else ""
    return f"{head}{problem}{at(getattr(error, 'problem_mark', None))}"


def load_params(path: Path | None = None) -> dict[str, Any]:
    """``params.yaml`` (``path``) as a mapping; :class:`ParamsError` where it is no YAML mapping."""
    path = path or PARAMS_FILE
    name = "params.yaml" if path == PARAMS_FILE else str(path)
    fix = f"fix {name} (`git diff {name}` shows what changed; it holds profile: smoke | full)"
    try:
        params = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise ParamsError(f"{name}: {_yaml_problem(error)} — {fix}") from None
    except OSError as error:
        cause = error.strerror or error
        raise ParamsError(f"{name}: {cause} — restore it: git checkout {name}") from None
    if not isinstance(params, dict):
        raise ParamsError(f"{name}: not a mapping of keys to values — {fix}")
    return params


def current_profile(params: dict[str, Any] | None = None) -> str:
    """``profile`` of params.yaml (smoke | full)."""
    profile = (params if params is not None else load_params()).get("profile")
    if profile not in PROFILES:
        raise ParamsError(
            f"params.yaml: profile={profile}: must be one of {', '.join(PROFILES)} — set it in "
            "params.yaml, or give --profile"
        )
    return profile


@dataclass(frozen=True)
class GroupFile:
    """A preset as the pipeline reads it: its name, its pipeline block (resolved) and what its
    config says of the env and algorithm (what claims and contour pairs are derived from)."""

    name: str
    pipeline: dict[str, Any]
    env_id: str
    n: int | None
    algorithm: str  # names.algorithm: adapt, counting, ppo, ...

    @property
    def sweeps(self) -> list[list[str]]:
        return [str(s).split() for s in self.pipeline.get("sweeps") or []]

    def profile_overrides(self, profile: str) -> list[str]:
        return str(self.pipeline.get(profile) or "").split()

    @property
    def figures(self) -> dict[str, dict[str, Any]]:
        return dict(self.pipeline.get("figures") or {})

    @property
    def contour(self) -> dict[str, Any] | None:
        return self.pipeline.get("contour")

    @property
    def claims(self) -> dict[int, str | bool]:
        """The claims of the report this group takes part in (``pipeline.claims``): claim number
        → ``True``, or the group's part where a claim reads its groups in parts."""
        return dict(self.pipeline.get("claims") or {})

    @property
    def bsuite_experiment(self) -> str | None:
        """The bsuite experiment that scores this group's episode table (``pipeline.episodes``):
        ``pipeline.bsuite``, by default ``deep_sea`` (``pipelines/bsuite.py``); ``None`` for a
        group that exports no episodes."""
        if not self.pipeline.get("episodes"):
            return None
        return str(self.pipeline.get("bsuite") or "deep_sea")

    @property
    def is_run_group(self) -> bool:
        return bool(self.sweeps)


def preset_names(conf_dir: Path | None = None) -> list[str]:
    """Every preset of ``adapt/conf/experiment/`` but the bases (``_*.yaml``), sorted."""

    folder = (conf_dir or CONF_DIR) / "experiment"
    return sorted(p.stem for p in folder.glob("*.yaml") if not p.stem.startswith("_"))


def load_group_files(names: list[str] | None = None) -> dict[str, GroupFile]:
    """The presets (default: all) composed through Hydra, so that a base's settings count."""

    compose, context = _hydra()
    out = {}
    with context:
        for name in names if names is not None else preset_names():
            cfg = compose("train", overrides=[f"experiment={name}"])
            block = OmegaConf.select(cfg, PIPELINE_KEY)
            out[name] = GroupFile(
                name,
                OmegaConf.to_container(block, resolve=True) if block is not None else {},
                str(cfg.env.id),
                None if cfg.n is None else int(cfg.n),
                str(OmegaConf.select(cfg, "names.algorithm", default="")),
            )
    return out


@dataclass(frozen=True)
class Job:
    """One run: the overrides Hydra's sweeper would pass, and the config they resolve to."""

    sweep: int
    overrides: tuple[str, ...]
    params: dict[str, str] = field(compare=False, hash=False, repr=False)
    key: str = ""

    @property
    def seed(self) -> str:
        return self.params.get("seed", "")

    @property
    def experiment_name(self) -> str:
        return self.params["experiment_name"]

    def overrides_without_seed(self) -> tuple[str, ...]:
        return tuple(o for o in self.overrides if o.split("=", 1)[0] != "seed")


@dataclass
class GroupSpec:
    """A run group under a profile, read from ``params.yaml``."""

    group: str
    profile: str
    sweeps: list[list[str]]
    profile_overrides: list[str]

    @classmethod
    def load(
        cls, group: str, profile: str | None = None, file: GroupFile | None = None
    ) -> GroupSpec:
        profile = profile or current_profile()
        if profile not in PROFILES:
            raise ValueError(f"profile={profile}: must be one of {', '.join(PROFILES)}")
        if file is None:
            if group not in preset_names():
                raise ValueError(f"{group}: no preset adapt/conf/experiment/{group}.yaml")
            file = load_group_files([group])[group]
        if not file.is_run_group:
            raise ValueError(f"{group}: its preset has no pipeline.sweeps (not a run group)")
        return cls(group, profile, file.sweeps, file.profile_overrides(profile))

    def arguments(self, sweep: int) -> list[str]:
        """The command-line overrides of sweep ``sweep`` (after ``--multirun``)."""
        return [
            f"experiment={self.group}",
            *self.sweeps[sweep],
            *self.profile_overrides,
            *PIPELINE_OVERRIDES,
        ]

    def command(self, sweep: int) -> list[str]:
        return ["python", "-m", "adapt.train", "--multirun", *self.arguments(sweep)]

    @cached_property
    def jobs(self) -> list[Job]:
        return expand_jobs(self.group, [self.arguments(i) for i in range(len(self.sweeps))])


def _hydra():
    """Hydra's compose API on the project's adapt/conf/ (registers the adapt.* resolvers first)."""

    return compose, initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3")


def sweep_overrides(preset_params: dict[str, Any], arguments: list[str]) -> list[list[str]]:
    """The jobs' override lists, exactly as Hydra's basic sweeper builds them: the preset's
    ``hydra.sweeper.params`` first, then the command line (a later value of a key takes its
    place, the key keeps its first position); the cartesian product of the keys' values, the
    first key varying slowest."""

    merged = [f"{key}={value}" for key, value in preset_params.items()] + list(arguments)
    values: dict[str, list[str]] = {}
    for override in OverridesParser.create().parse_overrides(merged):
        key = override.get_key_element()
        if not override.is_sweep_override():
            values[key] = [f"{key}={override.get_value_element_as_str()}"]
        elif override.is_discrete_sweep():
            values[key] = [f"{key}={v}" for v in override.sweep_string_iterator()]
        else:
            raise ValueError(f"{override.input_line}: the basic sweeper cannot expand this sweep")
    return [list(job) for job in itertools.product(*values.values())]


def expand_jobs(group: str, sweeps_arguments: list[list[str]]) -> list[Job]:
    """Every job of every sweep, with its resolved config (duplicates across sweeps dropped)."""

    compose, context = _hydra()
    jobs: list[Job] = []
    seen: set[str] = set()
    with context:
        preset = compose("train", overrides=[f"experiment={group}"], return_hydra_config=True)
        preset_params = OmegaConf.to_container(preset.hydra.sweeper.params) or {}
        composed: dict[tuple[str, ...], Any] = {}
        for index, arguments in enumerate(sweeps_arguments):
            for overrides in sweep_overrides(preset_params, arguments):
                # composing is slow (~0.1 s): compose once per job without its seed, then set the
                # seed as the override would (interpolations such as ${seed} resolve afterwards)
                rest = tuple(o for o in overrides if o.split("=", 1)[0] != "seed")
                seeds = [o.split("=", 1)[1] for o in overrides if o.split("=", 1)[0] == "seed"]
                if rest not in composed:
                    composed[rest] = compose("train", overrides=list(rest))
                cfg = run_config(composed[rest])
                if seeds:
                    cfg.seed = int(seeds[-1])
                params = flatten(OmegaConf.to_container(cfg, resolve=True))
                key = job_key(params)
                if key in seen:
                    continue
                seen.add(key)
                jobs.append(Job(index, tuple(overrides), params, key))
    names = {job.experiment_name for job in jobs}
    if names != {group}:
        raise ValueError(f"{group}: its jobs log to experiment(s) {sorted(names)}, not {group}")
    return jobs
