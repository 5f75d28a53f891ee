"""Tabular MDP models: the true model of an env, count-based estimates, and dynamic programming.

A :class:`TabularModel` stores the *continuation* dynamics sparsely: every triple
``(s, a, s')`` with the probability of reaching ``s'`` *without the episode terminating*.
Terminal outcomes only contribute their reward, so no value leaks past the end of an
episode. Rows therefore sum to at most one; the missing mass is the probability of
termination (thesis Ch. 3 treats the infinite-horizon discounted MDP; a terminal state is
an absorbing state of zero reward).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import gymnasium as gym
import numpy as np
import scipy.sparse as sp
import torch


@dataclass(frozen=True)
class TabularModel:
    """Finite MDP with sparse continuation probabilities.

    Attributes:
        n_states, n_actions: sizes |S| and |A|.
        sa: flat index ``s * n_actions + a`` of each stored transition.
        next_state: ``s'`` of each stored transition.
        prob: P(s', not terminated | s, a) of each stored transition.
        reward: expected immediate reward R(s, a), shape (|S|, |A|).
        initial: initial-state distribution v, shape (|S|,).
        uniform: extra continuation mass u(s, a) given to *every* next state (pseudo-counts);
            ``None`` when there is none.
    """

    n_states: int
    n_actions: int
    sa: np.ndarray
    next_state: np.ndarray
    prob: np.ndarray
    reward: np.ndarray
    initial: np.ndarray
    uniform: np.ndarray | None = None

    @cached_property
    def state_of(self) -> np.ndarray:
        """The state ``s`` of each stored transition."""
        return self.sa // self.n_actions

    @cached_property
    def sa_tensor(self) -> torch.Tensor:
        return torch.as_tensor(self.sa)

    @cached_property
    def system_pattern(self) -> tuple[np.ndarray, np.ndarray]:
        """COO rows and columns of I − γP_π: one entry per stored transition, then the diagonal."""
        diagonal = np.arange(self.n_states)
        return (
            np.concatenate([self.state_of, diagonal]),
            np.concatenate([self.next_state, diagonal]),
        )

    def transition_matrix(self) -> sp.csr_matrix:
        """Continuation matrix of shape (|S||A|, |S|), including pseudo-count mass (built once)."""
        return self._transition_matrix

    @cached_property
    def _transition_matrix(self) -> sp.csr_matrix:
        shape = (self.n_states * self.n_actions, self.n_states)
        matrix = sp.csr_matrix((self.prob, (self.sa, self.next_state)), shape=shape)
        if self.uniform is not None:
            matrix = matrix + sp.csr_matrix(
                np.repeat(self.uniform.reshape(-1, 1), self.n_states, axis=1)
            )
        return matrix

    @classmethod
    def from_env(cls, env: gym.Env) -> TabularModel:
        """Read the true model from a toy_text-style env (``P`` and ``initial_state_distrib``)."""
        base = env.unwrapped
        table = getattr(base, "P", None)
        initial = getattr(base, "initial_state_distrib", None)
        if table is None or initial is None:
            raise TypeError(f"{base.__class__.__name__} exposes no tabular model (P)")
        n_states, n_actions = base.observation_space.n, base.action_space.n
        reward = np.zeros((n_states, n_actions))
        continuation: dict[tuple[int, int], float] = {}
        for s in range(n_states):
            for a in range(n_actions):
                for p, s_next, r, terminated in table[s][a]:
                    reward[s, a] += p * r
                    if not terminated and p > 0:
                        key = (s * n_actions + a, int(s_next))
                        continuation[key] = continuation.get(key, 0.0) + p
        keys = np.array(list(continuation), dtype=np.int64).reshape(-1, 2)
        return cls(
            n_states=n_states,
            n_actions=n_actions,
            sa=keys[:, 0],
            next_state=keys[:, 1],
            prob=np.fromiter(continuation.values(), dtype=np.float64, count=len(keys)),
            reward=reward,
            initial=np.asarray(initial, dtype=np.float64),
        )

    @classmethod
    def from_counts(
        cls, counts: TransitionCounts, pseudo_count: float = 0.0, ridge: float = 0.0
    ) -> TabularModel:
        """Estimate a model from counts (thesis Algorithm 5, line 5-7).

        P̂(s'|s,a) = (N(s,a,s') + α) / (N(s,a) + α|S| + λ) for non-terminal outcomes,
        R̂(s,a) = ΣR(s,a) / (N(s,a) + λ), v̂(s) = N₀(s) / ΣN₀. With α = λ = 0 unvisited pairs
        get zero continuation and zero reward. With λ > 0 and α = 0 this is exactly the
        one-hot ridge fit of ADAPT (C_λ = diag(N) + λI).
        """
        s_count, a_count = counts.n_states, counts.n_actions
        trans_den = counts.n_sa + pseudo_count * s_count + ridge
        reward_den = counts.n_sa + ridge
        with np.errstate(divide="ignore", invalid="ignore"):
            prob = counts.count / trans_den[counts.sa]
            reward = np.where(reward_den > 0, counts.reward_sum / reward_den, 0.0)
            uniform = None
            if pseudo_count > 0:
                uniform = pseudo_count / trans_den
        starts = counts.start_counts
        total = starts.sum()
        initial = starts / total if total > 0 else np.full(s_count, 1.0 / s_count)
        return cls(
            n_states=s_count,
            n_actions=a_count,
            sa=counts.sa,
            next_state=counts.next_state,
            prob=prob,
            reward=reward.reshape(s_count, a_count),
            initial=initial,
            uniform=None if uniform is None else uniform.reshape(s_count, a_count),
        )


@dataclass(frozen=True)
class TransitionCounts:
    """Sufficient statistics of a set of tabular transitions.

    ``sa``/``next_state``/``count`` list the distinct non-terminal (s, a, s') with their counts;
    ``n_sa`` counts every visit of (s, a) (terminal or not), ``reward_sum`` sums rewards per
    (s, a) and ``start_counts`` counts episode starts per state.
    """

    n_states: int
    n_actions: int
    sa: np.ndarray
    next_state: np.ndarray
    count: np.ndarray
    n_sa: np.ndarray
    reward_sum: np.ndarray
    start_counts: np.ndarray

    @classmethod
    def empty(cls, n_states: int, n_actions: int) -> TransitionCounts:
        size = n_states * n_actions
        none = np.zeros(0, dtype=np.int64)
        return cls(n_states, n_actions, none, none, np.zeros(0), np.zeros(size), np.zeros(size),
                   np.zeros(n_states))

    def merge(self, other: TransitionCounts) -> TransitionCounts:
        """The counts of both sets of transitions: O(distinct transitions + new data)."""
        keys = np.concatenate([self.sa * self.n_states + self.next_state,
                               other.sa * other.n_states + other.next_state])
        unique, inverse = np.unique(keys, return_inverse=True)
        count = np.bincount(inverse, weights=np.concatenate([self.count, other.count]),
                            minlength=len(unique))
        return TransitionCounts(
            n_states=self.n_states,
            n_actions=self.n_actions,
            sa=unique // self.n_states,
            next_state=unique % self.n_states,
            count=count,
            n_sa=self.n_sa + other.n_sa,
            reward_sum=self.reward_sum + other.reward_sum,
            start_counts=self.start_counts + other.start_counts,
        )

    @classmethod
    def from_transitions(
        cls,
        n_states: int,
        n_actions: int,
        obs: np.ndarray,
        actions: np.ndarray,
        rewards: np.ndarray,
        next_obs: np.ndarray,
        terminated: np.ndarray,
        episode_start: np.ndarray,
    ) -> TransitionCounts:
        obs = np.asarray(obs, dtype=np.int64)
        sa = obs * n_actions + np.asarray(actions, dtype=np.int64)
        size = n_states * n_actions
        live = ~np.asarray(terminated, dtype=bool)
        keys = sa[live] * n_states + np.asarray(next_obs, dtype=np.int64)[live]
        unique, count = np.unique(keys, return_counts=True)
        return cls(
            n_states=n_states,
            n_actions=n_actions,
            sa=unique // n_states,
            next_state=unique % n_states,
            count=count.astype(np.float64),
            n_sa=np.bincount(sa, minlength=size).astype(np.float64),
            reward_sum=np.bincount(sa, weights=rewards, minlength=size).astype(np.float64),
            start_counts=np.bincount(
                obs[np.asarray(episode_start, dtype=bool)], minlength=n_states
            ).astype(np.float64),
        )


def finite_horizon_values(
    model: TabularModel, horizon: int, policy: np.ndarray | None = None
) -> np.ndarray:
    """Undiscounted expected return over ``horizon`` steps from every state.

    Backward induction V_h = max_a [R + P V_{h-1}] (or the given deterministic/stochastic
    ``policy`` of shape (|S|, |A|) instead of the max), V_0 = 0. V_h is a fixed map of V_{h-1},
    so once V_h = V_{h-1} exactly every later V equals it: the induction stops there (an
    episodic env whose episodes end within H steps, e.g. Deep Sea within N, needs H + 1
    iterations of a 500-step evaluation horizon).
    """
    matrix = model.transition_matrix()
    values = np.zeros(model.n_states)
    for _ in range(horizon):
        q = model.reward + (matrix @ values).reshape(model.n_states, model.n_actions)
        previous, values = values, q.max(axis=1) if policy is None else (policy * q).sum(axis=1)
        if np.array_equal(values, previous):
            break
    return values


def optimal_return(model: TabularModel, horizon: int) -> float:
    """Optimal expected undiscounted return within ``horizon`` steps from the initial states."""
    return float(model.initial @ finite_horizon_values(model, horizon))


def policy_return(model: TabularModel, horizon: int, policy: np.ndarray) -> float:
    """Expected undiscounted return of a (stationary) policy table within ``horizon`` steps."""
    return float(model.initial @ finite_horizon_values(model, horizon, policy))
