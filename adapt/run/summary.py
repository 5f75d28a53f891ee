"""The lines a single run ends with (as SB3's and CleanRL's runs end): what ran, its final greedy
return against the optimum with a plain verdict, where MLflow keeps it and the one command that
opens it in the MLflow UI::

    run      adapt-consistent/deepsea-n10/seed0
    result   eval/exact_return 0.00 of optimum 0.99 — not solved in 10,000 episodes (...)
    tracked  MLflow run 0c5f…, store sqlite:////home/me/adapt/mlflow.db
    UI       mlflow ui --backend-store-uri sqlite:////home/me/adapt/mlflow.db  # then open ...

"Near-optimal" is the evaluation's criterion (:func:`adapt.core.evaluation.near_optimal_threshold`:
within 10% of |optimum|), the one the claims report uses.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from adapt.core.evaluation import near_optimal_threshold
from adapt.run.tracking import redact, run_page, tracking_uri, ui_command

OPTIMUM = "eval/optimal_return"


def episode_steps(cfg: DictConfig) -> int | None:
    """The length of every episode of the run's env, where they all last the same (Deep Sea's
    ``episode_steps``); None where episodes end when they end."""
    env = instantiate(cfg.env)
    try:
        steps = getattr(env.unwrapped, "episode_steps", None)
    finally:
        env.close()
    return int(steps) if steps else None


def budget(cfg: DictConfig, history: Sequence[Mapping[str, float]]) -> str:
    """What the run trained for, up to its last evaluation (a run stopped early counts what it
    ran): epochs (exploitation-only), episodes (an env of fixed-length episodes) or env steps."""
    done = int(history[-1]["step"]) if history else int(cfg.total_timesteps)
    if OmegaConf.select(cfg, "algorithm.offline", default=False):
        return f"{done:,} epochs on {int(cfg.total_timesteps):,} env steps of data"
    steps = episode_steps(cfg)
    return f"{done // steps:,} episodes" if steps else f"{done:,} env steps"


def verdict(final: Mapping[str, float], optimum: float | None, trained: str) -> str:
    """``eval/exact_return 0.00 of optimum 0.99 — not solved in 10,000 episodes (...)``: the exact
    return where the env has one (tabular), else the sampled one."""
    metric = "eval/exact_return" if "eval/exact_return" in final else "eval/return"
    value = final.get(metric)
    if value is None:
        return f"no evaluation after {trained}"
    if optimum is None:
        return f"{metric} {value:.2f} after {trained} (no optimum known for this env)"
    threshold = near_optimal_threshold(optimum)
    if value >= threshold:
        return f"{metric} {value:.2f} of optimum {optimum:.2f} — near-optimal in {trained}"
    return (
        f"{metric} {value:.2f} of optimum {optimum:.2f} — not solved in {trained} "
        f"(near-optimal: >= {threshold:.2f})"
    )


def summary(
    cfg: DictConfig,
    run_name: str,
    final: Mapping[str, float],
    history: Sequence[Mapping[str, float]],
    run_id: str,
) -> str:
    """The run's closing lines (module doc), from its config, name, final evaluation, history
    and MLflow run (its optimum is the ``eval/optimal_return`` it logged)."""
    page, metrics = run_page(run_id)
    rows = [
        ("run", run_name),
        ("result", verdict(final, metrics.get(OPTIMUM), budget(cfg, history))),
        ("tracked", f"MLflow run {run_id}, store {redact(tracking_uri())}"),
        ("UI", ui_command(page)),
    ]
    return "\n".join(f"{label:<8} {text}" for label, text in rows)
