"""Contour plots of Optuna studies over batch size × epochs per batch (thesis §4.2).

:func:`trials_table` reads the trials of some studies into one table; :func:`draw_contours`
draws a table as panels of the mean final return (``tricontourf`` over the trials) on one colour
scale — the sweeper's artifact of each sweep, ``python -m adapt.sweeps.contour`` and the
pipeline's contour figures (``pipelines/contour.py``) all draw with it.

``python -m adapt.sweeps.contour experiment=<contour preset> [n=5] [...]`` re-draws a sweep's
studies (nothing is run): the same overrides as the sweep command; writes
``contours/<study>.png`` and Optuna's interactive ``<study>.html`` (or ``--out DIR``) and logs
them to the study's MLflow parent run.
"""

from __future__ import annotations

import argparse
import hashlib
import re
import sys
import textwrap
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd
from hydra.utils import get_class
from omegaconf import DictConfig, OmegaConf

from adapt.core.evaluation import near_optimal_threshold
from adapt.run import names
from adapt.run.build import make_evaluator
from adapt.run.config import (
    CONF_DIR,
    SEARCHPATH,
    ConfigError,
    check_group_choices,
    compose_train,
    searchpath_overrides,
)
from adapt.run.names import run_names
from adapt.run.tracking import home, redact
from adapt.sweeps.studies import (
    held_slot,
    hydra_quoted,
    open_storage,
    parent_attr,
    resolve_storage,
    study_name_for,
)

PARAMS = ("algorithm.batch_size", "algorithm.epochs")
AXIS_LABELS = {
    "algorithm.batch_size": "batch size (env steps per batch)",
    "algorithm.epochs": "epochs of policy optimisation per batch",
}
Compose = Callable[[Sequence[str]], DictConfig]


@dataclass
class Panel:
    """One study drawn in one axes."""

    title: str
    study_name: str
    storage: str
    command: str
    seeds: int
    tabular: bool
    objective: str  # "-" (no objective: Counting), "consistent J" or "printed J"
    protocol: str
    #: the sweep command's overrides, one per item (``command`` joins them for reading)
    arguments: tuple[str, ...] = ()


def _key(override: str) -> str:
    return override.split("=", 1)[0].lstrip("+~")


def _panel(label: str, cfg: DictConfig, overrides: Sequence[str]) -> Panel:
    env = run_names(cfg).env_text
    objective = cfg.algorithm.get("objective")
    what = f"{label}, {objective} J" if objective else label
    lr = OmegaConf.select(cfg, "optimizer.lr")
    name = OmegaConf.select(cfg, "hydra.sweeper.study_name") or study_name_for(cfg)
    folders = OmegaConf.select(cfg, "hydra.searchpath", default=None)  # a user's config folders
    if folders and not searchpath_overrides(overrides):
        listed = ",".join(hydra_quoted(str(f)) for f in folders)  # paths are data
        overrides = [f"{SEARCHPATH}=[{listed}]", *overrides]
    return Panel(
        title=f"{what} ({env}, lr={lr:g}, {cfg.total_timesteps:,} steps)",
        study_name=str(name),
        storage=resolve_storage(OmegaConf.select(cfg, "hydra.sweeper.storage")),
        command="python -m adapt.train --multirun " + " ".join(overrides),
        seeds=int(OmegaConf.select(cfg, "sweep.seeds", default=3)),
        tabular=bool(getattr(get_class(cfg.features._target_), "tabular", False)),
        objective=f"{objective} J" if objective else "-",
        protocol=str(OmegaConf.select(cfg, "protocol.name", default="text")),
        arguments=tuple(overrides),
    )


def panels_for(compose: Compose, overrides: Sequence[str]) -> tuple[list[Panel], int]:
    """The panels of the preset the overrides select, and the index of its own study.

    A panel's overrides (``sweep.panels.<label>``) replace the user's for the same keys; user
    overrides of keys the panel's config lacks (``algorithm.objective`` for Counting) are dropped.
    """
    cfg = compose(overrides)
    own_name = OmegaConf.select(cfg, "hydra.sweeper.study_name") or study_name_for(cfg)
    spec = OmegaConf.select(cfg, "sweep.panels")
    if not spec:  # the preset's own study, labelled by its algorithm's title ("Counting")
        choice = OmegaConf.select(cfg, "hydra.runtime.choices.algorithm", default="")
        title = OmegaConf.select(cfg, "names.algorithm_title", default=None)
        return [_panel(str(title or choice).strip() or "?", cfg, list(overrides))], 0
    panels, own = [], 0
    absent = object()
    for label, extra in spec.items():
        extra = [str(o) for o in extra]
        replaced = {_key(o) for o in extra}
        base = [o for o in overrides if _key(o) not in replaced]
        probe = compose([o for o in base if _key(o) == "experiment"] + extra)
        groups = OmegaConf.select(probe, "hydra.runtime.choices", default={}) or {}
        kept = [
            o
            for o in base
            if _key(o).startswith("hydra.")
            or _key(o) in groups
            or OmegaConf.select(probe, _key(o), default=absent) is not absent
        ]
        panel_overrides = [*kept, *extra]
        panel = _panel(str(label), compose(panel_overrides), panel_overrides)
        if panel.study_name == own_name:
            own = len(panels)
        panels.append(panel)
    return panels, own


def optimal_return(overrides: list[str]) -> float:
    """The env's optimal return within the evaluation horizon (as the runs log it)."""
    search = searchpath_overrides(overrides)
    cfg = compose_train([o for o in overrides if not o.startswith("hydra.") or o in search])
    value = make_evaluator(cfg).optimal_return
    return float("nan") if value is None else float(value)


#: panel columns: Counting, then ADAPT's consistent J, then its printed J
OBJECTIVE_ORDER = {"-": 0, "consistent J": 1, "printed J": 2}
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
    "wall_seconds",  # the trial's, asked to told (all its seeds); empty while it runs
]


def trial_seconds(trial) -> float | None:
    """A finished trial's wall time in seconds (Optuna's ``FrozenTrial.duration``, start to
    complete); ``None`` while it runs."""
    return trial.duration.total_seconds() if trial.duration is not None else None


def trials_table(figure: str, panels: Sequence[Panel]) -> pd.DataFrame:
    """One row per trial of each panel's study (a study not created yet has none), ``number``
    its slot (:func:`adapt.sweeps.studies.held_slot`): a trial cut off by an interruption has no
    row, and the trial asked after it takes its number, so a study continued after a kill gives
    the uninterrupted study's table."""
    import optuna

    rows = []
    for panel in panels:
        try:
            study = optuna.load_study(
                study_name=panel.study_name, storage=open_storage(panel.storage)
            )
        except KeyError:
            continue
        optimum = optimal_return(list(panel.arguments))
        held = [(held_slot(t), t) for t in study.get_trials(deepcopy=False)]
        kept = sorted(((s, t) for s, t in held if s is not None), key=lambda p: (p[0], p[1].number))
        for slot, trial in kept:
            rows.append(
                {
                    "figure": figure,
                    "panel": panel.title,
                    "objective": panel.objective,
                    "protocol": panel.protocol,
                    "study": panel.study_name,
                    "number": slot,
                    "state": trial.state.name,
                    "algorithm.batch_size": trial.params.get("algorithm.batch_size"),
                    "algorithm.epochs": trial.params.get("algorithm.epochs"),
                    "value": trial.value,
                    "seeds": panel.seeds,
                    "optimal_return": optimum,
                    "wall_seconds": trial_seconds(trial),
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
    near-optimal against its own study's optimum (``near_optimal_threshold``; the thesis
    code's Deep Sea has a slightly different one), the share the claims count.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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


def draw(panels: Sequence[Panel], path: Path, title: str = "") -> Path:
    """One PNG of the panels' studies (:func:`draw_contours` of their :func:`trials_table`)."""
    import matplotlib.pyplot as plt

    table = trials_table("", panels)
    title = title or " / ".join(p.study_name for p in panels)
    fig = draw_contours(table, title)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


#: what a contour's file name keeps of its study's name (anything else becomes ``_``)
_FILE_CHARACTERS = re.compile(r"[^\w.+=,@-]")
#: bytes of a file name's stem (most file systems allow 255 per name)
MAX_STEM_BYTES = 180


def file_name(study_name: str, suffix: str = ".png") -> str:
    """The contour's file name of a study: its name with ``/`` as ``__``
    (``<experiment>__adapt-consistent__deepsea-n5.png``). A name that is not such a plain file
    name (quotes, spaces, a leading dot or dash, too long) is made one: other characters as
    ``_``, shortened, and 8 hex digits of its hash keep two such names apart. Never a path
    outside the folder, never a hidden file."""
    stem = study_name.replace("/", "__")
    plain = _FILE_CHARACTERS.sub("_", stem).lstrip(".-")
    if not plain or plain != stem or len(plain.encode()) > MAX_STEM_BYTES:
        digest = hashlib.sha1(study_name.encode()).hexdigest()[:8]
        while len(plain.encode()) > MAX_STEM_BYTES - 9:
            plain = plain[:-1]
        plain = f"{plain}-{digest}" if plain else digest
    return plain + suffix


def draw_interactive(panel: Panel, path: Path) -> Path | None:
    """Optuna's interactive contour (``optuna.visualization.plot_contour``, plotly) of the
    panel's study over :data:`PARAMS` as one self-contained HTML file (plotly.js inside: the
    MLflow UI shows it offline); None while the study has no complete trial."""
    import optuna
    from optuna.trial import TrialState

    try:
        study = optuna.load_study(study_name=panel.study_name, storage=open_storage(panel.storage))
    except KeyError:
        return None
    if not study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        return None
    figure = optuna.visualization.plot_contour(
        study, params=list(PARAMS), target_name="mean final return over seeds"
    )
    figure.update_layout(title=f"{panel.title}<br>{panel.study_name}")
    for axis, key in (("xaxis", PARAMS[0]), ("yaxis", PARAMS[1])):
        figure.update_layout({axis: {"title": {"text": AXIS_LABELS[key]}}})
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.write_html(path, include_plotlyjs=True, full_html=True)
    return path


def draw_for_sweep(
    compose: Compose, overrides: Sequence[str], folder: str | Path, storage: str | None = None
) -> list[Path]:
    """The contour PNG of the sweep the overrides describe and its own study's interactive
    contour (:func:`draw_interactive`), in ``folder``.

    ``storage``: the URL the sweep connects with. The sweep's Hydra config holds it with its
    password masked (what jobs compose and save), so panels in that store read it with this
    one."""
    panels, own = panels_for(compose, overrides)
    if storage is not None:
        masked = redact(storage)
        panels = [replace(p, storage=storage) if p.storage == masked else p for p in panels]
    png = draw(panels, Path(folder) / file_name(panels[own].study_name))
    html = draw_interactive(panels[own], Path(folder) / file_name(panels[own].study_name, ".html"))
    return [png] if html is None else [png, html]


def _log_to_parent(panel: Panel, paths: Sequence[Path]) -> str | None:
    """Log ``paths`` to the study's MLflow parent run in the current store; its run id."""
    import optuna

    from adapt.run.tracking import log_run_artifact, tracking_uri

    try:
        study = optuna.load_study(study_name=panel.study_name, storage=open_storage(panel.storage))
    except KeyError:
        return None
    run_id = study.user_attrs.get(parent_attr(tracking_uri()))
    if run_id:
        for path in paths:
            log_run_artifact(run_id, path)
    return run_id


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m adapt.sweeps.contour", description=__doc__.splitlines()[0]
    )
    parser.add_argument(
        "overrides", nargs="*", help="the sweep's overrides, e.g. experiment=<contour preset> n=5"
    )
    parser.add_argument("--out", type=Path, default=None, help="folder (default: <home>/contours)")
    args = parser.parse_args(argv)
    try:
        check_group_choices(args.overrides)
        if not any(_key(o) == "experiment" for o in args.overrides):
            raise ConfigError("experiment=<preset> is required: a contour preset")
        from hydra import compose, initialize_config_dir

        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            panels, own = panels_for(
                lambda o: compose("train", overrides=list(o), return_hydra_config=True),
                args.overrides,
            )
    except ConfigError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    out = args.out if args.out is not None else home() / "contours"
    png = draw(panels, out / file_name(panels[own].study_name))
    html = draw_interactive(panels[own], out / file_name(panels[own].study_name, ".html"))
    drawn = [png] if html is None else [png, html]
    run_id = _log_to_parent(panels[own], drawn)
    shown = " ".join(str(p) for p in drawn)
    print(shown if run_id is None else f"{shown} (logged to MLflow run {run_id})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
