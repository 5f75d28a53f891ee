"""The evaluation protocol shared by every agent (issue #2 §3).

The greedy policy runs ``episodes`` episodes, each capped at ``max_steps``, on a separate
evaluation env (``eval/return``); on tabular envs its expected return over the same horizon
is also computed exactly on the true model (``eval/exact_return``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm.auto import tqdm

from adapt.core.algorithms.base import Agent, TrainingCallback
from adapt.core.tabular import TabularModel, optimal_return, policy_return

#: a return within this share of |optimum| of the optimum is near-optimal (the report's criterion)
NEAR_OPTIMAL = 0.10


def near_optimal_threshold(optimum: float) -> float:
    """Returns at or above this are "near-optimal": within 10% of |optimum| of the optimum."""
    return optimum - NEAR_OPTIMAL * abs(optimum)


def evaluation_horizon(env: gym.Env, max_steps: int) -> int:
    """Steps an evaluation episode may last: the env's own time limit, capped at ``max_steps``."""
    limit = env.spec.max_episode_steps if env.spec is not None else None
    return min(limit, max_steps) if limit else max_steps


class Evaluator:
    """Greedy-policy evaluation on its own env (seeded independently of training)."""

    def __init__(self, env: gym.Env, episodes: int, max_steps: int, seed: int) -> None:
        self.env = env
        self.episodes = episodes
        self.horizon = evaluation_horizon(env, max_steps)
        self.seed = seed
        try:
            self.model: TabularModel | None = TabularModel.from_env(env)
        except TypeError:
            self.model = None
        self.optimal_return = (
            None if self.model is None else optimal_return(self.model, self.horizon)
        )
        if self.optimal_return is None and hasattr(env.unwrapped, "optimal_return"):
            self.optimal_return = float(env.unwrapped.optimal_return(self.horizon))
        self._known: dict[bytes, dict[str, float]] = {}

    def __call__(self, agent: Agent, sampled: bool = True) -> dict[str, float]:
        if self.model is None:
            return {"eval/return": self.sampled_return(agent)} if sampled else {}
        greedy, _ = agent.predict(np.arange(self.model.n_states), deterministic=True)
        greedy = np.asarray(greedy, dtype=np.int64)
        # both metrics are functions of the greedy table alone (the episodes' seeds are fixed),
        # so a table evaluated before is not evaluated again (exploitation-only runs evaluate
        # every epoch, mostly the same greedy policy)
        known = self._known.setdefault(greedy.tobytes(), {})
        metrics = {}
        if sampled:
            if "eval/return" not in known:
                known["eval/return"] = self._episodes(lambda obs: int(greedy[int(obs)]))
            metrics["eval/return"] = known["eval/return"]
        if "eval/exact_return" not in known:
            table = np.eye(self.model.n_actions)[greedy]
            known["eval/exact_return"] = policy_return(self.model, self.horizon, table)
        metrics["eval/exact_return"] = known["eval/exact_return"]
        return metrics

    def sampled_return(self, agent: Agent) -> float:
        """Mean return of the greedy ``agent`` over the evaluation episodes."""
        return self._episodes(
            lambda obs: int(agent.predict(np.asarray(obs)[None], deterministic=True)[0][0])
        )

    def _episodes(self, act: Callable[[object], int]) -> float:
        returns = []
        for episode in range(self.episodes):
            obs, _ = self.env.reset(seed=self.seed + episode)
            total, done, steps = 0.0, False, 0
            while not done and steps < self.horizon:
                obs, reward, terminated, truncated, _ = self.env.step(act(obs))
                total += float(reward)
                steps += 1
                done = terminated or truncated
            returns.append(total)
        return float(np.mean(returns))


#: the artifact of every run that lists its training episodes' returns, in order
EPISODES_ARTIFACT = "episodes.csv"


def write_episodes(returns: list[float], path: Path, bad: list[bool] | None = None) -> Path:
    """``episode,return`` rows (episode 1, 2, ...) of the training episodes, in order, with a
    column ``bad`` (0/1, bsuite's bad episodes) where their flags are given."""
    if bad is None:
        rows = "".join(f"{i},{r!r}\n" for i, r in enumerate(returns, start=1))
        path.write_text("episode,return\n" + rows)
        return path
    if len(bad) != len(returns):
        raise ValueError(f"{len(bad)} bad-episode flags for {len(returns)} episodes")
    rows = "".join(
        f"{i},{r!r},{int(b)}\n" for i, (r, b) in enumerate(zip(returns, bad, strict=True), 1)
    )
    path.write_text("episode,return,bad\n" + rows)
    return path


class RunMonitor(TrainingCallback):
    """Evaluates at checkpoints, records every metric and shows a progress bar.

    ``log`` receives ``(key, value, step)``; exploitation-only runs evaluate the sampled
    return every ``every_epochs`` epochs and the exact return every epoch. Every training
    episode's return is kept (``episode_returns``), and its bad-episode flag where the agent
    reports it (``episode_bad``, :meth:`bad_episodes`); ``stop_when(returns, bad)`` ends
    training early (``bad``: :meth:`bad_episodes`).
    """

    def __init__(
        self,
        evaluator: Evaluator,
        log,
        per_epoch: bool,
        every_epochs: int = 10,
        progress: bool = True,
        description: str = "",
        stop_when: Callable[[list[float], list[bool] | None], bool] | None = None,
    ) -> None:
        self.stop_when = stop_when
        self._stop = False
        self.evaluator = evaluator
        self.log = log
        self.per_epoch = per_epoch
        self.every_epochs = every_epochs
        self.epoch = 0
        self.started = time.perf_counter()
        self.env_steps = 0
        self.train_return: float | None = None
        self.episode_returns: list[float] = []  # every training episode's, in order
        self.episode_bad: list[bool] = []  # their bad-episode flags, where reported
        self.history: list[dict[str, float]] = []
        self.bar = tqdm(
            desc=description,
            disable=not progress,
            unit="epoch" if per_epoch else "step",
            dynamic_ncols=True,
        )

    def on_objective(self, value: float) -> None:
        self.log("train/objective", value, self.epoch)
        self.epoch += 1

    def on_bad_episodes(self, bad: list[bool]) -> None:
        self.episode_bad.extend(bool(b) for b in bad)

    def on_episodes(self, step: int, returns: list[float]) -> None:
        self.episode_returns.extend(float(r) for r in returns)
        if returns:
            self.train_return = float(np.mean(returns))
            self.log("train/episode_return", self.train_return, step)
            if self.stop_when is not None and not self._stop:  # asked once per batch of episodes
                self._stop = bool(self.stop_when(self.episode_returns, self.bad_episodes()))

    def bad_episodes(self) -> list[bool] | None:
        """Every training episode's bad-episode flag (``on_bad_episodes``), in order; ``None``
        unless the agent reported the flag of every episode so far."""
        return self.episode_bad if len(self.episode_bad) == len(self.episode_returns) else None

    def on_checkpoint(self, step: int, final: bool = False) -> None:
        sampled = not self.per_epoch or final or step % self.every_epochs == 0
        metrics = self.evaluator(self._agent, sampled=sampled)
        for key, value in metrics.items():
            self.log(key, value, step)
        if self.train_return is not None and not self.per_epoch:
            metrics["train/episode_return"] = self.train_return  # for the curve; logged already
        self.history.append({"step": step, **metrics})
        if not self.per_epoch:
            elapsed = time.perf_counter() - self.started
            self.log("time/steps_per_second", step / max(elapsed, 1e-9), step)

    def should_stop(self) -> bool:
        """Whether ``stop_when(training episode returns so far, their flags)`` held, e.g.
        bsuite's deep_sea criterion met (:class:`adapt.core.envs.deepsea.BsuiteSolved`); never
        without one. It is judged when episodes arrive (:meth:`on_episodes`: once per batch or
        checkpoint), not at each call (SB3 asks every env step); a criterion met stays met."""
        return self._stop

    def on_progress(self, done: int, total: int) -> None:
        self.bar.total = total
        self.bar.n = done
        self.bar.refresh()

    def watch(self, agent: Agent) -> RunMonitor:
        self._agent = agent
        return self

    def close(self) -> None:
        self.bar.close()
