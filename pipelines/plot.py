"""``python -m pipelines.plot <figure>``: draw one thesis figure from its run group's table.

Reads only ``results/<group>/curves.csv.gz`` (never the algorithms) and writes
``figures/<figure>.png`` and ``.pdf``; then logs both, with the list of runs drawn, as the
artifacts of one MLflow run of experiment ``figures`` (tags ``figure``, ``source_experiment``,
``source_runs``). Every curve is the mean over seeds of one condition with a pointwise 95%
bootstrap band (``pipelines.stats.curve_band``); the legend gives the number of seeds (and,
for Deep Sea, how many runs end near-optimal); the optimal return is a dashed grey line.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import textwrap
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from adapt.run import names
from pipelines.export import RESULTS, primary_metric, read_curves, runs_table
from pipelines.stats import curve_band

PROJECT_ROOT = Path(__file__).resolve().parents[1]
FIGURES = PROJECT_ROOT / "figures"
MAX_POINTS = 250

#: each label's colour, in the thesis' order of legends
LABEL_COLOURS = {
    "adapt-printed": "tab:orange",
    "adapt-consistent": "tab:blue",
    "counting": "tab:green",
    "counting-truemodel": "darkgreen",
    "ppo": "tab:red",
    "a2c": "tab:purple",
    "reinforce": "tab:brown",
    # exploration (issue 14, beyond the thesis)
    "counting-bonus": "lime",
    "counting-posterior": "olive",
    "counting-natural": "darkseagreen",
    "counting-bonus-natural": "magenta",
    "counting-posterior-natural": "darkkhaki",
    "adapt-consistent-bonus": "deepskyblue",
    "adapt-consistent-posterior": "navy",
    "adapt-printed-bonus": "gold",
    "adapt-printed-posterior": "peru",
    "adapt-consistent-natural": "cornflowerblue",
    "adapt-consistent-bonus-natural": "crimson",
    "adapt-consistent-posterior-natural": "slateblue",
}
LINESTYLES = ("-", ":", "-.", (0, (1, 3)))
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")


def _number(text: str) -> str:
    value = float(text)
    return f"{int(value):,}" if value.is_integer() and abs(value) >= 1000 else f"{value:g}"


def format_value(column: str, value) -> str:
    """How a condition value reads in a legend or a panel title."""
    value = "" if value is None else str(value)
    if column == "label":
        label = names.labels().get(value)
        return label.legend if label else value
    if column == "env.id":
        return names.env_titles().get(value, value)
    if column == "optimizer._target_":
        return value.rsplit(".", 1)[-1]
    if column == "optimizer.lr":
        return f"lr = {_number(value)}"
    if column == "total_timesteps":
        return f"{_number(value)} steps"
    if column == "protocol.name":
        return names.protocol_captions().get(value, f"protocol {value}")
    if column == "features.sine":
        return "cos-sin" if value == "True" else "cos"
    if column == "objective":
        return f"{value} J"
    return f"{column}={value}"


def episode_steps(row: pd.Series) -> float:
    """A Deep Sea episode's length in steps: N (bsuite's), N − 1 (the thesis code's)."""
    n = float(row["n"])
    return n - 1 if row["env.id"] == "adapt/DeepSeaThesisCode-v0" else n


def kernel_name(row: pd.Series) -> str:
    """The thesis' names of the RFF variants: gaussian1 (cosine), gaussian2 (cosine-sine)…"""
    return f"{row['features.kernel']}{2 if row['features.sine'] == 'True' else 1}"


@dataclass(frozen=True)
class FigureSpec:
    """How one figure is drawn from its group's curves table."""

    group: str
    title: str
    panels: tuple[str, ...] = ()
    curves: tuple[str, ...] = ("label",)
    metric: str = "primary"  # primary | train/objective | eval/return
    xlabel: str = "Timesteps"
    ylabel: str = "Average reward"
    per_episode: bool = False  # x in episodes (step / episode length): Deep Sea
    success: bool = False  # legend: runs ending near-optimal
    optimum: bool = True
    curve_name: Callable[[pd.Series], str] | None = None


#: a figure spec's ``curve_name`` (its preset names one): how a curve is named in the legend
CURVE_NAMES: dict[str, Callable[[pd.Series], str]] = {"kernel": kernel_name}


def figure_spec(figure: str, index: dict | None = None) -> FigureSpec:
    """The spec of ``figure`` as its group's preset states it (``pipeline.figures``), read from
    ``results/index.yaml`` (:mod:`pipelines.index`)."""
    from pipelines.index import load_index

    index = index if index is not None else load_index()
    if figure not in index["figures"]:
        raise KeyError(f"{figure}: no run group draws it ({', '.join(index['figures'])})")
    spec = dict(index["specs"][figure])
    for key in ("panels", "curves"):
        if key in spec:
            spec[key] = tuple(spec[key])
    if "curve_name" in spec:
        spec["curve_name"] = CURVE_NAMES[spec["curve_name"]]
    return FigureSpec(index["figures"][figure], **spec)


#: values shown in this order (the thesis'), per column; others sort after them
ORDER = {
    "env.id": ["FrozenLake-v1", "CliffWalking-v1", "Taxi-v4"],
    "features.sine": ["False", "True"],
    "label": list(LABEL_COLOURS),
}


def _order(column: str) -> list[str]:
    """:data:`ORDER`, and the protocols in the order of their configs (the thesis' text first)."""
    return {**ORDER, "protocol.name": list(names.protocol_titles())}.get(column, [])


def natural_key(key, columns: Sequence[str] = ()) -> tuple:
    """The thesis' order where known (:data:`ORDER`), numbers as numbers ("800" before
    "10000"), the rest as text."""
    key = key if isinstance(key, tuple) else (key,)
    columns = tuple(columns) + ("",) * (len(key) - len(columns))
    out = []
    for column, value in zip(columns, key, strict=True):
        known = _order(column)
        if str(value) in known:
            out.append((0, float(known.index(str(value))), ""))
            continue
        try:
            out.append((1, float(value), ""))
        except (TypeError, ValueError):
            out.append((2, 0.0, str(value)))
    return tuple(out)


def _subsample(steps: np.ndarray, limit: int = MAX_POINTS) -> np.ndarray:
    if len(steps) <= limit:
        return steps
    index = np.unique(np.linspace(0, len(steps) - 1, limit).round().astype(int))
    return steps[index]


@dataclass
class Curve:
    key: tuple
    name: str
    x: np.ndarray
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    seeds: int
    failed: int
    near_optimal: int | None


def aggregate(
    table: pd.DataFrame, metric: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Steps and mean/band over the FINISHED runs of one condition, at the steps every run has."""
    finished = table[table["status"] == "FINISHED"]
    wide = finished.pivot_table(index="step", columns="run_id", values=metric, aggfunc="last")
    wide = wide.dropna(axis=0, how="any")
    if wide.empty:
        empty = np.array([])
        return empty, empty, empty, empty
    steps = _subsample(wide.index.to_numpy())
    mean, low, high = curve_band(wide.loc[steps].to_numpy().T)
    return steps, mean, low, high


def curves_of(spec: FigureSpec, panel: pd.DataFrame) -> list[Curve]:
    metric = primary_metric(panel) if spec.metric == "primary" else spec.metric
    runs = runs_table(panel) if spec.success else None
    out = []
    cells = sorted(
        panel.groupby(list(spec.curves), sort=False, dropna=False),
        key=lambda c: natural_key(c[0], spec.curves),
    )
    for key, cell in cells:
        key = key if isinstance(key, tuple) else (key,)
        steps, mean, low, high = aggregate(cell, metric)
        if spec.per_episode and len(steps):
            steps = steps / episode_steps(cell.iloc[0])
        first = cell.iloc[0]
        if spec.curve_name is not None:
            name = spec.curve_name(first)
        else:
            name = ", ".join(format_value(c, v) for c, v in zip(spec.curves, key, strict=True))
        statuses = cell.groupby("run_id")["status"].first()
        near = None
        if runs is not None:
            mine = runs[runs["run_id"].isin(statuses.index)]
            near = int(mine["near_optimal"].fillna(False).astype(bool).sum())
        out.append(
            Curve(
                key,
                name,
                steps,
                mean,
                low,
                high,
                int((statuses == "FINISHED").sum()),
                int((statuses != "FINISHED").sum()),
                near,
            )
        )
    return out


def _colour(spec: FigureSpec, curve: Curve, index: int) -> str:
    if spec.curves[0] == "label":
        return LABEL_COLOURS.get(str(curve.key[0]), f"C{index % 10}")
    return f"C{index % 10}"


def draw(spec: FigureSpec, table: pd.DataFrame, note: str = ""):
    """The matplotlib figure of ``spec`` from a curves table."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if spec.panels:
        panels = sorted(
            table.groupby(list(spec.panels), sort=False, dropna=False),
            key=lambda item: natural_key(item[0], spec.panels),
        )
    else:
        panels = [((), table)]
    columns = min(3, len(panels))
    rows = int(np.ceil(len(panels) / columns))
    fig, axes = plt.subplots(
        rows, columns, figsize=(5.2 * columns, 4.0 * rows + 0.6), squeeze=False
    )
    first_keys = sorted(
        table[spec.curves[0]].unique().tolist(), key=lambda v: natural_key(v, spec.curves[:1])
    )
    legend_rows = 0
    for ax, (panel_key, panel) in zip(axes.flat, panels, strict=False):
        panel_key = panel_key if isinstance(panel_key, tuple) else (panel_key,)
        styles: dict = {}
        for index, curve in enumerate(curves_of(spec, panel)):
            if not len(curve.x):
                continue
            colour = _colour(spec, curve, first_keys.index(curve.key[0]))
            style = "-"
            if len(spec.curves) > 1:
                style = styles.setdefault(curve.key[1], LINESTYLES[len(styles) % len(LINESTYLES)])
            legend = f"{curve.name} (n={curve.seeds}"
            if curve.failed:
                legend += f", {curve.failed} failed"
            if curve.near_optimal is not None:
                legend += f"; {curve.near_optimal}/{curve.seeds + curve.failed} end optimal"
            legend += ")"
            # markers, staggered and shrinking along the curves, keep coinciding curves
            # (e.g. ADAPT's consistent J and Counting on one-hot features) visible
            marker = MARKERS[index % len(MARKERS)]
            step = max(1, len(curve.x) // 8)
            size = max(3.0, 8.0 - 1.2 * index)
            width = 1.8
            if spec.curves[0] == "label":  # later curves thinner: coinciding ones stay visible
                width = max(1.0, 4.2 - 0.8 * index)
            ax.plot(
                curve.x,
                curve.mean,
                color=colour,
                linestyle=style,
                linewidth=width,
                marker=marker,
                markevery=(index * step // len(MARKERS) % step, step),
                ms=size,
                markerfacecolor="white" if index % 2 else colour,
                label=legend,
            )
            if np.isfinite(curve.low).any():
                ax.fill_between(
                    curve.x, curve.low, curve.high, color=colour, alpha=0.18, linewidth=0
                )
        if spec.optimum:
            optima = panel["optimal_return"].dropna().unique()
            if len(optima) == 1:
                ax.axhline(
                    optima[0],
                    color="grey",
                    linestyle="--",
                    linewidth=1.2,
                    label=f"optimal ({optima[0]:.3g})",
                )
        title = ", ".join(format_value(c, v) for c, v in zip(spec.panels, panel_key, strict=True))
        env_names = {format_value("env.id", e) for e in panel["env.id"].unique()}
        if not {"env.id", "protocol.name"} & set(spec.panels):  # the protocol names its env
            title = ", ".join([*sorted(env_names), title] if title else sorted(env_names))
        ax.set_title(title, fontsize=10)
        ax.set_xlabel(spec.xlabel)
        ax.set_ylabel(spec.ylabel)
        ax.grid(alpha=0.3)
        # below the axes, not over the curves: the bands fill most panels
        legend_box = ax.legend(
            fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, frameon=False
        )
        legend_rows = max(legend_rows, int(np.ceil(len(legend_box.texts) / 2)))
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    width, height = fig.get_size_inches()
    fig.set_size_inches(width, height + rows * 0.12 * legend_rows)
    fig.suptitle(spec.title, fontsize=12)
    caption = "Mean over seeds; shaded: 95% bootstrap CI."
    if spec.metric == "primary" and primary_metric(table) == "eval/exact_return":
        caption += " Reward: exact expected return of the greedy policy on the true model."
    elif spec.metric != "train/objective":
        episodes = ", ".join(sorted(set(table.get("eval.episodes", pd.Series(["10"])).astype(str))))
        caption += f" Reward: mean return of {episodes} greedy evaluation episodes."
    if spec.success:
        caption += " 'End optimal': final return within 10% of the optimum."
    width = fig.get_size_inches()[0]
    lines = textwrap.wrap(caption, int(width * 17))
    if note:
        lines += textwrap.wrap(note, int(width * 17))
    bottom = (0.06 + 0.16 * len(lines)) / fig.get_size_inches()[1]
    for i, line in enumerate(reversed(lines)):
        is_note = note and i < len(lines) - len(textwrap.wrap(caption, int(width * 17)))
        fig.text(
            0.01,
            (0.03 + 0.16 * i) / fig.get_size_inches()[1],
            line,
            fontsize=8 if is_note else 7,
            color="firebrick" if is_note else "dimgray",
            ha="left",
            va="bottom",
        )
    fig.tight_layout(rect=(0, bottom, 1, 1))
    return fig


def save(fig, name: str, folder: Path = FIGURES) -> list[Path]:
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    png, pdf = folder / f"{name}.png", folder / f"{name}.pdf"
    fig.savefig(png, dpi=110, metadata={"Software": None})
    fig.savefig(pdf, metadata={"Creator": None, "Producer": None, "CreationDate": None})
    plt.close(fig)
    return [png, pdf]


def log_to_mlflow(
    name: str, spec: FigureSpec, files: Sequence[Path], run_ids: Sequence[str], profile: str
) -> str:
    """One run of experiment ``figures`` holding the figure and the ids of the runs drawn."""
    from adapt.run.tracking import TrackedRun

    joined = ",".join(run_ids)
    tags = {
        "figure": name,
        "source_experiment": spec.group,
        "source_run_count": str(len(run_ids)),
        "source_runs": joined if len(joined) <= 5000 else "see artifact source_runs.txt",
        "profile": profile,
        "mlflow.note.content": f"{spec.title}; drawn from {len(run_ids)} runs of experiment "
        f"{spec.group} (results/{spec.group}/curves.csv.gz, profile {profile}).",
    }
    with TrackedRun("figures", name, tags=tags) as run:
        for path in files:
            run.log_artifact(path)
        with tempfile.TemporaryDirectory() as folder:
            listing = Path(folder) / "source_runs.txt"
            listing.write_text("\n".join(run_ids) + "\n")
            run.log_artifact(listing)
        return run.run_id


def profile_note(profile: str) -> str:
    if profile == "full":
        return ""
    return f"profile={profile}: few seeds, reduced budgets - illustrative only, not evidence"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m pipelines.plot", description=__doc__.split("\n")[0]
    )
    parser.add_argument("figure", help="a figure of a run group (results/index.yaml)")
    parser.add_argument("--results", type=Path, default=RESULTS)
    parser.add_argument("--out", type=Path, default=FIGURES)
    parser.add_argument("--profile", help="default: params.yaml's (printed on smoke figures)")
    parser.add_argument("--no-mlflow", action="store_true", help="do not log the figure")
    args = parser.parse_args(argv)
    if args.profile is None:
        from pipelines.spec import current_profile

        args.profile = current_profile()
    spec = figure_spec(args.figure)
    table = read_curves(spec.group, args.results)
    files = save(draw(spec, table, profile_note(args.profile)), args.figure, args.out)
    print(f"[{args.figure}] wrote " + ", ".join(str(p) for p in files))
    if not args.no_mlflow:
        run_id = log_to_mlflow(
            args.figure, spec, files, sorted(table["run_id"].unique()), args.profile
        )
        print(f"[{args.figure}] logged to MLflow experiment 'figures', run {run_id}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
