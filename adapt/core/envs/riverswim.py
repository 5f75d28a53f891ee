"""River Swim environment (Strehl & Littman, 2008)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from gymnasium import spaces

from adapt.core.envs.tabular import TabularEnv

LEFT = 0
RIGHT = 1


class RiverSwimEnv(TabularEnv):
    """
    A chain of states along a river: swimming left (with the current) is safe and yields a small
    reward at the left bank, swimming right (against the current) is unreliable but leads to a
    much larger reward at the right end.

    ## Description
    The agent swims in a row of `n_states` states and starts at the leftmost one. Swimming left
    always succeeds. Swimming right, with the probabilities `p_right = (success, stay, back)`,
    succeeds, leaves the agent in place or pushes it one state back to the left. Moves are
    clipped at both ends of the river. Thesis §4.2.2.

    ## Action Space
    `Discrete(2)`:

    - 0: swim left, to `max(s - 1, 0)` with probability 1
    - 1: swim right, to `min(s + 1, n - 1)`, `s` or `max(s - 1, 0)` with the probabilities
      `p_right`

    ## Observation Space
    `Discrete(n_states)`, the index of the current state (0 is the leftmost).

    ## Starting State
    State 0 (leftmost), deterministically.

    ## Rewards
    - `reward_left` for swimming left in the leftmost state (`s = 0, a = 0`)
    - `reward_right` for swimming right in the rightmost state (`s = n - 1, a = 1`), whatever
      the outcome of the swim
    - 0 otherwise

    ## Episode End
    - Termination: never.
    - Truncation: 20 steps (`max_episode_steps=20` of `adapt/RiverSwim-v0`, `TimeLimit`).

    ## Arguments
    ```python
    import gymnasium as gym
    gym.make("adapt/RiverSwim-v0", n_states=6, p_right=(0.35, 0.6, 0.05), reward_left=0.005,
             reward_right=1.0)
    ```
    `p_right` is one distribution (success, stay, back): non-negative, summing to 1.

    The true model is exposed as in toy_text: `P[s][a]` is a list of
    `(probability, next_state, reward, terminated)` with each next state listed once
    (coinciding outcomes merged) and zero-probability outcomes omitted, and
    `initial_state_distrib` the start distribution; `step` samples from `P`.

    ## Version History
    * v0: Initial version
    * v0 (revised): the three right-swim probabilities are one argument, `p_right` (they were
      `p_right_success`, `p_right_stay`, `p_right_back`).
    """

    def __init__(
        self,
        n_states: int = 6,
        p_right: Sequence[float] = (0.35, 0.6, 0.05),
        reward_left: float = 0.005,
        reward_right: float = 1.0,
        render_mode: str | None = None,
    ) -> None:
        if n_states < 2:
            raise ValueError(f"n_states must be >= 2, got {n_states}")
        probs = tuple(float(p) for p in p_right)
        if len(probs) != 3:
            raise ValueError(f"p_right must be (success, stay, back), got {probs}")
        if not (all(p >= 0 for p in probs) and abs(sum(probs) - 1.0) <= 1e-9):
            raise ValueError(f"right-swim probabilities must be >= 0 and sum to 1, got {probs}")
        total = sum(probs)
        probs = tuple(p / total for p in probs)
        self.render_mode = render_mode
        self.n_states = n = int(n_states)

        self.initial_state_distrib: np.ndarray = np.zeros(n)
        self.initial_state_distrib[0] = 1.0

        self.P: dict[int, dict[int, list[tuple[float, int, float, bool]]]] = {}
        for s in range(n):
            r_left = float(reward_left) if s == 0 else 0.0
            r_right = float(reward_right) if s == n - 1 else 0.0
            outcomes: dict[int, float] = {}
            for p, s_next in zip(probs, (min(s + 1, n - 1), s, max(s - 1, 0)), strict=True):
                if p > 0:
                    outcomes[s_next] = outcomes.get(s_next, 0.0) + p
            self.P[s] = {
                LEFT: [(1.0, max(s - 1, 0), r_left, False)],
                RIGHT: [(p, s_next, r_right, False) for s_next, p in outcomes.items()],
            }

        self.observation_space = spaces.Discrete(n)
        self.action_space = spaces.Discrete(2)
        self.s = 0
