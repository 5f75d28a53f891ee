"""``python -m adapt.sweeps.contour experiment=fig4_15 [n=5] [...]``: re-draw a contour plot.

Reads the stored Optuna studies (nothing is run) and draws, with
``optuna.visualization.matplotlib.plot_contour``, the objective over batch size × epochs per
batch, one panel per study of the preset's ``sweep.panels`` (Counting left, ADAPT right where the
thesis shows a pair). Takes the same overrides as the sweep command; writes
``contours/<study>.png`` (or ``--out DIR``) and logs it to the study's MLflow parent run.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from hydra.utils import get_class
from omegaconf import DictConfig, OmegaConf

from adapt.run.config import CONF_DIR, ConfigError, check_group_choices
from adapt.run.names import run_names
from adapt.run.tracking import home
from adapt.sweeps.studies import parent_attr, resolve_storage, study_name_for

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


def _key(override: str) -> str:
    return override.split("=", 1)[0].lstrip("+~")


def _panel(label: str, cfg: DictConfig, overrides: Sequence[str]) -> Panel:
    env = run_names(cfg).env_text
    objective = cfg.algorithm.get("objective")
    what = f"{label}, {objective} J" if objective else label
    lr = OmegaConf.select(cfg, "optimizer.lr")
    name = OmegaConf.select(cfg, "hydra.sweeper.study_name") or study_name_for(cfg)
    return Panel(
        title=f"{what} ({env}, lr={lr:g}, {cfg.total_timesteps:,} steps)",
        study_name=str(name),
        storage=resolve_storage(OmegaConf.select(cfg, "hydra.sweeper.storage")),
        command="python -m adapt.train --multirun " + " ".join(overrides),
        seeds=int(OmegaConf.select(cfg, "sweep.seeds", default=3)),
        tabular=bool(getattr(get_class(cfg.features._target_), "tabular", False)),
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


@contextmanager
def _drawing_into(fig, ax):  # noqa: ANN001
    """Make ``plt.subplots()`` (as called inside optuna's plot_contour) return ``fig, ax``."""
    import matplotlib.pyplot as plt

    original = plt.subplots
    plt.subplots = lambda *args, **kwargs: (fig, ax)
    try:
        yield
    finally:
        plt.subplots = original


def _draw_panel(fig, ax, panel: Panel) -> int:  # noqa: ANN001
    import optuna
    from optuna.visualization.matplotlib import plot_contour

    ax.set_title(panel.title, fontsize=10)
    try:
        study = optuna.load_study(study_name=panel.study_name, storage=panel.storage)
    except KeyError:
        study = None
    complete = (
        []
        if study is None
        else study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    )
    usable = [t for t in complete if all(p in t.params for p in PARAMS)]
    if len(usable) < 3:
        text = (
            f"study {panel.study_name}: not run yet"
            if study is None
            else f"study {panel.study_name}: {len(usable)} complete trials (need 3)"
        )
        ax.text(
            0.5,
            0.5,
            f"{text}\n\n{panel.command}",
            ha="center",
            va="center",
            fontsize=8,
            wrap=True,
            transform=ax.transAxes,
        )
        ax.set_xticks([])
        ax.set_yticks([])
        return len(usable)
    from matplotlib.ticker import FormatStrFormatter

    kind = "exact return" if panel.tabular else "return"
    before = set(fig.axes)
    with warnings.catch_warnings(), _drawing_into(fig, ax):
        warnings.simplefilter("ignore")
        optuna.logging.set_verbosity(optuna.logging.ERROR)
        plot_contour(
            study, params=list(PARAMS), target_name=f"mean final {kind} ({panel.seeds} seeds)"
        )
    for colorbar in set(fig.axes) - before:
        colorbar.yaxis.set_major_formatter(FormatStrFormatter("%.3f"))
    ax.tick_params(axis="both", labelleft=True, labelbottom=True)  # undo label_outer()
    values = [t.value for t in usable]
    spread = f"objective {min(values):.3f} … {max(values):.3f}"
    if max(values) - min(values) < 1e-9:
        spread = f"every trial's objective is {values[0]:.3f}"
    ax.set_title(f"{panel.title}\n{len(usable)} trials, {spread}", fontsize=10)
    ax.set_xlabel(AXIS_LABELS[PARAMS[0]])
    ax.set_ylabel(AXIS_LABELS[PARAMS[1]])
    x, y = (usable[-1].distributions[p] for p in PARAMS)
    pad_x, pad_y = 0.02 * (x.high - x.low), 0.02 * (y.high - y.low)
    ax.set_xlim(x.low - pad_x, x.high + pad_x)
    ax.set_ylim(y.low - pad_y, y.high + pad_y)
    return len(usable)


def draw(panels: Sequence[Panel], path: Path) -> Path:
    """One PNG with a contour plot per panel, side by side."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with plt.style.context("ggplot"):
        fig, axes = plt.subplots(1, len(panels), figsize=(6.6 * len(panels), 5.2), squeeze=False)
        for ax, panel in zip(axes[0], panels, strict=True):
            _draw_panel(fig, ax, panel)
        fig.tight_layout()
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=130)
        plt.close(fig)
    return path


def file_name(study_name: str) -> str:
    return study_name.replace("/", "__") + ".png"


def draw_for_sweep(compose: Compose, overrides: Sequence[str], folder: str | Path) -> Path:
    """The contour PNG of the sweep the overrides describe, in ``folder``."""
    panels, own = panels_for(compose, overrides)
    return draw(panels, Path(folder) / file_name(panels[own].study_name))


def _log_to_parent(panel: Panel, png: Path) -> str | None:
    """Log ``png`` to the study's MLflow parent run in the current store; its run id."""
    import optuna

    from adapt.run.tracking import log_run_artifact, tracking_uri

    try:
        study = optuna.load_study(study_name=panel.study_name, storage=panel.storage)
    except KeyError:
        return None
    run_id = study.user_attrs.get(parent_attr(tracking_uri()))
    if run_id:
        log_run_artifact(run_id, png)
    return run_id


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m adapt.sweeps.contour", description=__doc__.splitlines()[0]
    )
    parser.add_argument(
        "overrides", nargs="*", help="the sweep's overrides, e.g. experiment=fig4_15 n=5"
    )
    parser.add_argument("--out", type=Path, default=None, help="folder (default: <home>/contours)")
    args = parser.parse_args(argv)
    try:
        check_group_choices(args.overrides)
        if not any(_key(o) == "experiment" for o in args.overrides):
            raise ConfigError("experiment=<preset> is required, e.g. experiment=fig4_15")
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
    run_id = _log_to_parent(panels[own], png)
    print(png if run_id is None else f"{png} (logged to MLflow run {run_id})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
