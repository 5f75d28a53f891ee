"""stable-baselines3 PPO / A2C at the library's default hyperparameters (thesis Appendix A)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch
from hydra.utils import get_class
from omegaconf import DictConfig, ListConfig, OmegaConf
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.monitor import Monitor

from adapt.core.algorithms.base import Agent, TrainingCallback
from adapt.core.checks import Annotated, integer


class _Hooks(BaseCallback):
    """Forwards SB3's per-step callback to our :class:`TrainingCallback`.

    ``on_checkpoint(k·eval_every)`` whenever ``num_timesteps`` crosses a multiple of
    ``eval_every`` below ``total``; the returns of the training episodes finished since the last
    checkpoint (Monitor's ``info["episode"]["r"]``) are passed to ``on_episodes`` just before,
    and their bad-episode flags (``info["bad_episode"]``), where the env reports every one, to
    ``on_bad_episodes`` before that.
    """

    def __init__(self, hooks: TrainingCallback, eval_every: int, total: int) -> None:
        super().__init__(verbose=0)
        self.hooks = hooks
        self.eval_every = eval_every
        self.total = total
        self.returns: list[float] = []
        self.bad: list[bool | None] = []
        self.next_checkpoint = eval_every

    def _on_training_start(self) -> None:
        self.next_checkpoint = (self.num_timesteps // self.eval_every + 1) * self.eval_every

    def flush_returns(self) -> None:
        if self.bad and all(flag is not None for flag in self.bad):
            self.hooks.on_bad_episodes([bool(flag) for flag in self.bad])
        self.hooks.on_episodes(min(self.num_timesteps, self.total), self.returns)
        self.returns, self.bad = [], []

    def _on_step(self) -> bool:
        for info in self.locals.get("infos", ()):
            if "episode" in info:
                self.returns.append(float(info["episode"]["r"]))
                self.bad.append(info.get("bad_episode"))
        if self.next_checkpoint <= self.num_timesteps and self.next_checkpoint < self.total:
            self.flush_returns()
            while self.next_checkpoint <= self.num_timesteps and self.next_checkpoint < self.total:
                self.hooks.on_checkpoint(self.next_checkpoint)
                self.next_checkpoint += self.eval_every
            self.hooks.on_progress(min(self.num_timesteps, self.total), self.total)
        return not self.hooks.should_stop()


class StableBaselinesAgent(Agent):
    """An SB3 on-policy algorithm (``stable_baselines3.PPO`` or ``stable_baselines3.A2C``).

    The model is built with ``seed=seed, device="cpu", verbose=0`` and ``**hyperparameters``
    (none: the library defaults, as in the thesis). The training env is wrapped in ``Monitor``
    so that finished episodes report their returns; ``Discrete`` observations are one-hot
    encoded by SB3. SB3 finishes its last rollout, so the model may see up to ``n_steps − 1``
    env steps beyond ``total_timesteps``; checkpoints are reported at the multiples of
    ``eval_every`` below ``total_timesteps`` and once more, ``final``, at ``total_timesteps``.

    Args:
        algorithm_class: the class, or its import path such as ``"stable_baselines3.PPO"``.
        env: the training env (a ``gymnasium.Env`` with a ``Discrete`` action space).
        features: ignored (SB3 builds its own network).
        optimizer: ignored (SB3 builds its own Adam/RMSprop optimizer).
        seed: SB3's seed (torch, numpy, python and the env).
        eval_every: env steps between ``callback.on_checkpoint`` calls.
        policy: SB3 policy name.
    """

    def __init__(
        self,
        algorithm_class: str | type[BaseAlgorithm],
        env: gym.Env,
        features: Any = None,
        optimizer: Any = None,
        seed: int = 0,
        eval_every: Annotated[int, integer(1)] = 1000,
        policy: str = "MlpPolicy",
        **hyperparameters: Any,
    ) -> None:
        if not isinstance(env.action_space, gym.spaces.Discrete):
            raise ValueError(f"{algorithm_class} agent needs a Discrete action space")
        if eval_every < 1:
            raise ValueError(f"eval_every must be >= 1, got {eval_every}")
        if isinstance(algorithm_class, str):
            algorithm_class = get_class(algorithm_class)
        hyperparameters = {  # nested Hydra configs (e.g. policy_kwargs) as plain containers
            key: OmegaConf.to_container(value, resolve=True)
            if isinstance(value, DictConfig | ListConfig)
            else value
            for key, value in hyperparameters.items()
        }
        self.eval_every = eval_every
        self.model: BaseAlgorithm = algorithm_class(
            policy, Monitor(env), seed=seed, device="cpu", verbose=0, **hyperparameters
        )
        # SB3's default logger makes an empty /tmp/SB3-<time> folder per learn(); we log to MLflow
        self.model.set_logger(Logger(folder=None, output_formats=[]))

    @property
    def num_timesteps(self) -> int:
        return self.model.num_timesteps

    def learn(
        self, total_timesteps: int, callback: TrainingCallback | None = None
    ) -> StableBaselinesAgent:
        hooks = callback or TrainingCallback()
        forward = _Hooks(hooks, self.eval_every, total_timesteps)
        self.model.learn(total_timesteps, callback=forward)
        forward.flush_returns()
        hooks.on_checkpoint(total_timesteps, final=True)
        hooks.on_progress(total_timesteps, total_timesteps)
        return self

    def action_probabilities(self, obs: np.ndarray) -> np.ndarray:
        policy = self.model.policy
        obs_tensor, _ = policy.obs_to_tensor(np.asarray(obs))
        with torch.no_grad():
            probs = policy.get_distribution(obs_tensor).distribution.probs
        return probs.cpu().numpy()

    def predict(self, *args: Any, **kwargs: Any) -> tuple[np.ndarray, Any]:
        """SB3's own ``predict`` (its sampling and its RNG), with :meth:`Agent.predict`'s
        arguments: ``observation, state, episode_start, deterministic``."""
        return self.model.predict(*args, **kwargs)
