"""Deep Sea exploration: bsuite's ``deep_sea`` and ``deep_sea_stochastic``, and the thesis
code's variant."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from gymnasium import spaces

from adapt.core.envs.tabular import Table, TabularEnv


def bsuite_action_mapping(size: int, randomize_actions: bool, mapping_seed: int) -> np.ndarray:
    """bsuite's "which action index means right" per cell, shape (size, size), int64.

    As bsuite 0.3.6: ``np.random.RandomState(mapping_seed).binomial(1, 0.5, [size, size])``
    if `randomize_actions`, else ones (action 1 is right everywhere, bsuite's debug mode).
    """
    if randomize_actions:
        mapping = np.random.RandomState(mapping_seed).binomial(1, 0.5, [size, size])
        return mapping.astype(np.int64)
    return np.ones((size, size), dtype=np.int64)


class _DeepSeaBase(TabularEnv):
    """An N x N grid, start (0, 0), one row down per step, left or right; the table ``P`` is
    built from :meth:`_outcomes` (by default the one outcome of :meth:`_move`, which the
    variants define), with their smallest ``size`` and whether the action mapping is random
    unless told (``randomize_actions=None``)."""

    min_size: ClassVar[int]
    randomize_by_default: ClassVar[bool]
    #: whether ``deterministic=False`` has a meaning (:meth:`_stochastic_tables`)
    stochastic_mode: ClassVar[bool] = False

    def __init__(
        self,
        size: int = 10,
        randomize_actions: bool | None = None,
        mapping_seed: int = 42,
        move_cost: float = 0.01,
        render_mode: str | None = None,
        deterministic: bool = True,
    ) -> None:
        if not deterministic and not self.stochastic_mode:
            raise ValueError(
                f"env.deterministic=false: {type(self).__name__} has no stochastic mode (bsuite's "
                "deep_sea_stochastic is adapt/DeepSea-v0's; drop protocol=thesis_code)"
            )
        self.deterministic = bool(deterministic)
        if size < self.min_size:
            raise ValueError(f"size must be >= {self.min_size}, got {size}")
        if randomize_actions is None:
            randomize_actions = self.randomize_by_default
        self.render_mode = render_mode
        self.size = n = int(size)
        self.move_cost = float(move_cost)
        self.action_mapping: np.ndarray = bsuite_action_mapping(n, randomize_actions, mapping_seed)

        n_states = n * n
        self.initial_state_distrib: np.ndarray = np.zeros(n_states)
        self.initial_state_distrib[0] = 1.0
        self.P: Table = {}
        for row in range(n):
            for col in range(n):
                right_action = int(self.action_mapping[row, col])
                self.P[row * n + col] = {
                    a: self._outcomes(row, col, a == right_action) for a in range(2)
                }
        self.observation_space = spaces.Discrete(n_states)
        self.action_space = spaces.Discrete(2)
        self.s = 0
        if not self.deterministic:
            self._stochastic_tables()

    def _stochastic_tables(self) -> None:
        """Set the reward noise and bad-action tables of the stochastic mode (TabularEnv)."""
        raise NotImplementedError

    @property
    def episode_steps(self) -> int:
        """Every episode's length (all last the same: a run's budget reads in episodes)."""
        raise NotImplementedError

    def _move(self, row: int, col: int, right: bool) -> tuple[int, float, bool]:
        """``(next_state, reward, terminated)`` of moving right (or left) from ``(row, col)``."""
        raise NotImplementedError

    def _outcomes(self, row: int, col: int, right: bool) -> list[tuple[float, int, float, bool]]:
        """``P[s][a]`` of acting right (or left) in ``(row, col)``: the one move, surely."""
        return [(1.0, *self._move(row, col, right))]

    def _next_col(self, col: int, right: bool) -> int:
        return min(col + 1, self.size - 1) if right else max(col - 1, 0)


class DeepSeaEnv(_DeepSeaBase):
    """
    An N x N grid in which the agent descends one row per step and must go right at every step
    to find the only positive reward: bsuite's `deep_sea`, and with `deterministic=False`
    bsuite's `deep_sea_stochastic`.

    ## Description
    The agent starts in the top-left cell (row 0, column 0) and moves down one row at every step,
    choosing to move left or right at the same time. The episode terminates after exactly `N`
    steps, once the action taken in the bottom row (row `N - 1`) has been applied. Moving right
    costs a little, moving left is free, and a bonus of +1 is paid for moving right while in the
    last column, which can only happen in the bottom row after going right at every step. A
    policy that acts uniformly at random therefore finds the bonus with probability `2**-N`.
    Dynamics, rewards and action mapping are those of bsuite 0.3.6's
    `bsuite.environments.deep_sea.DeepSea(size, deterministic, ...)` (Osband et al., 2020);
    thesis §4.2.1. bsuite's `deep_sea` and `deep_sea_stochastic` experiments use
    `mapping_seed=42`, sizes 10, 12, ..., 50.

    With `deterministic=False` (bsuite's "windy" version) a right move fails with probability
    `1/N`, leaving the column unchanged (the move cost is still paid), and acting in either end
    cell of the bottom row, `(N - 1, 0)` or `(N - 1, N - 1)`, adds N(0, 1) noise to the reward.
    Going right at every step then finds the bonus with probability `(1 - 1/N)**(N - 1)`.

    ## Action Space
    `Discrete(2)`. In every cell one action index means "right" and the other "left":
    `action_mapping[row, col]` is the index that means right. With `randomize_actions=True`
    the mapping is bsuite's, drawn once at construction as
    `np.random.RandomState(mapping_seed).binomial(1, 0.5, [N, N])`, and stays fixed across
    resets and episode seeds; with `randomize_actions=False` (bsuite's debug mode) action 1 is
    right everywhere.

    - right: column + 1 (clipped at `N - 1`); with `deterministic=False` only with probability
      `1 - 1/N`, else the column stays
    - left: column - 1 (clipped at 0)

    ## Observation Space
    `Discrete(N * N)`, the cell index `row * N + col` (bsuite: the one-hot N x N grid). The
    terminating step returns the bottom-row cell `(N - 1) * N + new_col` of the column the agent
    ends in, which is never acted on; bsuite returns an all-zero "null" observation there instead.

    ## Starting State
    Cell 0 (row 0, column 0), deterministically.

    ## Rewards
    - right: `-move_cost / N`, plus +1 if the agent was in the last column (`col == N - 1`);
      the +1 is decided before the move, so it is paid even when the move fails
    - left: 0
    - `deterministic=False`: plus N(0, 1) noise for either action in `(N - 1, 0)` and
      `(N - 1, N - 1)`, drawn from `np_random` in `step`

    Deterministic: going right at every step is the only optimal policy, with return
    `1 - move_cost` (0.99 by default). Stochastic: its expected return is
    `(1 - 1/N)**(N - 1) - move_cost` (bsuite's `optimal_return`); the optimum of the expected
    return (dynamic programming on `P`) is slightly higher, for once a right move has failed
    the bonus is out of reach and left moves are free.

    ## Episode End
    - Termination: after exactly `N` steps (the action taken in row `N - 1`).
    - Truncation: none (not needed).

    ## Arguments
    ```python
    import gymnasium as gym
    gym.make("adapt/DeepSea-v0", size=10, randomize_actions=True, mapping_seed=42,
             move_cost=0.01, deterministic=True)
    ```
    `move_cost` is bsuite's `unscaled_move_cost`; `deterministic=False` is bsuite's
    `deep_sea_stochastic` (its `seed`, for transitions and noise, is `reset(seed=...)` here).

    The true model is exposed as in toy_text: `P[s][a]` is a list of
    `(probability, next_state, reward, terminated)` and `initial_state_distrib` the start
    distribution; `step` samples from `P`. `P` holds the expected reward (the noise has mean
    0); with `deterministic=False` the noise is `reward_noise_std[s, a]` (1 in the two noisy
    cells, else 0), and the bad episodes of bsuite (the agent goes left on the diagonal,
    `row == col`, bsuite's `total_bad_episodes`; a failed right move is not one) are
    `bad_actions[s, a]`, reported in every step's `info["bad_episode"]` (whether the episode
    is bad so far; on the terminating step, whether it was). Deterministic, the return tells
    it (:func:`bsuite_bad_episodes`) and neither table exists (`None`).

    ## Version History
    * v0: Initial version
    * v0 (revised): the action mapping is drawn with bsuite's generator
      (`RandomState(mapping_seed).binomial`, previously `default_rng(mapping_seed).integers`),
      and the default `mapping_seed` is 42 (was 0), so the mapping equals bsuite's.
    * v0 (revised): `deterministic=False`, bsuite's `deep_sea_stochastic`; the deterministic
      default is unchanged.
    """

    min_size = 1
    randomize_by_default = True
    stochastic_mode = True

    def _stochastic_tables(self) -> None:
        n = self.size
        self.reward_noise_std = np.zeros((n * n, 2))
        self.reward_noise_std[[(n - 1) * n, n * n - 1]] = 1.0  # the bottom row's end cells
        self.bad_actions = np.zeros((n * n, 2), dtype=bool)
        diagonal = np.arange(n)
        left = 1 - self.action_mapping[diagonal, diagonal]
        self.bad_actions[diagonal * n + diagonal, left] = True

    @property
    def episode_steps(self) -> int:
        return self.size

    def _move(self, row: int, col: int, right: bool) -> tuple[int, float, bool]:
        n = self.size
        reward = 0.0
        if right and col == n - 1:
            reward += 1.0
        if right:
            reward -= self.move_cost / n
        terminated = row == n - 1
        new_row = row if terminated else row + 1
        return new_row * n + self._next_col(col, right), reward, terminated

    def _outcomes(self, row: int, col: int, right: bool) -> list[tuple[float, int, float, bool]]:
        """Stochastic: a right move fails with probability 1/N (the column stays; reward and
        termination as for the move, bsuite computing both before it)."""
        moved = self._move(row, col, right)
        if self.deterministic or not right:
            return [(1.0, *moved)]
        n = self.size
        state, reward, terminated = moved
        stayed = (state - self._next_col(col, right) + col, reward, terminated)
        if stayed[0] == state:  # last column: both outcomes are the same cell
            return [(1.0, *moved)]
        return [(1.0 - 1.0 / n, *moved), (1.0 / n, *stayed)]


class DeepSeaThesisCodeEnv(_DeepSeaBase):
    """
    Deep Sea as the thesis' published code implements it: the episode ends on entering the
    bottom row, one step earlier than bsuite's, and the +1 is paid for entering the bottom-right
    cell.

    ## Description
    The agent starts in the top-left cell (row 0, column 0) and moves down one row at every step,
    choosing to move left or right at the same time. The episode terminates on entering the
    bottom row (row `N - 1`), i.e. after exactly `N - 1` steps; bottom-row cells are never acted
    on. Moving right costs `move_cost / N`, moving left is free, and +1 is paid on the step that
    enters the bottom-right cell, which requires going right at every step.

    It follows `Code/Custom Environments/Deep Sea Exploration.py` of
    github.com/shomit505/ADAPT-Alternating-Dynamics-Approximation-and-Policy-opTimization
    (commit 7a4f3f7), `DeepSeaEnv.step`: the cost `self.penalty = -0.01 / N` (line 7), the
    clipped column moves (lines 25-30), `new_row = min(row + 1, self.N - 1)` (line 33),
    `terminated = new_row == self.N - 1` (line 39) and the bonus
    `if terminated and new_col == self.N - 1` (line 43).

    Differences from bsuite's `deep_sea` (:class:`DeepSeaEnv`): `N - 1` steps per episode instead
    of `N`; the bonus is paid on entering the bottom-right cell, not for moving right from it;
    hence the optimum is `1 - (N - 1) * move_cost / N` (0.99111... at N = 9) instead of
    `1 - move_cost`; and by default the action mapping is not randomized (the code's form).

    ## Action Space
    `Discrete(2)`. With `randomize_actions=False` (default, as in the code) action 1 is right and
    0 left everywhere. With `randomize_actions=True`, `action_mapping[row, col]` is the index that
    means right, drawn as bsuite does (`np.random.RandomState(mapping_seed).binomial(1, 0.5,
    [N, N])`), fixed across resets.

    - right: column + 1 (clipped at `N - 1`)
    - left: column - 1 (clipped at 0)

    ## Observation Space
    `Discrete(N * N)`, the cell index `row * N + col`, as in the code. The terminating step
    returns the bottom-row cell entered.

    ## Starting State
    Cell 0 (row 0, column 0), deterministically.

    ## Rewards
    - right: `-move_cost / N`
    - +1 on entering the bottom-right cell `(N - 1, N - 1)`
    - left: 0 (left can never enter the bottom-right cell for N >= 2)

    Going right at every step is the only optimal policy, with return
    `1 - (N - 1) * move_cost / N`.

    ## Episode End
    - Termination: on entering the bottom row, after exactly `N - 1` steps.
    - Truncation: none (not needed).

    Bottom-row cells are terminal and never acted on; for a complete table their `P` entries
    mirror the code's `step` from them: the row stays `N - 1`, the step terminates, right costs
    `move_cost / N` and a step that ends in the bottom-right cell pays +1.

    ## Arguments
    ```python
    import gymnasium as gym
    gym.make("adapt/DeepSeaThesisCode-v0", size=10, randomize_actions=False, mapping_seed=42,
             move_cost=0.01)
    ```
    `deterministic` must stay `True` (the code's only mode; the key comes with
    `conf/env/deepsea.yaml`). `size` is the code's `N` and must be >= 2 (for N = 1 the start
    cell is already in the bottom row). The true model is exposed as in toy_text (`P`,
    `initial_state_distrib`).

    ## Version History
    * v0: Initial version
    """

    min_size = 2
    randomize_by_default = False

    @property
    def episode_steps(self) -> int:
        return self.size - 1

    def _move(self, row: int, col: int, right: bool) -> tuple[int, float, bool]:
        n = self.size
        new_col = self._next_col(col, right)
        new_row = min(row + 1, n - 1)
        reward = -self.move_cost / n if right else 0.0
        terminated = new_row == n - 1
        if terminated and new_col == n - 1:
            reward += 1.0
        return new_row * n + new_col, reward, terminated


def bsuite_bad_episodes(returns: np.ndarray) -> np.ndarray:
    """bsuite's "bad episode" flag of each episode of the deterministic :class:`DeepSeaEnv`,
    from its return (the stochastic one reports it: ``info["bad_episode"]``).

    bsuite 0.3.6 (``bsuite/environments/deep_sea.py``, ``DeepSea._step``) marks an episode bad
    when the agent goes left while ``row == column`` (it leaves the diagonal) and counts those
    in ``total_bad_episodes``. Off the diagonal the column can never catch up with the row, so
    an episode is good exactly when it stays on the diagonal, i.e. when it ends by going right
    in the bottom-right cell and earns the +1: deterministic returns are ``1 - move_cost``
    (good) or ``<= 0`` (bad, move costs only). Hence bad ⟺ return < 1/2 (for move_cost < 1/2).
    ``tests/test_envs.py`` checks this against bsuite's own counter.
    """
    return np.asarray(returns, dtype=np.float64) < 0.5


class BsuiteSolved:
    """bsuite's deep_sea criterion met: the running fraction of bad episodes
    ``total_bad_episodes / episode`` has fallen below ``threshold`` (0.9) at some episode
    ``>= min_episode`` (``bsuite/experiments/deep_sea/analysis.py``, ``find_solution``;
    deep_sea_stochastic's: ``threshold=0.8, min_episode=100``). As ``eval.stop_when`` (the
    bsuite presets, ``_bsuite.yaml``) a run ends once solved: bsuite's score and its
    episode-to-solve depend only on that first episode, and unsolved runs still use the whole
    budget. ``pipelines/bsuite.py`` scores the logs with bsuite's own code.

    It is called with the training returns so far and, where the env reports them
    (``info["bad_episode"]``, the stochastic Deep Sea), their bad-episode flags; without flags
    it reads them from the returns (:func:`bsuite_bad_episodes`), which only the deterministic
    Deep Sea allows: ``from_returns=False`` makes their absence an error instead."""

    def __init__(
        self, threshold: float = 0.9, min_episode: int = 1, from_returns: bool = True
    ) -> None:
        if min_episode < 1:
            raise ValueError(f"min_episode must be >= 1, got {min_episode}")
        self.threshold = threshold
        self.min_episode = int(min_episode)
        self.from_returns = from_returns

    def __call__(self, returns: list[float], bad: list[bool] | None = None) -> bool:
        if bad is None:
            if not self.from_returns:
                raise ValueError(
                    "BsuiteSolved(from_returns=False) needs every training episode's bad flag "
                    "(the env's info['bad_episode']); the agent reports none: report them with "
                    "TrainingCallback.on_bad_episodes"
                )
            bad = bsuite_bad_episodes(np.asarray(returns))
        if len(bad) == 0:
            return False
        fraction = np.cumsum(np.asarray(bad, dtype=bool)) / np.arange(1, len(bad) + 1)
        return bool((fraction[self.min_episode - 1 :] < self.threshold).any())
