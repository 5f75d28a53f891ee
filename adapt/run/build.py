"""A run built from its config: seeds, env, feature map, optimizer, agent and evaluator.

:func:`build` is the one place a config becomes objects (tests, benchmarks, the goldens and the
pipelines use it too); :meth:`Run.learn` trains with a :class:`~adapt.core.evaluation.RunMonitor`
whose ``log`` is any callable ``(key, value, step)``. Tracking is not part of it:
:func:`execute` gives the monitor an MLflow run's ``log_metric`` and writes the run's artifacts.
"""

from __future__ import annotations

import inspect
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

import adapt.core.envs  # noqa: F401  (registers the adapt/ envs)
from adapt.core.algorithms.base import Agent
from adapt.core.checks import parameters_of
from adapt.core.evaluation import EPISODES_ARTIFACT, Evaluator, RunMonitor, write_episodes
from adapt.run.config import constructor_class, validate_spaces
from adapt.run.tracking import TrackedRun, flatten, write_learning_curve

Log = Callable[[str, float, int], None]


@dataclass
class Run:
    """What :func:`build` makes of a config, before any training."""

    cfg: DictConfig
    env: gym.Env
    agent: Agent
    evaluator: Evaluator
    stop_when: Callable[[list[float], list[bool] | None], bool] | None

    def monitor(self, log: Log, description: str = "") -> RunMonitor:
        """A monitor of this run's agent that evaluates at its checkpoints and logs to ``log``."""
        return RunMonitor(
            self.evaluator,
            log,
            per_epoch=getattr(self.agent, "per_epoch", False),
            every_epochs=self.cfg.eval.every_epochs,
            progress=self.cfg.progress,
            description=description,
            stop_when=self.stop_when,
        ).watch(self.agent)

    def learn(self, monitor: RunMonitor) -> RunMonitor:
        """Evaluate the initial policy (every curve's first point), then train for
        ``total_timesteps`` with ``monitor`` as the callback; the monitor holds what was seen."""
        if self.evaluator.optimal_return is not None:
            monitor.log("eval/optimal_return", self.evaluator.optimal_return, 0)
        monitor.on_checkpoint(0)
        checkpoints = len(monitor.history)
        total = int(self.cfg.total_timesteps)
        if _takes(self.agent.learn, "callback"):
            self.agent.learn(total, callback=monitor)
        else:  # a user's agent with SB3's bare learn(total_timesteps)
            self.agent.learn(total)
        if len(monitor.history) == checkpoints:  # an agent that reported no checkpoint
            monitor.on_checkpoint(int(getattr(self.agent, "num_timesteps", total)), final=True)
        return monitor


def _takes(function: Callable, name: str) -> bool:
    """Whether ``function`` takes keyword ``name`` (or any keyword)."""
    parameters = inspect.signature(function).parameters.values()
    return any(p.name == name or p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters)


def build_arguments(node: DictConfig, offered: dict[str, object]) -> dict[str, object]:
    """Of what the build ``offered`` a constructor (``env``, ``features``, ...), those that the
    class of ``node`` takes; all of them where it takes any keyword or is not a class."""
    klass = constructor_class(node)
    if klass is None:
        return offered
    names, open_ = parameters_of(klass)
    return offered if open_ else {k: v for k, v in offered.items() if k in names}


def build(cfg: DictConfig) -> Run:
    """The (validated) run ``cfg`` as objects. The order is part of the results: the global
    seeds first, then the env, the evaluation env, the features, the optimizer and the agent."""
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
    offered = {"env": env, "features": features, "optimizer": optimizer, "seed": cfg.seed}
    agent = instantiate(cfg.algorithm, **build_arguments(cfg.algorithm, offered))
    evaluator = make_evaluator(cfg, eval_env)
    stop_when = instantiate(cfg.eval.stop_when) if cfg.eval.get("stop_when") else None
    return Run(cfg, env, agent, evaluator, stop_when)


def make_evaluator(cfg: DictConfig, env: gym.Env | None = None) -> Evaluator:
    """The run's evaluator on its own env (``env``, else a new one): ``eval.episodes`` greedy
    episodes seeded ``eval.seed + seed·episodes + i``; its ``optimal_return`` is the env's."""
    return Evaluator(
        env if env is not None else instantiate(cfg.env),
        cfg.eval.episodes,
        cfg.eval.max_steps,
        seed=cfg.eval.seed + cfg.seed * cfg.eval.episodes,
    )


def evaluation_kind(evaluator: Evaluator) -> str:
    """``exact``: the env exposes its table ``P`` (``eval/exact_return`` on the true model, and
    ``eval/optimal_return``); ``sampled``: greedy episodes only (``eval/return``)."""
    return "exact" if evaluator.model is not None else "sampled"


def execute(
    cfg: DictConfig,
    run_name: str,
    run_tags: dict[str, str],
    parent_run_id: str | None = None,
) -> tuple[dict[str, float], list[dict[str, float]], str]:
    """Train and track the (validated) run ``cfg`` as MLflow run ``run_name`` with ``run_tags``
    [a child of ``parent_run_id``]; returns the final evaluation metrics, the evaluation history
    (one row per checkpoint, with its ``step``) and the MLflow run id."""
    run = build(cfg)
    params = flatten(OmegaConf.to_container(cfg, resolve=True))
    with TrackedRun(
        cfg.experiment_name, run_name, tags=run_tags, params=params, parent_run_id=parent_run_id
    ) as tracked:
        monitor = run.monitor(tracked.log_metric, description=run_name)
        try:
            run.learn(monitor)
        finally:
            monitor.close()
            _log_artifacts(tracked, cfg, run, monitor, run_name)
        last = monitor.history[-1] if monitor.history else {}
        final = {k: v for k, v in last.items() if k.startswith("eval/")}
        tracked.set_tags({"run_id": tracked.run_id, "evaluation": evaluation_kind(run.evaluator)})
    return final, monitor.history, tracked.run_id


def _log_artifacts(
    tracked: TrackedRun, cfg: DictConfig, run: Run, monitor: RunMonitor, run_name: str
) -> None:
    """The run's resolved config, its training episodes (bsuite's scoring) and its curve."""
    with tempfile.TemporaryDirectory() as folder:
        config_path = Path(folder) / "config.yaml"
        config_path.write_text(OmegaConf.to_yaml(cfg, resolve=True))
        tracked.log_artifact(config_path)
        if monitor.episode_returns:
            episodes_path = Path(folder) / EPISODES_ARTIFACT
            write_episodes(monitor.episode_returns, episodes_path, monitor.bad_episodes())
            tracked.log_artifact(episodes_path)
        if monitor.history:
            x_label = "epoch" if run.agent.per_epoch else "env steps"
            for path in write_learning_curve(
                monitor.history, Path(folder), run_name, x_label, run.evaluator.optimal_return
            ):
                tracked.log_artifact(path)
