"""``python -m pipelines.index``: ``results/index.yaml``, the pipeline's view of every run group.

Each run group is stated once, in its preset (``adapt/conf/experiment/<group>.yaml``, its
``pipeline`` block: :class:`pipelines.spec.GroupFile`). This module derives from the presets
what dvc.yaml needs and writes it to ``results/index.yaml``, which dvc.yaml reads (``vars``):

* the lists its stages iterate over (``foreach``): the run groups, the groups whose training
  episodes are exported (``episodes: true``), every figure with the group it is drawn from,
  and every contour figure with its panels' presets;
* what each experiment stage depends on (its ``params``): for a run group the identity of its
  jobs (a hash of their resolved configs, for the profile of ``params.yaml``) and their results
  version (:func:`adapt.version.job_version`); for a contour figure the same of its studies;
  never the text of the code (CONTRIBUTING.md, "The results version");
* what each figure is drawn with (its spec), and the components (configured classes) each
  group uses, from which a results-version bump's stale stages follow (``--stale``);
* for the report (``pipelines.report``), the claims each preset takes part in (its
  ``pipeline.claims``) with its env, N and algorithm, from which the claims' checks are built
  (:mod:`pipelines.claims.thesis`).

A contour figure's panels are derived, not written: the contour presets of the same env and N,
Counting before ADAPT (a Counting and an ADAPT preset of one Deep Sea N are two figures drawn
from the same studies). ``python -m pipelines.index --check`` fails when the file is not what
the presets say; the ``index`` stage rewrites it and, when the set of groups changed, asks for
another ``dvc repro`` (DVC reads ``foreach`` lists before any stage runs).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path
from typing import Any

import yaml
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf, open_dict

from adapt.run.config import CONF_DIR, run_config  # also registers the resolvers
from adapt.run.tracking import flatten
from adapt.sweeps.contour import Panel, panels_for
from adapt.sweeps.pruning import recorded_pruner
from adapt.sweeps.studies import hydra_quoted
from adapt.version import identity, job_version
from pipelines.spec import (
    PROJECT_ROOT,
    GroupFile,
    GroupSpec,
    current_profile,
    load_group_files,
)

INDEX = PROJECT_ROOT / "results" / "index.yaml"
HEADER = (
    "# Written by `python -m pipelines.index` (the `index` stage of dvc.yaml) from the presets\n"
    "# adapt/conf/experiment/*.yaml and adapt/version.py: do not edit. dvc.yaml reads it (vars).\n"
)
#: a config value that names a component (a class a version entry can name)
COMPONENT_PREFIXES = ("adapt.", "stable_baselines3.", "torch.optim.", "hydra_plugins.")
PRINTED = "algorithm.objective=printed"
THESIS_CODE = "protocol=thesis_code"
DEEP_SEA = ("adapt/DeepSea-v0",)
ALGORITHM_ORDER = ("counting", "adapt")
#: keys of a composed sweep config that do not change its studies' trials
NEUTRAL = ("progress", "threads", "sweep.panels")


def digest(value: Any) -> str:
    return hashlib.sha1(json.dumps(value, sort_keys=True).encode()).hexdigest()[:16]


def components(params: dict[str, str]) -> set[str]:
    return {v for v in params.values() if v.startswith(COMPONENT_PREFIXES) and "." in v}


def contour_panels(files: dict[str, GroupFile]) -> dict[str, list[str]]:
    """Contour figure → the presets of its panels: the contour presets of its env and N,
    Counting first."""
    contour = {name: f for name, f in files.items() if f.contour is not None}
    out = {}
    for name, file in contour.items():
        same = [g for g, f in contour.items() if (f.env_id, f.n) == (file.env_id, file.n)]
        order = {a: i for i, a in enumerate(ALGORITHM_ORDER)}
        out[name] = sorted(same, key=lambda g: (order.get(contour[g].algorithm, 9), g))
    return out


def contour_variants(file: GroupFile) -> list[tuple[str, str, list[str]]]:
    """(protocol, objective, extra overrides) of each study set of a contour preset: text, ADAPT
    also with the printed J, and on Deep Sea also the thesis code (whose ADAPT is the printed J;
    a preset's own ``sweep.panels``, e.g. FrozenLake's Counting, drop what they lack)."""
    adapt = file.algorithm == "adapt"
    out = [("text", "consistent J", [])]
    if adapt:
        out.append(("text", "printed J", [PRINTED]))
    if file.env_id in DEEP_SEA:
        out.append(("thesis_code", "printed J", [PRINTED, THESIS_CODE] if adapt else [THESIS_CODE]))
    return out


def compose_sweep(overrides: list[str]):
    """``train`` composed with ``overrides``, the Hydra config included."""
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose("train", overrides=list(overrides), return_hydra_config=True)


def _panels(overrides: list[str]):
    """adapt.sweeps.contour's panels (label, study, the sweep command) for these overrides."""
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        panels, _ = panels_for(
            lambda o: compose("train", overrides=list(o), return_hydra_config=True), overrides
        )
    return panels


def figure_studies(
    panels: list[str], files: dict[str, GroupFile], profile: str, store: str | None = None
) -> list[Panel]:
    """The Panel of every study of a figure whose panels are the presets ``panels``, each study
    once (Counting's text study serves both objectives)."""
    studies, seen = [], set()
    for group in panels:
        base = [f"experiment={group}", *files[group].profile_overrides(profile), "progress=false"]
        if store:
            base.append(f"hydra.sweeper.storage={hydra_quoted(store)}")  # a path is data
        for _, _, extra in contour_variants(files[group]):
            for panel in _panels([*base, *extra]):
                if panel.study_name in seen:
                    continue
                seen.add(panel.study_name)
                studies.append(panel)
    return studies


def study_identities(
    figure: str, panels: list[str], files: dict[str, GroupFile], profile: str
) -> list[dict]:
    """What decides each study's trials: the study name, its trial config (without the keys
    that change no result), the sweeper's settings, their results version and components."""

    out = []
    for panel in figure_studies(panels, files, profile):
        cfg = compose_sweep(list(panel.arguments))
        sweeper = OmegaConf.to_container(cfg.hydra.sweeper, resolve=True)
        sweeper.pop("storage", None)
        sweeper.pop("pruner", None)  # as the study records it; none: the identity before pruners
        pruner = recorded_pruner(cfg.hydra.sweeper.get("pruner"))
        if pruner is not None:
            sweeper["pruner"] = pruner
        body = run_config(cfg)
        with open_dict(body):
            body.pop("hydra")
        params = {
            k: v
            for k, v in identity(flatten(OmegaConf.to_container(body, resolve=True))).items()
            if k not in NEUTRAL
        }
        every = {**params, **flatten(sweeper, "hydra.sweeper.")}
        out.append(
            {
                "study": panel.study_name,
                "config": every,
                "version": job_version(every),
                "components": sorted(components(every)),
            }
        )
    return out


def _run_entry(spec: GroupSpec) -> dict[str, Any]:
    jobs = spec.jobs
    return {
        "jobs": digest(sorted(job.key for job in jobs)),
        "count": len(jobs),
        "version": " ".join(sorted({job_version(job.params) for job in jobs})),
        "components": sorted(set().union(*(components(job.params) for job in jobs))),
    }


def _study_entries(figure: str, panels: list[str], files: dict[str, GroupFile], profile: str):
    """The studies of a contour figure: each one's config identity and version."""
    identities = study_identities(figure, panels, files, profile)
    return {
        "studies": digest(identities),
        "count": len(identities),
        "version": " ".join(sorted({i["version"] for i in identities})),
        "components": sorted(set().union(*(i["components"] for i in identities))),
    }


def _bsuite_experiments(files: dict[str, GroupFile], groups: list[str]) -> dict[str, list[str]]:
    """bsuite experiment (``deep_sea``, ``deep_sea_stochastic``) -> the run groups whose episode
    tables it scores (``GroupFile.bsuite_experiment``; ``pipelines/bsuite.py``)."""
    experiments: dict[str, list[str]] = {}
    for group in groups:
        experiment = files[group].bsuite_experiment
        if experiment is not None:
            experiments.setdefault(experiment, []).append(group)
    return dict(sorted(experiments.items()))


def build_index(profile: str | None = None, progress=None) -> dict[str, Any]:
    """The index for ``profile`` (default: params.yaml's)."""
    profile = profile or current_profile()
    files = load_group_files()
    run_groups = sorted(g for g, f in files.items() if f.is_run_group)
    figures, specs = {}, {}
    for group in run_groups:
        for figure, spec in files[group].figures.items():
            figures[figure] = group
            specs[figure] = spec
    panels = contour_panels(files)
    run, sweep, studied = {}, {}, {}
    for group in run_groups:
        if progress:
            progress(f"run group {group}")
        run[group] = _run_entry(GroupSpec.load(group, profile, files[group]))
    for figure in sorted(panels):
        if progress:
            progress(f"contour {figure}")
        key = tuple(panels[figure])  # a pair's two figures share their studies
        if key not in studied:
            studied[key] = _study_entries(figure, panels[figure], files, profile)
        sweep[figure] = studied[key]
        specs[figure] = {"contour": True, **files[figure].contour}
    return {
        "for_profile": profile,
        "run_groups": run_groups,
        "table_groups": sorted(set(figures.values())),
        "episode_groups": [g for g in run_groups if files[g].pipeline.get("episodes")],
        "bsuite_experiments": _bsuite_experiments(files, run_groups),
        "figures": dict(sorted(figures.items())),
        "contours": {f: {"a": p[0], "b": p[-1], "panels": p} for f, p in sorted(panels.items())},
        "run": run,
        "sweep": sweep,
        "specs": dict(sorted(specs.items())),
        "benchmark_kinds": {
            kind: g for g in run_groups for kind in files[g].pipeline.get("benchmark_kinds") or []
        },
        "claims": {
            g: {"claims": f.claims, "env": f.env_id, "n": f.n, "algorithm": f.algorithm}
            for g, f in sorted(files.items())
            if f.claims
        },
    }


def load_index(path: Path = INDEX) -> dict[str, Any]:
    if not path.exists():
        raise FileNotFoundError(f"{path}: no index; run `python -m pipelines.index`")
    return yaml.safe_load(path.read_text())


def render(index: dict[str, Any]) -> str:
    return HEADER + yaml.safe_dump(index, sort_keys=False, width=100, allow_unicode=True)


def stale_stages(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    """The experiment stages whose params differ between two indexes (new groups included)."""
    out = [f"run@{g}" for g in new["run_groups"] if old.get("run", {}).get(g) != new["run"][g]]
    out += [f"sweep@{f}" for f in new["sweep"] if old.get("sweep", {}).get(f) != new["sweep"][f]]
    return out


def stages_using(index: dict[str, Any], component: str) -> list[str]:
    """The experiment stages of the index whose jobs or studies use ``component``."""
    return [f"run@{g}" for g, e in index["run"].items() if component in e["components"]] + [
        f"sweep@{f}" for f, e in index["sweep"].items() if component in e["components"]
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pipelines.index", description=__doc__)
    parser.add_argument("--profile", choices=("smoke", "full"), help="default: params.yaml's")
    parser.add_argument("--check", action="store_true", help="fail if the index is out of date")
    parser.add_argument(
        "--stale", action="store_true", help="list the stages that differ, write nothing"
    )
    parser.add_argument("--output", type=Path, default=INDEX)
    args = parser.parse_args(argv)
    old = yaml.safe_load(args.output.read_text()) if args.output.exists() else {}
    new = build_index(args.profile)
    text = render(new)
    if args.stale or args.check:
        stale = stale_stages(old or {}, new)
        if args.stale:
            print("\n".join(stale) if stale else "no experiment stage is stale")
        current = args.output.exists() and args.output.read_text() == text
        if args.check and not current:
            print(
                f"{args.output}: out of date ({', '.join(stale) or 'lists or specs'}); "
                "run `python -m pipelines.index`",
                file=sys.stderr,
            )
            return 1
        return 0
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(text)
    added = sorted(set(new["run_groups"]) - set((old or {}).get("run_groups", [])))
    added += sorted(set(new["contours"]) - set((old or {}).get("contours", {})))
    print(
        f"wrote {args.output}: {len(new['run_groups'])} run groups, "
        f"{len(new['contours'])} contour figures"
    )
    if old and added:
        print(
            f"new groups: {', '.join(added)}; run `dvc repro` again to run them "
            "(dvc.yaml's foreach lists were read before this stage)",
            file=sys.stderr,
        )
        return 3
    return 0


if __name__ == "__main__":
    sys.exit(main())
