"""Transitions and the on-policy rollout collector shared by every model-based agent."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields

import gymnasium as gym
import numpy as np


@dataclass(frozen=True)
class Transitions:
    """Transitions as parallel arrays; ``episode_start`` flags the first step of an episode."""

    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_obs: np.ndarray
    terminated: np.ndarray
    episode_start: np.ndarray

    def __len__(self) -> int:
        return len(self.actions)

    @property
    def start_obs(self) -> np.ndarray:
        return self.obs[self.episode_start]

    def concat(self, other: Transitions) -> Transitions:
        return Transitions(
            *(np.concatenate([getattr(self, f.name), getattr(other, f.name)]) for f in fields(self))
        )

    def tail(self, size: int | None) -> Transitions:
        """The most recent ``size`` transitions (all of them for ``None``)."""
        if size is None or len(self) <= size:
            return self
        return Transitions(*(getattr(self, f.name)[-size:] for f in fields(self)))


class TransitionBuffer:
    """The most recent ``capacity`` transitions (all of them for ``None``)."""

    def __init__(self, capacity: int | None = None) -> None:
        self.capacity = capacity
        self._data: Transitions | None = None

    def add(self, batch: Transitions) -> None:
        data = batch if self._data is None else self._data.concat(batch)
        self._data = data.tail(self.capacity)

    def transitions(self) -> Transitions:
        if self._data is None:
            raise ValueError("no transitions collected yet")
        return self._data

    def __len__(self) -> int:
        return 0 if self._data is None else len(self._data)


ActionProbabilities = Callable[[np.ndarray], np.ndarray]


class RolloutCollector:
    """Steps one env with a stochastic policy; episodes carry over from one batch to the next.

    Actions are drawn from the collector's own ``numpy`` generator so that a seed fixes the
    whole data stream. Truncated episodes (time limits) are reset but are not terminal.
    """

    def __init__(self, env: gym.Env, seed: int) -> None:
        self.env = env
        self.rng = np.random.default_rng(seed)
        self._obs, _ = env.reset(seed=seed)
        self._start = True
        self._episode_return = 0.0
        self.episode_returns: list[float] = []

    def collect(self, n_steps: int, action_probabilities: ActionProbabilities) -> Transitions:
        obs_list, next_list, actions, rewards, terminated, starts = [], [], [], [], [], []
        uniforms = self.rng.random(n_steps)
        for u in uniforms:
            probs = action_probabilities(np.asarray(self._obs)[None])[0]
            action = int(min(np.searchsorted(np.cumsum(probs), u * probs.sum()), len(probs) - 1))
            next_obs, reward, term, trunc, _ = self.env.step(action)
            obs_list.append(self._obs)
            next_list.append(next_obs)
            actions.append(action)
            rewards.append(reward)
            terminated.append(term)
            starts.append(self._start)
            self._episode_return += float(reward)
            if term or trunc:
                self.episode_returns.append(self._episode_return)
                self._episode_return = 0.0
                self._obs, _ = self.env.reset()
                self._start = True
            else:
                self._obs = next_obs
                self._start = False
        return Transitions(
            obs=np.asarray(obs_list),
            actions=np.asarray(actions, dtype=np.int64),
            rewards=np.asarray(rewards, dtype=np.float64),
            next_obs=np.asarray(next_list),
            terminated=np.asarray(terminated, dtype=bool),
            episode_start=np.asarray(starts, dtype=bool),
        )

    def pop_episode_returns(self) -> list[float]:
        returns, self.episode_returns = self.episode_returns, []
        return returns


@dataclass(frozen=True)
class OutcomeTable:
    """An env's toy_text table ``P[s][a] = [(p, s', r, terminated), …]`` as padded arrays.

    Row ``s * |A| + a`` lists the outcomes of (s, a): cumulative probabilities (padded with
    1.0), next states, rewards and termination flags.
    """

    n_states: int
    n_actions: int
    cumulative: np.ndarray
    next_state: np.ndarray
    reward: np.ndarray
    terminated: np.ndarray
    initial_cumulative: np.ndarray

    @classmethod
    def from_env(cls, env: gym.Env) -> OutcomeTable | None:
        """The table of ``env`` (``None`` when it has no ``P``: use :class:`RolloutCollector`)."""
        base = env.unwrapped
        table, initial = getattr(base, "P", None), getattr(base, "initial_state_distrib", None)
        if table is None or initial is None:
            return None
        n_states, n_actions = int(base.observation_space.n), int(base.action_space.n)
        width = max(len(table[s][a]) for s in range(n_states) for a in range(n_actions))
        shape = (n_states * n_actions, width)
        probs, next_state = np.zeros(shape), np.zeros(shape, dtype=np.int64)
        reward, terminated = np.zeros(shape), np.zeros(shape, dtype=bool)
        for s in range(n_states):
            for a in range(n_actions):
                row = s * n_actions + a
                for k, (p, s_next, r, done) in enumerate(table[s][a]):
                    probs[row, k], next_state[row, k] = p, s_next
                    reward[row, k], terminated[row, k] = r, done
        counts = np.array([[len(table[s][a]) for a in range(n_actions)] for s in range(n_states)])
        cumulative = np.cumsum(probs / probs.sum(axis=1, keepdims=True), axis=1)
        last = counts.reshape(-1) - 1
        cumulative[np.arange(len(last)), last] = 1.0  # rounding never falls off the end
        cumulative[np.arange(width)[None, :] > last[:, None]] = np.inf  # padding: never drawn
        return cls(
            n_states,
            n_actions,
            cumulative,
            next_state,
            reward,
            terminated,
            _cumulative(np.asarray(initial, dtype=np.float64)),
        )


def _cumulative(probs: np.ndarray) -> np.ndarray:
    cumulative = np.cumsum(probs / probs.sum())
    cumulative[-1] = 1.0
    return cumulative


def _draw(cumulative: np.ndarray, uniforms: np.ndarray) -> np.ndarray:
    """Inverse-CDF draws: per row, the first index whose cumulative probability exceeds u."""
    index = (uniforms[:, None] >= cumulative).sum(axis=1)
    return np.minimum(index, cumulative.shape[1] - 1)


class TabularVectorCollector:
    """``n_envs`` episodes stepped together over the env's own transition table (issue #5).

    The same process as stepping the env (``tests/test_data.py`` checks it statistically),
    with the env's time limit applied as truncation; the policy is a table, sampled for all
    episodes at once, and fixed during a batch. Episodes carry over from batch to batch.
    """

    def __init__(self, env: gym.Env, seed: int, n_envs: int) -> None:
        table = OutcomeTable.from_env(env)
        if table is None:
            raise TypeError("TabularVectorCollector needs an env with a transition table P")
        self.table = table
        self.n_envs = n_envs
        self.rng = np.random.default_rng(seed)
        self.time_limit = env.spec.max_episode_steps if env.spec is not None else None
        self._states = self._initial(n_envs)
        self._steps = np.zeros(n_envs, dtype=np.int64)
        self._start = np.ones(n_envs, dtype=bool)
        self._returns = np.zeros(n_envs)
        self.episode_returns: list[float] = []

    def _initial(self, size: int) -> np.ndarray:
        cumulative = np.broadcast_to(self.table.initial_cumulative, (size, self.table.n_states))
        return _draw(cumulative, self.rng.random(size))

    def collect(self, n_steps: int, action_probabilities: ActionProbabilities) -> Transitions:
        table, n_actions = self.table, self.table.n_actions
        probs = action_probabilities(np.arange(table.n_states))
        policy = np.cumsum(probs / probs.sum(axis=1, keepdims=True), axis=1)
        policy[:, -1] = 1.0
        parts: list[tuple[np.ndarray, ...]] = []
        remaining = n_steps
        while remaining > 0:
            k = min(self.n_envs, remaining)
            remaining -= k
            states = self._states[:k].copy()
            actions = _draw(policy[states], self.rng.random(k))
            rows = states * n_actions + actions
            outcome = _draw(table.cumulative[rows], self.rng.random(k))
            next_states = table.next_state[rows, outcome]
            rewards = table.reward[rows, outcome]
            terminated = table.terminated[rows, outcome]
            parts.append(
                (states, actions, rewards, next_states, terminated, self._start[:k].copy())
            )
            self._steps[:k] += 1
            self._returns[:k] += rewards
            done = terminated.copy()
            if self.time_limit is not None:
                done |= self._steps[:k] >= self.time_limit
            self.episode_returns.extend(self._returns[:k][done].tolist())
            self._states[:k] = next_states
            self._start[:k] = done
            if done.any():
                ended = np.flatnonzero(done)
                self._states[ended] = self._initial(len(ended))
                self._steps[ended] = 0
                self._returns[ended] = 0.0
        columns = [np.concatenate(column) for column in zip(*parts, strict=True)]
        return Transitions(*columns)

    def pop_episode_returns(self) -> list[float]:
        returns, self.episode_returns = self.episode_returns, []
        return returns


def make_collector(
    env: gym.Env, seed: int, n_envs: int
) -> RolloutCollector | TabularVectorCollector:
    """The batched collector where the env has a table and ``n_envs`` > 1, else the plain one."""
    if n_envs > 1 and OutcomeTable.from_env(env) is not None:
        return TabularVectorCollector(env, seed, n_envs)
    return RolloutCollector(env, seed)
