"""Deep Sea exploration environment (bsuite ``deep_sea``, deterministic version)."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from adapt.envs.tabular import TabularEnv


class DeepSeaEnv(TabularEnv):
    """
    An N x N grid in which the agent descends one row per step and must go right at every step
    to find the only positive reward.

    ## Description
    The agent starts in the top-left cell (row 0, column 0) and moves down one row at every step,
    choosing to move left or right at the same time. The episode terminates after exactly `N`
    steps, once the action taken in the bottom row (row `N - 1`) has been applied. Moving right
    costs a little, moving left is free, and a bonus of +1 is paid for moving right while in the
    last column, which can only happen in the bottom row after going right at every step. A
    policy that acts uniformly at random therefore finds the bonus with probability `2**-N`.
    This is the deterministic version of bsuite's `deep_sea` (Osband et al., 2020); thesis
    §4.2.1.

    ## Action Space
    `Discrete(2)`. In every cell one action index means "right" and the other "left":
    `action_mapping[row, col]` is the index that means right. With `randomize_actions=True`
    the mapping is drawn once at construction from
    `np.random.default_rng(mapping_seed).integers(0, 2, size=(N, N))` and stays fixed across
    resets and episode seeds; with `randomize_actions=False` action 1 is right everywhere.

    - right: column + 1 (clipped at `N - 1`)
    - left: column - 1 (clipped at 0)

    ## Observation Space
    `Discrete(N * N)`, the cell index `row * N + col`. The observation returned by the
    terminating step is the bottom-row cell `(N - 1) * N + new_col` of the column the agent ends
    in; it is never acted on.

    ## Starting State
    Cell 0 (row 0, column 0), deterministically.

    ## Rewards
    - right: `-move_cost / N`, plus +1 if the agent was in the last column (`col == N - 1`)
    - left: 0

    Going right at every step is the only optimal policy, with return `1 - move_cost`
    (0.99 by default).

    ## Episode End
    - Termination: after exactly `N` steps (the action taken in row `N - 1`).
    - Truncation: none (not needed).

    ## Arguments
    ```python
    import gymnasium as gym
    gym.make("adapt/DeepSea-v0", size=10, randomize_actions=True, mapping_seed=0,
             move_cost=0.01)
    ```

    The true model is exposed as in toy_text: `P[s][a]` is a list of
    `(probability, next_state, reward, terminated)` and `initial_state_distrib` the start
    distribution; `step` samples from `P`.

    ## Version History
    * v0: Initial version
    """

    def __init__(
        self,
        size: int = 10,
        randomize_actions: bool = True,
        mapping_seed: int = 0,
        move_cost: float = 0.01,
        render_mode: str | None = None,
    ) -> None:
        if size < 1:
            raise ValueError(f"size must be >= 1, got {size}")
        self.render_mode = render_mode
        self.size = n = int(size)
        self.move_cost = float(move_cost)
        if randomize_actions:
            rng = np.random.default_rng(mapping_seed)
            self.action_mapping: np.ndarray = rng.integers(0, 2, size=(n, n))
        else:
            self.action_mapping = np.ones((n, n), dtype=np.int64)

        n_states = n * n
        self.initial_state_distrib: np.ndarray = np.zeros(n_states)
        self.initial_state_distrib[0] = 1.0

        self.P: dict[int, dict[int, list[tuple[float, int, float, bool]]]] = {}
        for row in range(n):
            for col in range(n):
                s = row * n + col
                self.P[s] = {}
                for a in range(2):
                    if a == int(self.action_mapping[row, col]):
                        new_col = min(col + 1, n - 1)
                        reward = -self.move_cost / n + (1.0 if col == n - 1 else 0.0)
                    else:
                        new_col = max(col - 1, 0)
                        reward = 0.0
                    terminated = row == n - 1
                    new_row = row if terminated else row + 1
                    self.P[s][a] = [(1.0, new_row * n + new_col, reward, terminated)]

        self.observation_space = spaces.Discrete(n_states)
        self.action_space = spaces.Discrete(2)
        self.s = 0
