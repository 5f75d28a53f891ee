"""Transitions, and the per-batch on-policy collectors of Algorithms 5/6 (model-based agents)."""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker, TimeLimit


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
        return Transitions.join([self, other])

    @staticmethod
    def join(chunks: Sequence[Transitions]) -> Transitions:
        """The chunks one after another (one chunk: itself)."""
        if len(chunks) == 1:
            return chunks[0]
        return Transitions(
            *(np.concatenate([getattr(c, f.name) for c in chunks]) for f in fields(Transitions))
        )

    def tail(self, size: int | None) -> Transitions:
        """The most recent ``size`` transitions (all of them for ``None``)."""
        if size is None or len(self) <= size:
            return self
        start = len(self) - max(size, 0)
        return Transitions(*(getattr(self, f.name)[start:] for f in fields(self)))


class TransitionBuffer:
    """The most recent ``capacity`` transitions (all of them for ``None``).

    ``trim_excess`` reproduces the thesis code's buffer (``VectorizedAccumulatedData`` of
    "Code/ADAPT/ADAPT Tabular.py"): a ``deque(maxlen=capacity)`` that, after each batch, also
    drops as many of its oldest transitions as the running total of steps exceeds ``capacity``,
    the total then being reset to ``capacity``. Once full it keeps ``capacity − batch size``
    transitions (6,000 of 10,000 at batches of 4,000); a batch larger than what is left makes
    the code pop from an empty deque, which raises here too.
    """

    def __init__(self, capacity: int | None = None, trim_excess: bool = False) -> None:
        self.capacity = capacity
        self.trim_excess = trim_excess and capacity is not None
        self._total = 0
        self._data: Transitions | None = None

    def add(self, batch: Transitions) -> None:
        data = batch if self._data is None else self._data.concat(batch)
        if self.capacity is None:
            self._data = data
            return
        kept = min(len(data), self.capacity)
        if self.trim_excess:
            self._total += len(batch)
            excess = self._total - self.capacity
            if excess > 0:
                kept -= excess
                self._total = self.capacity
            if kept <= 0:
                raise ValueError(
                    f"batch of {len(batch)} with buffer_size={self.capacity}: the thesis code's "
                    "deque would be empty (popleft from an empty deque)"
                )
        self._data = data.tail(kept)

    def transitions(self) -> Transitions:
        if self._data is None:
            raise ValueError("no transitions collected yet")
        return self._data

    def __len__(self) -> int:
        return 0 if self._data is None else len(self._data)


ActionProbabilities = Callable[[np.ndarray], np.ndarray]

#: the wrappers ``gymnasium.make`` adds that leave the dynamics alone (exact types)
TABLE_SAFE_WRAPPERS: tuple[type, ...] = (TimeLimit, OrderEnforcing, PassiveEnvChecker)


def _wrappers(env: gym.Env) -> list[gym.Env]:
    """The wrappers around ``env.unwrapped``, outermost first (``env`` → ``env.env`` → …)."""
    chain = []
    while env is not env.unwrapped:
        chain.append(env)
        env = env.env
    return chain


def _table_unsafe_wrapper(env: gym.Env) -> gym.Env | None:
    """The outermost wrapper that may change the dynamics: one not in TABLE_SAFE_WRAPPERS, or a
    ``TimeLimit`` whose limit its (public) ``spec`` does not tell."""
    return next(
        (
            w
            for w in _wrappers(env)
            if type(w) not in TABLE_SAFE_WRAPPERS or (type(w) is TimeLimit and w.spec is None)
        ),
        None,
    )


def _time_limit(env: gym.Env) -> int | None:
    """The step at which the env's ``TimeLimit`` wrapper(s) truncate (``None``: never); each
    wrapper's ``spec.max_episode_steps`` is its own limit."""
    limits = [w.spec.max_episode_steps for w in _wrappers(env) if isinstance(w, TimeLimit)]
    return min((limit for limit in limits if limit is not None), default=None)


def has_table(env: gym.Env) -> bool:
    """Whether ``env`` exposes its model as toy_text does (``P``, ``initial_state_distrib``)."""
    base = env.unwrapped
    return getattr(base, "P", None) is not None and (
        getattr(base, "initial_state_distrib", None) is not None
    )


def _cumulative(probs: np.ndarray) -> np.ndarray:
    """Normalised cumulative probabilities along the last axis, ending at exactly 1."""
    cumulative = np.cumsum(probs / probs.sum(axis=-1, keepdims=True), axis=-1)
    cumulative[..., -1] = 1.0
    return cumulative


def _draw(cumulative: np.ndarray, uniforms: np.ndarray) -> np.ndarray:
    """Inverse-CDF draws: per row, the first index whose cumulative probability exceeds u."""
    index = (uniforms[:, None] >= cumulative).sum(axis=1)
    return np.minimum(index, cumulative.shape[1] - 1)


class _Collector:
    """What both collectors share: ``episode_returns``, the returns of the episodes that ended
    (terminated, truncated or capped) inside the batches since the last pop (a batch's cut
    episode has none), and ``episode_bad``, their bad-episode flags where the env tells them
    (``TabularEnv.bad_actions``, ``info["bad_episode"]``)."""

    episode_returns: list[float]
    episode_bad: list[bool | None]

    def pop_episode_returns(self) -> list[float]:
        return self.pop_episodes()[0]

    def pop_episodes(self) -> tuple[list[float], list[bool] | None]:
        """The returns of the episodes since the last pop and their bad-episode flags (``None``
        unless the env told the flag of every one)."""
        returns, flags = self.episode_returns, self.episode_bad
        self.episode_returns, self.episode_bad = [], []
        known = len(flags) == len(returns) and all(flag is not None for flag in flags)
        return returns, [bool(flag) for flag in flags] if known else None

    @staticmethod
    def _check(n_steps: int) -> None:
        if n_steps < 1:
            raise ValueError(f"n_steps must be >= 1, got {n_steps}")


class RolloutCollector(_Collector):
    """Steps the env itself with a stochastic policy, one transition at a time.

    A batch (``carry_over=False``, what :func:`make_collector` builds) is the thesis' sampling
    (Algorithms 5/6, ``sample_steps`` of its code): episodes from ``env.reset()`` run one after
    another until ``n_steps`` steps, the last one cut there unless it just ended (a cut
    transition is neither terminal nor an episode end). ``carry_over=True`` (the default, for
    REINFORCE, which collects one step at a time) instead continues the running episode in the
    next call.

    An episode ends at termination and, with ``max_episode_steps=None``, at the env's
    truncation (its ``TimeLimit``); an int caps every episode at that many steps and ignores
    truncation, as the thesis code does (200 steps). Actions are drawn from the collector's own
    generator so that a seed fixes the whole data stream.
    """

    def __init__(
        self,
        env: gym.Env,
        seed: int,
        max_episode_steps: int | None = None,
        *,
        carry_over: bool = True,
    ) -> None:
        self.env = env
        self.rng = np.random.default_rng(seed)
        self.max_episode_steps = max_episode_steps
        self.carry_over = carry_over
        self._seed: int | None = seed  # the env is seeded at its first reset
        self._obs = None  # observation of the running episode (``None``: none is running)
        self._length = 0
        self._return = 0.0
        self.episode_returns = []
        self.episode_bad = []

    def _ends(self, terminated: bool, truncated: bool) -> bool:
        if self.max_episode_steps is None:
            return terminated or truncated
        return terminated or self._length >= self.max_episode_steps

    def collect(self, n_steps: int, action_probabilities: ActionProbabilities) -> Transitions:
        self._check(n_steps)
        if not self.carry_over:
            self._obs = None
        steps = []
        for u in self.rng.random(n_steps):
            if self._obs is None:
                self._obs, _ = self.env.reset(seed=self._seed)
                self._seed, self._length, self._return = None, 0, 0.0
            probs = action_probabilities(np.asarray(self._obs)[None])
            action = int(_draw(_cumulative(probs), np.array([u]))[0])
            next_obs, reward, terminated, truncated, info = self.env.step(action)
            steps.append((self._obs, action, reward, next_obs, terminated, self._length == 0))
            self._length += 1
            self._return += float(reward)
            if self._ends(terminated, truncated):
                self.episode_returns.append(self._return)
                self.episode_bad.append(info.get("bad_episode"))
                self._obs = None
            else:
                self._obs = next_obs
        obs, actions, rewards, next_obs, terminated, starts = zip(*steps, strict=True)
        return Transitions(
            obs=np.asarray(obs),
            actions=np.asarray(actions, dtype=np.int64),
            rewards=np.asarray(rewards, dtype=np.float64),
            next_obs=np.asarray(next_obs),
            terminated=np.asarray(terminated, dtype=bool),
            episode_start=np.asarray(starts, dtype=bool),
        )


@dataclass(frozen=True)
class OutcomeTable:
    """An env's toy_text table ``P[s][a] = [(p, s', r, terminated), …]`` as padded arrays.

    Row ``s * |A| + a`` lists the outcomes of (s, a): cumulative probabilities (padded with
    1.0), next states, rewards and termination flags; ``noise_std`` and ``bad`` (per row, or
    ``None``) are the env's ``reward_noise_std`` and ``bad_actions`` (``TabularEnv``).
    """

    n_states: int
    n_actions: int
    cumulative: np.ndarray
    next_state: np.ndarray
    reward: np.ndarray
    terminated: np.ndarray
    initial_cumulative: np.ndarray
    noise_std: np.ndarray | None = None
    bad: np.ndarray | None = None

    @classmethod
    def from_env(cls, env: gym.Env) -> OutcomeTable | None:
        """The table of ``env`` (``None`` when it has no ``P``: use :class:`RolloutCollector`)."""
        if not has_table(env):
            return None
        base = env.unwrapped
        table, initial = base.P, base.initial_state_distrib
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
        noise_std = getattr(base, "reward_noise_std", None)
        bad = getattr(base, "bad_actions", None)
        return cls(
            n_states,
            n_actions,
            cumulative,
            next_state,
            reward,
            terminated,
            _cumulative(np.asarray(initial, dtype=np.float64)),
            None if noise_std is None else np.asarray(noise_std, dtype=np.float64).reshape(-1),
            None if bad is None else np.asarray(bad, dtype=bool).reshape(-1),
        )


class TabularVectorCollector(_Collector):
    """The per-batch process of :class:`RolloutCollector` over the env's own table ``P``.

    Each batch (Algorithms 5/6) is whole episodes from the initial distribution, in order, the
    last one cut at ``n_steps``: the episodes are simulated side by side (as many as an
    estimate of their length says the batch needs, and another round if that was short), each
    with its own draws, and taken in order. Episodes end as in :class:`RolloutCollector`, the
    env's time limit being its ``TimeLimit`` wrappers'. The policy is the table
    ``action_probabilities(all states)``, fixed during a batch. ``n_envs`` is the number of
    episodes of the first round, before any episode length has been seen. Reward noise
    (``OutcomeTable.noise_std``) is drawn for every step after its outcome; an episode is bad
    when it takes a pair of ``OutcomeTable.bad``.
    """

    def __init__(
        self, env: gym.Env, seed: int, n_envs: int, max_episode_steps: int | None = None
    ) -> None:
        table = OutcomeTable.from_env(env)
        if table is None:
            raise TypeError("TabularVectorCollector needs an env with a transition table P")
        wrapper = _table_unsafe_wrapper(env)
        if wrapper is not None:
            raise TypeError(f"{type(wrapper).__name__} may change the dynamics of the table P")
        self.table = table
        self.n_envs = n_envs
        self.rng = np.random.default_rng(seed)
        self.max_episode_steps = max_episode_steps
        self.limit = _time_limit(env) if max_episode_steps is None else max_episode_steps
        self._mean_length: float | None = None
        self.episode_returns = []
        self.episode_bad = []

    def collect(self, n_steps: int, action_probabilities: ActionProbabilities) -> Transitions:
        self._check(n_steps)
        policy = _cumulative(action_probabilities(np.arange(self.table.n_states)))
        parts = []
        remaining = n_steps
        while remaining > 0:
            part = self._episodes(policy, remaining)
            remaining -= len(part)
            parts.append(part)
        return Transitions.join(parts)  # one part, or a few when estimates fell short

    def _width(self, n_steps: int) -> int:
        """Episodes to simulate for ``n_steps`` steps: the estimate plus 10 %, at most n_steps."""
        if self._mean_length is None:
            return min(self.n_envs, n_steps)
        return min(int(np.ceil(1.1 * n_steps / self._mean_length)) + 1, n_steps)

    def _episodes(self, policy: np.ndarray, n_steps: int) -> Transitions:
        """Episodes simulated side by side, concatenated in order and cut at ``n_steps``.

        An episode stops being simulated once the episodes before it (their lengths so far)
        fill ``n_steps``; each draw belongs to one episode, so the episodes are independent.
        """
        table = self.table
        width = self._width(n_steps)
        cumulative = np.broadcast_to(table.initial_cumulative, (width, table.n_states))
        states = _draw(cumulative, self.rng.random(width))
        length = np.zeros(width, dtype=np.int64)
        ended = np.zeros(width, dtype=bool)
        active = np.arange(width)
        steps: list[tuple[np.ndarray, ...]] = []
        while active.size:
            s = states[active]
            rows = s * table.n_actions + _draw(policy[s], self.rng.random(active.size))
            k = _draw(table.cumulative[rows], self.rng.random(active.size))
            next_states, reward = table.next_state[rows, k], table.reward[rows, k]
            if table.noise_std is not None:
                reward = reward + table.noise_std[rows] * self.rng.standard_normal(active.size)
            terminated = table.terminated[rows, k]
            steps.append((active, length[active], rows, reward, next_states, terminated))
            states[active] = next_states
            length[active] += 1
            if self.limit is not None:
                terminated = terminated | (length[active] >= self.limit)
            ended[active[terminated]] = True
            before = np.cumsum(length) - length  # exact up to the episode cut at n_steps
            active = np.flatnonzero(~ended & (before + length < n_steps))
        episode, t, *columns = map(np.concatenate, zip(*steps, strict=True))
        position = before[episode] + t
        taken = np.flatnonzero(position < n_steps)
        order = np.empty(len(taken), dtype=np.int64)
        order[position[taken]] = taken  # episodes in order, each in time order
        episode, t, rows, rewards, next_obs, terminated = (x[order] for x in (episode, t, *columns))
        complete = ended & (before + length <= n_steps)
        returns = np.bincount(episode, weights=rewards, minlength=width)
        self.episode_returns.extend(returns[complete].tolist())
        if table.bad is not None:
            bad = np.bincount(episode, weights=table.bad[rows], minlength=width) > 0
            self.episode_bad.extend(bad[complete].tolist())
        if ended.any():
            self._mean_length = float(length[ended].mean())
        obs, actions = np.divmod(rows, table.n_actions)
        return Transitions(obs, actions, rewards, next_obs, terminated, t == 0)


def make_collector(
    env: gym.Env, seed: int, n_envs: int, max_episode_steps: int | None = None
) -> RolloutCollector | TabularVectorCollector:
    """The per-batch collector of Algorithms 5/6: over the env's table where it has one and
    ``n_envs`` > 1, else stepping the env; ``max_episode_steps`` caps every episode
    (``None``: the env's own time limit).

    A wrapper that may change the dynamics (any but those ``gymnasium.make`` adds) is honoured
    by stepping the env, with a warning.
    """
    if n_envs > 1 and has_table(env):
        wrapper = _table_unsafe_wrapper(env)
        if wrapper is None:
            return TabularVectorCollector(env, seed, n_envs, max_episode_steps)
        warnings.warn(
            f"{type(wrapper).__name__} around {env.unwrapped} may change the dynamics: "
            "stepping the env (RolloutCollector) instead of sampling its table P",
            stacklevel=2,
        )
    return RolloutCollector(env, seed, max_episode_steps, carry_over=False)
