"""The run path: build one run's env, features, optimizer and agent from its config, train,
evaluate and track it. Everything here decides results and is in the pipeline's code
fingerprint (``pipelines/run.py``); naming, the trial loop and the CLI are in
:mod:`adapt.train`, which calls :func:`execute`."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import torch
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

import adapt.envs  # noqa: F401  (registers the adapt/ envs)
from adapt.config import validate_spaces
from adapt.evaluation import EPISODES_ARTIFACT, Evaluator, RunMonitor, write_episodes
from adapt.tracking import TrackedRun, flatten, write_learning_curve


def execute(
    cfg: DictConfig,
    run_name: str,
    run_tags: dict[str, str],
    parent_run_id: str | None = None,
) -> tuple[dict[str, float], list[dict[str, float]], str]:
    """Train and track the (validated) run ``cfg`` as MLflow run ``run_name`` with ``run_tags``
    [a child of ``parent_run_id``]; returns the final evaluation metrics, the evaluation history
    (one row per checkpoint, with its ``step``) and the MLflow run id."""
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    np.random.seed(cfg.seed)
    env = instantiate(cfg.env)
    validate_spaces(cfg, env)
    eval_env = instantiate(cfg.env)
    features = instantiate(
        cfg.features, observation_space=env.observation_space, action_space=env.action_space
    )
    optimizer = instantiate(cfg.optimizer)
    agent = instantiate(
        cfg.algorithm, env=env, features=features, optimizer=optimizer, seed=cfg.seed
    )
    evaluator = Evaluator(
        eval_env,
        cfg.eval.episodes,
        cfg.eval.max_steps,
        seed=cfg.eval.seed + cfg.seed * cfg.eval.episodes,
    )
    params = flatten(OmegaConf.to_container(cfg, resolve=True))
    with TrackedRun(
        cfg.experiment_name, run_name, tags=run_tags, params=params, parent_run_id=parent_run_id
    ) as tracked:
        monitor = RunMonitor(
            evaluator,
            tracked.log_metric,
            per_epoch=agent.per_epoch,
            every_epochs=cfg.eval.every_epochs,
            progress=cfg.progress,
            description=run_name,
            stop_when=instantiate(cfg.eval.stop_when) if cfg.eval.get("stop_when") else None,
        ).watch(agent)
        if evaluator.optimal_return is not None:
            tracked.log_metric("eval/optimal_return", evaluator.optimal_return, 0)
        try:
            monitor.on_checkpoint(0)  # the initial policy, the first point of every curve
            agent.learn(cfg.total_timesteps, callback=monitor)
        finally:
            monitor.close()
            with tempfile.TemporaryDirectory() as folder:
                config_path = Path(folder) / "config.yaml"
                config_path.write_text(OmegaConf.to_yaml(cfg, resolve=True))
                tracked.log_artifact(config_path)
                if monitor.episode_returns:  # every training episode (bsuite's scoring)
                    episodes_path = Path(folder) / EPISODES_ARTIFACT
                    write_episodes(monitor.episode_returns, episodes_path)
                    tracked.log_artifact(episodes_path)
                if monitor.history:
                    x_label = "epoch" if agent.per_epoch else "env steps"
                    for path in write_learning_curve(
                        monitor.history, Path(folder), run_name, x_label, evaluator.optimal_return
                    ):
                        tracked.log_artifact(path)
        last = monitor.history[-1] if monitor.history else {}
        final = {k: v for k, v in last.items() if k.startswith("eval/")}
        tracked.set_tags({"run_id": tracked.run_id})
    return final, monitor.history, tracked.run_id


