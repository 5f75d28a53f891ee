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
import sys
import textwrap

import numpy as np
import pandas as pd

from adapt.run import names
from pipelines.index import components, contour_variants, load_index
from pipelines.run import STATE, Command, run_commands
from pipelines.spec import PROJECT_ROOT, GroupFile, current_profile, load_group_files

FIGURES = PROJECT_ROOT / "figures"
RESULTS = PROJECT_ROOT / "results"
#: panel columns: Counting, then ADAPT's consistent J, then its printed J
OBJECTIVE_ORDER = {"-": 0, "consistent J": 1, "printed J": 2}
#: keys of a composed sweep config that do not change its studies' trials
NEUTRAL = ("progress", "threads", "sweep.panels")


def storage(profile: str, version: str) -> str:
    """The studies' SQLite file of a profile and results version."""
    folder = STATE / "optuna"
    folder.mkdir(parents=True, exist_ok=True)
    tag = version if version.isdigit() else hashlib.sha1(version.encode()).hexdigest()[:10]
    return f"sqlite:///{folder / f'{profile}-v{tag}.db'}"


def _compose(overrides: list[str]):
    from hydra import compose, initialize_config_dir

    from adapt.run.config import CONF_DIR  # also registers the resolvers

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose("train", overrides=list(overrides), return_hydra_config=True)


def _panels(overrides: list[str]):
    """adapt.sweeps.contour's panels (label, study, the sweep command) for these overrides."""
    from hydra import compose, initialize_config_dir

    from adapt.run.config import CONF_DIR  # also registers the resolvers
    from adapt.sweeps.contour import panels_for

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        panels, _ = panels_for(
            lambda o: compose("train", overrides=list(o), return_hydra_config=True), overrides
        )
    return panels


def figure_studies(
    panels: list[str], files: dict[str, GroupFile], profile: str, store: str | None = None
) -> list[tuple[str, str, str, object]]:
    """(panel title, objective, protocol, Panel) of every study of a figure whose panels are the
    presets ``panels``, each study once (Counting's text study serves both objectives)."""
    studies, seen = [], set()
    for group in panels:
        base = [f"experiment={group}", *files[group].profile_overrides(profile), "progress=false"]
        if store:
            base.append(f"hydra.sweeper.storage={store}")
        for protocol, objective, extra in contour_variants(files[group]):
            for panel in _panels([*base, *extra]):
                if panel.study_name in seen:
                    continue
                seen.add(panel.study_name)
                adapt = "adapt-" in panel.study_name
                studies.append((panel.title, objective if adapt else "-", protocol, panel))
    return studies


def study_identities(
    figure: str, panels: list[str], files: dict[str, GroupFile], profile: str
) -> list[dict]:
    """What decides each study's trials: the study name, its trial config (without the keys
    that change no result), the sweeper's settings, their results version and components."""
    from omegaconf import OmegaConf, open_dict

    from adapt.run.config import run_config
    from adapt.run.tracking import flatten
    from adapt.version import job_version

    out = []
    for _, _, _, panel in figure_studies(panels, files, profile):
        cfg = _compose(panel.command.split()[4:])
        sweeper = OmegaConf.to_container(cfg.hydra.sweeper, resolve=True)
        sweeper.pop("storage", None)
        body = run_config(cfg)
        with open_dict(body):
            body.pop("hydra")
        params = {
            k: v
            for k, v in flatten(OmegaConf.to_container(body, resolve=True)).items()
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


def optimal_return(overrides: list[str]) -> float:
    """The env's optimal return within the evaluation horizon (as the runs log it)."""
    from hydra import compose, initialize_config_dir
    from hydra.utils import instantiate

    import adapt.core.envs  # noqa: F401
    from adapt.core.evaluation import Evaluator
    from adapt.run.config import CONF_DIR

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose("train", overrides=[o for o in overrides if not o.startswith("hydra.")])
    evaluator = Evaluator(instantiate(cfg.env), cfg.eval.episodes, cfg.eval.max_steps, seed=0)
    value = evaluator.optimal_return
    return float("nan") if value is None else float(value)


def complete_trials(panel) -> int:
    """COMPLETE trials of the panel's study (0 if it does not exist yet)."""
    import optuna

    try:
        study = optuna.load_study(study_name=panel.study_name, storage=panel.storage)
    except KeyError:
        return 0
    return len(study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,)))


def wanted_trials(overrides: list[str]) -> int:
    """The sweep's ``hydra.sweeper.n_trials`` (the preset's unless overridden)."""
    from hydra import compose, initialize_config_dir

    from adapt.run.config import CONF_DIR

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose("train", overrides=overrides, return_hydra_config=True)
    return int(cfg.hydra.sweeper.n_trials)


TRIAL_COLUMNS = [
    "figure",
    "panel",
    "objective",
    "protocol",
    "study",
    "number",
    "state",
    "algorithm.batch_size",
    "algorithm.epochs",
    "value",
    "seeds",
    "optimal_return",
]


def trials_table(figure: str, studies: list[tuple[str, str, str, object]]) -> pd.DataFrame:
    """One row per trial of each (panel label, objective, protocol, Panel) study."""
    import optuna

    rows = []
    for label, objective, protocol, panel in studies:
        try:
            study = optuna.load_study(study_name=panel.study_name, storage=panel.storage)
        except KeyError:
            continue
        optimum = optimal_return(panel.command.split()[4:])
        for trial in study.get_trials(deepcopy=False):
            rows.append(
                {
                    "figure": figure,
                    "panel": label,
                    "objective": objective,
                    "protocol": protocol,
                    "study": panel.study_name,
                    "number": trial.number,
                    "state": trial.state.name,
                    "algorithm.batch_size": trial.params.get("algorithm.batch_size"),
                    "algorithm.epochs": trial.params.get("algorithm.epochs"),
                    "value": trial.value,
                    "seeds": panel.seeds,
                    "optimal_return": optimum,
                }
            )
    return pd.DataFrame(rows, columns=TRIAL_COLUMNS)


def _grid(table: pd.DataFrame) -> tuple[list[str], list[str], dict]:
    """The figure's rows (protocols, text first), its columns (objectives: Counting "-", then
    ADAPT's consistent and printed J) and {(protocol, objective): (title, trials)}."""
    if "protocol" not in table:
        table = table.assign(protocol="text")
    protocols = sorted(
        table["protocol"].unique(), key=lambda p: (list(names.protocol_titles()) + [p]).index(p)
    )
    objectives = sorted(table["objective"].unique(), key=lambda o: OBJECTIVE_ORDER.get(o, 3))
    studies = {}
    for (protocol, objective), trials in table.groupby(["protocol", "objective"], sort=False):
        title = str(trials["panel"].iloc[0]).replace(" (", "\n(", 1)
        if len(protocols) > 1:
            title = f"{names.protocol_titles().get(protocol, protocol)}: {title}"
        studies[(protocol, objective)] = (title, trials)
    return protocols, objectives, studies


def _optimum(trials: pd.DataFrame) -> float:
    values = trials["optimal_return"].dropna()
    return float(values.iloc[0]) if len(values) else np.nan


def _caption(optima: dict[str, float]) -> str:
    """The colour bar's reference lines: one optimum, or one per protocol (row)."""
    from pipelines.stats import near_optimal_threshold

    finite = {p: o for p, o in optima.items() if np.isfinite(o)}
    if not finite:
        return "One colour scale for all panels."
    if len(set(finite.values())) == 1:
        optimum = next(iter(finite.values()))
        return (
            f"One colour scale for all panels. Colour bar: red line = optimal return "
            f"({optimum:.3g}), dashed = near-optimal threshold "
            f"({near_optimal_threshold(optimum):.3g})."
        )
    listed = lambda f: ", ".join(  # noqa: E731
        f"{names.protocol_titles().get(p, p)} {f(o):.4g}" for p, o in finite.items()
    )
    return (
        "Rows: protocol text (Algorithms 5/6 on bsuite's Deep Sea) and thesis code (its Deep Sea "
        "and algorithms). One colour scale for all panels. Colour bar: red lines = optimal "
        f"returns ({listed(float)}), dashed = near-optimal thresholds "
        f"({listed(near_optimal_threshold)}); each panel counts its trials against its own "
        "env's threshold."
    )


def draw_contours(table: pd.DataFrame, title: str, note: str = ""):
    """One contour panel per study (batch size × epochs → mean final return), one row per
    protocol, drawn from the trials table with one colour scale for all panels, so that their
    regions compare directly.

    The surface is matplotlib's linear interpolation over the Delaunay triangulation of the
    COMPLETE trials (``tricontourf``); trials are dots, filled white where the trial is
    near-optimal against its own study's optimum (``pipelines.stats.near_optimal_threshold``;
    the thesis code's Deep Sea has a slightly different one), the share the claims count.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pipelines.stats import near_optimal_threshold

    protocols, objectives, studies = _grid(table)
    # one env per row: its optimum, from any of its studies
    optima = {p: next(_optimum(s[1]) for k, s in studies.items() if k[0] == p) for p in protocols}
    complete = table[table["state"] == "COMPLETE"]
    values = complete["value"].to_numpy(dtype=float)
    low = float(np.nanmin(values)) if len(values) else 0.0
    high = float(np.nanmax(values)) if len(values) else 1.0
    high = max([high, *(o for o in optima.values() if np.isfinite(o))])
    if high - low < 1e-9:
        low, high = low - 0.5, high + 0.5
    levels = np.linspace(low, high, 21)
    # filled contours leave out values lying exactly on the outer levels (a flat study at the
    # optimum drew nothing): widen the outer levels by a hair
    levels[0], levels[-1] = low - 1e-6 * (high - low), high + 1e-6 * (high - low)
    height = 4.9  # inches per row
    rows, columns = max(1, len(protocols)), max(1, len(objectives))
    fig, axes = plt.subplots(
        rows,
        columns,
        figsize=(4.6 * columns + 1.2, height * rows),
        squeeze=False,
        layout="constrained",  # sizes the colour bar with its ticks and label
    )
    # below the panels, in inches: the note, the caption (wrapped left of the legend), a margin
    width = fig.get_size_inches()[0]
    caption = textwrap.wrap(_caption(optima), int((width - 2.6) * 17))
    note_height = 0.2 if note else 0.0
    strip = (0.17 + note_height + 0.13 * len(caption)) / (height * rows)
    fig.get_layout_engine().set(rect=(0, strip, 1, 1 - strip))
    filled, drawn = None, []
    for row, protocol in enumerate(protocols):
        for column, objective in enumerate(objectives):
            ax = axes[row][column]
            if (protocol, objective) not in studies:
                ax.set_visible(False)  # e.g. no consistent-J study of the thesis code
                continue
            panel_title, trials = studies[(protocol, objective)]
            optimum = _optimum(trials)
            threshold = near_optimal_threshold(optimum) if np.isfinite(optimum) else np.inf
            contours = _draw_panel(ax, panel_title, trials, levels, threshold)
            filled = contours if contours is not None else filled
            drawn.append(ax)
    if filled is not None:
        bar = fig.colorbar(filled, ax=drawn, fraction=0.03, pad=0.02)
        bar.set_ticks(np.linspace(low, high, 6))
        bar.ax.yaxis.set_major_formatter("{x:.3g}")
        bar.set_label("mean final return over seeds")
        for optimum in {o for o in optima.values() if np.isfinite(o)}:
            bar.ax.axhline(optimum, color="red", linewidth=2.5)
            bar.ax.axhline(
                near_optimal_threshold(optimum), color="white", linewidth=1.5, linestyle="--"
            )
    if drawn:  # below the panels, off the data
        handles, labels = drawn[0].get_legend_handles_labels()
        fig.legend(handles, labels, fontsize=7, loc="lower right", ncol=2, frameon=False)
    fig.suptitle(title, fontsize=11)
    inch = 1 / (height * rows)
    fig.text(
        0.01,
        (0.05 + note_height) * inch,
        "\n".join(caption),
        fontsize=7,
        color="dimgray",
        va="bottom",
    )
    if note:
        fig.text(0.01, 0.05 * inch, note, fontsize=8, color="firebrick", va="bottom")
    return fig


def _draw_panel(ax, title: str, trials: pd.DataFrame, levels: np.ndarray, threshold: float):  # noqa: ANN001
    """One study's contour and trials in ``ax``; the filled contour set (None if too few)."""
    done = trials[trials["state"] == "COMPLETE"].dropna(
        subset=["algorithm.batch_size", "algorithm.epochs", "value"]
    )
    x = done["algorithm.batch_size"].to_numpy(dtype=float)
    y = done["algorithm.epochs"].to_numpy(dtype=float)
    z = done["value"].to_numpy(dtype=float)
    seeds = int(done["seeds"].iloc[0]) if len(done) else 0
    good = z >= threshold
    filled = None
    if len(done) >= 3 and np.ptp(x) > 0 and np.ptp(y) > 0:
        filled = ax.tricontourf(x, y, z, levels=levels, cmap="viridis", extend="neither")
        ax.tricontour(x, y, z, levels=levels[::4], colors="k", linewidths=0.4, alpha=0.5)
    else:
        ax.text(
            0.5,
            0.5,
            f"{len(done)} complete trials: too few to draw",
            ha="center",
            va="center",
            transform=ax.transAxes,
            fontsize=9,
        )
    ax.scatter(x[~good], y[~good], s=14, c="black", zorder=3, label="trial")
    ax.scatter(
        x[good], y[good], s=18, c="white", edgecolors="black", zorder=3, label="near-optimal trial"
    )
    share = f"{int(good.sum())}/{len(done)} near-optimal" if np.isfinite(threshold) else ""
    ax.set_title(
        f"{title}\n{len(done)} trials × {seeds} seed{'s' if seeds != 1 else ''}, {share}",
        fontsize=9,
    )
    ax.set_xlabel("batch size (env steps per batch)")
    ax.set_ylabel("epochs of policy optimisation per batch")
    ax.grid(alpha=0.3)
    if len(done):  # pad the trials' range so that dots on its edge are drawn whole
        for set_lim, v in ((ax.set_xlim, x), (ax.set_ylim, y)):
            pad = 0.04 * max(np.ptp(v), 1.0)
            set_lim(v.min() - pad, v.max() + pad)
    return filled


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
    import os

    from pipelines.plot import profile_note, save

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
    panels = index["contours"][args.figure]["panels"]
    version = index["sweep"][args.figure]["version"]
    store = storage(profile, version)
    studies = figure_studies(panels, load_group_files(panels), profile, store)
    commands = []
    for _, _, _, panel in studies:
        arguments = panel.command.split()[4:]  # after "python -m adapt.train --multirun"
        if complete_trials(panel) >= wanted_trials(arguments):
            continue  # a finished study (e.g. the other figure of a pair ran it)
        commands.append(Command(len(commands), arguments, []))
    folder = STATE / args.figure / "contour"
    log = lambda message: print(f"[{args.figure}] {message}", flush=True)  # noqa: E731
    log(f"profile {profile}: {len(studies)} studies, {len(commands)} to run (results {version})")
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
        studied = sorted({p.study_name for *_, p in studies})
        log_figure(args.figure, [*files, trials], studied, store, profile)
    return 0


def log_figure(figure: str, files: list, studies: list[str], store: str, profile: str) -> None:
    """The figure and its table as artifacts of one run of MLflow experiment ``figures``."""
    from adapt.run.tracking import TrackedRun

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
