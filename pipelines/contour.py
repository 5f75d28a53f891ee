"""``python -m pipelines.contour <figure>``: a contour figure of the thesis (4.9, 4.14–4.25,
4.29, 4.30, 4.39), from the Optuna studies of its panels.

A contour figure is a contour preset (``pipeline.contour`` in its preset ``<figure>.yaml``);
its panels are the contour presets of the same env and N (:func:`pipelines.index.contour_panels`:
Counting N=5 and ADAPT N=5 for 4.14 and 4.15 alike). The sweeps are issue 3's (the
``adapt_optuna`` sweeper of ``hydra_plugins/adapt_sweeper``); this stage runs them through their
CLIs for the profile of ``params.yaml`` and collects the results:

1. for every panel preset, and for ADAPT also with the printed J, the resumable Optuna sweep
   ``python -m adapt.train --multirun <panel overrides> <profile overrides>`` (a finished study
   is not re-run; an interrupted one resumes); for Deep Sea also under ``protocol=thesis_code``
   (the published code's Deep Sea and algorithms; its ADAPT is the printed J, so there is no
   consistent-J study of it) (:func:`pipelines.index.contour_variants`);
2. the trials of every study into ``results/<figure>/trials.csv`` (one row per trial: panel,
   objective, protocol, state, batch size, epochs, objective value, the study's env's optimal
   return);
3. ``figures/<figure>.png``/``.pdf`` drawn from that table (:func:`draw_contours`): one row of
   panels per protocol (text: Counting, ADAPT consistent J, ADAPT printed J; thesis code:
   Counting, ADAPT printed J) on one colour scale.

Studies live in ``multirun/pipeline/optuna/<profile>-v<results version>.db``: the smoke and full
profiles never share a study, and a new results version (``adapt/version.py``) starts new
studies, as the run stages re-run their runs. The figure is logged to MLflow (experiment
``figures``) with the study names.

Interrupting (Ctrl-C, SIGTERM) stops the sweeps; their finished trials stay in the studies and the
next invocation resumes them.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys

import optuna
import pandas as pd

from adapt.run.tracking import TrackedRun
from adapt.sweeps.contour import draw_contours, trials_table
from adapt.sweeps.studies import open_storage
from pipelines.index import compose_sweep, figure_studies, load_index
from pipelines.plot import profile_note, save
from pipelines.run import STATE, Command, launcher_overrides, run_commands
from pipelines.spec import PROJECT_ROOT, current_profile, load_group_files

FIGURES = PROJECT_ROOT / "figures"
RESULTS = PROJECT_ROOT / "results"
#: keys of a composed sweep config that do not change its studies' trials


def storage(profile: str, version: str) -> str:
    """The studies' SQLite file of a profile and results version."""
    folder = STATE / "optuna"
    folder.mkdir(parents=True, exist_ok=True)
    tag = version if version.isdigit() else hashlib.sha1(version.encode()).hexdigest()[:10]
    return f"sqlite:///{folder / f'{profile}-v{tag}.db'}"


def complete_trials(panel) -> int:
    """COMPLETE trials of the panel's study (0 if it does not exist yet)."""
    try:
        study = optuna.load_study(study_name=panel.study_name, storage=open_storage(panel.storage))
    except KeyError:
        return 0
    return len(study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,)))


def wanted_trials(overrides: list[str]) -> int:
    """The sweep's ``hydra.sweeper.n_trials`` (the preset's unless overridden)."""
    return int(compose_sweep(overrides).hydra.sweeper.n_trials)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m pipelines.contour", description=__doc__.split("\n")[0]
    )
    parser.add_argument("figure", help="a contour figure: a preset with pipeline.contour")
    parser.add_argument("--profile", choices=("smoke", "full"))
    parser.add_argument("--jobs", type=int, default=None, help="sweeps run side by side")
    parser.add_argument("--no-mlflow", action="store_true")
    parser.add_argument(
        "--sweeps-only", action="store_true", help="run the missing sweeps, write no outputs"
    )
    parser.add_argument(
        "--table-only",
        action="store_true",
        help="run the missing sweeps and write results/<figure>/trials.csv, draw nothing "
        "(the sweep stage)",
    )
    parser.add_argument(
        "--from-table",
        action="store_true",
        help="draw the figure from results/<figure>/trials.csv, run and read no study "
        "(the contour stage)",
    )
    args = parser.parse_args(argv)

    profile = args.profile or current_profile()
    index = load_index()
    if args.figure not in index["contours"]:
        parser.error(f"{args.figure}: not a contour figure ({', '.join(index['contours'])})")
    title = index["specs"][args.figure]["title"]
    trials = RESULTS / args.figure / "trials.csv"
    if args.from_table:
        table = pd.read_csv(trials)
        fig = draw_contours(table, title, profile_note(profile))
        files = save(fig, args.figure, FIGURES)
        print(f"[{args.figure}] wrote {', '.join(str(p.relative_to(PROJECT_ROOT)) for p in files)}")
        if not args.no_mlflow:
            log_figure(args.figure, [*files, trials], sorted(set(table["study"])), "", profile)
        return 0
    jobs = args.jobs or int(os.environ.get("ADAPT_PIPELINE_JOBS", os.cpu_count() or 1))
    try:
        launcher = launcher_overrides()
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    panels = index["contours"][args.figure]["panels"]
    version = index["sweep"][args.figure]["version"]
    store = storage(profile, version)
    studies = figure_studies(panels, load_group_files(panels), profile, store)
    commands = []
    for panel in studies:
        arguments = list(panel.arguments)  # after "python -m adapt.train --multirun"
        if complete_trials(panel) >= wanted_trials(arguments):
            continue  # a finished study (e.g. the other figure of a pair ran it)
        commands.append(Command(len(commands), arguments, [], launcher))
    folder = STATE / args.figure / "contour"
    log = lambda message: print(f"[{args.figure}] {message}", flush=True)  # noqa: E731
    log(f"profile {profile}: {len(studies)} studies, {len(commands)} to run (results {version})")
    if launcher:  # each study waits on the cluster for its trials: all studies at once
        jobs = max(1, len(commands))
    try:
        codes = run_commands(commands, jobs, folder, log)
    except KeyboardInterrupt:
        log("interrupted: finished trials are kept in the studies; run again to resume")
        return 130
    if any(codes):
        log(f"{sum(1 for c in codes if c)} sweeps failed; see {folder}")
        return 1
    if args.sweeps_only:
        log("sweeps done")
        return 0
    table = trials_table(args.figure, studies)
    (RESULTS / args.figure).mkdir(parents=True, exist_ok=True)
    table.to_csv(trials, index=False, float_format="%.10g")
    if args.table_only:
        print(f"[{args.figure}] wrote {trials.relative_to(PROJECT_ROOT)}")
        return 0
    fig = draw_contours(table, title, profile_note(profile))
    files = save(fig, args.figure, FIGURES)
    print(
        f"[{args.figure}] wrote "
        f"{', '.join(str(p.relative_to(PROJECT_ROOT)) for p in [*files, trials])}"
    )
    if not args.no_mlflow:
        studied = sorted({p.study_name for p in studies})
        log_figure(args.figure, [*files, trials], studied, store, profile)
    return 0


def log_figure(figure: str, files: list, studies: list[str], store: str, profile: str) -> None:
    """The figure and its table as artifacts of one run of MLflow experiment ``figures``."""
    tags = {
        "figure": figure,
        "source_studies": ",".join(studies),
        "source_storage": store or "results/" + figure + "/trials.csv",
        "profile": profile,
    }
    with TrackedRun("figures", figure, tags=tags) as tracked:
        for path in files:
            tracked.log_artifact(path)


if __name__ == "__main__":
    sys.exit(main())
