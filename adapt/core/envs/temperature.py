"""Temperature Control: a one-dimensional continuous-state environment (thesis §4.3)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import Env, spaces

DECREASE = 0
INCREASE = 1


class TemperatureControlEnv(Env):
    """
    Bring a randomly initialised temperature into a band around a target temperature by small
    discrete steps.

    ## Description
    The temperature starts uniformly at random in `[low, high]`. At every step the agent lowers
    or raises it by `step_size`; the episode ends as soon as the temperature, after the move, is
    within `tolerance` of `target`. A start inside the band still has to take a step, which is
    checked after moving. Thesis §4.3 (15-30 °C, target 22.5 ± 0.5 °C, steps of 0.25 °C).

    ## Action Space
    `Discrete(2)`:

    - 0: decrease the temperature by `step_size`
    - 1: increase the temperature by `step_size`

    ## Observation Space
    `Box(-inf, inf, shape=(1,), float32)` holding the current temperature.

    ## Starting State
    Temperature uniform in `[low, high]` (drawn from `self.np_random`).

    ## Rewards
    - 0 on the step that ends inside the band (`|temperature - target| <= tolerance`)
    - -1 on every other step

    ## Episode End
    - Termination: the temperature after a step is within `tolerance` of `target`.
    - Truncation: 100 steps (`max_episode_steps=100` of `adapt/TemperatureControl-v0`,
      `TimeLimit`).

    ## Arguments
    ```python
    import gymnasium as gym
    gym.make("adapt/TemperatureControl-v0", low=15.0, high=30.0, target=22.5, tolerance=0.5,
             step_size=0.25)
    ```

    `optimal_return(max_steps)` gives the exact expected return of the optimal policy over the
    uniform start (-12.6 for the defaults; the thesis estimates -12.7 by simulation).

    ## Version History
    * v0: Initial version
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        low: float = 15.0,
        high: float = 30.0,
        target: float = 22.5,
        tolerance: float = 0.5,
        step_size: float = 0.25,
        render_mode: str | None = None,
    ) -> None:
        if not low <= high:
            raise ValueError(f"low must be <= high, got low={low}, high={high}")
        if not tolerance >= 0:
            raise ValueError(f"tolerance must be >= 0, got {tolerance}")
        if not step_size > 0:
            raise ValueError(f"step_size must be > 0, got {step_size}")
        self.render_mode = render_mode
        self.low, self.high = float(low), float(high)
        self.target, self.tolerance = float(target), float(tolerance)
        self.step_size = float(step_size)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(1,), dtype=np.float32)
        self.action_space = spaces.Discrete(2)
        self.temperature = self.low

    def _obs(self) -> np.ndarray:
        return np.array([self.temperature], dtype=np.float32)

    def step(self, a: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self.temperature += self.step_size if int(a) == INCREASE else -self.step_size
        terminated = abs(self.temperature - self.target) <= self.tolerance
        # truncation is handled by the `TimeLimit` wrapper added by `gymnasium.make`
        return self._obs(), 0.0 if terminated else -1.0, terminated, False, {}

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.temperature = float(self.np_random.uniform(self.low, self.high))
        return self._obs(), {}

    def steps_to_band(self, temperature: float) -> float:
        """Fewest steps (>= 1) after which the band is reached from `temperature` (inf if never).

        The reachable temperatures are `temperature + j * step_size`; the best is the nonzero
        offset `j` in the band of smallest `|j|`, or 2 steps (out and back) if only `j = 0` is.
        """
        lo = math.ceil((self.target - self.tolerance - temperature) / self.step_size)
        hi = math.floor((self.target + self.tolerance - temperature) / self.step_size)
        if lo > hi:
            return math.inf
        if lo > 0:
            return lo
        if hi < 0:
            return -hi
        return 1 if (lo <= -1 or hi >= 1) else 2

    def optimal_return(self, max_steps: int = 100) -> float:
        """Exact expected return of the optimal policy, start uniform in `[low, high]`.

        With `k` steps to the band the return is `-(k - 1)` if `k <= max_steps`, else
        `-max_steps` (truncation). `k` is piecewise constant in the start, changing only where
        `start + j * step_size` hits a band edge, so the step function is integrated exactly
        over those breakpoints.
        """
        if max_steps < 1:
            raise ValueError(f"max_steps must be >= 1, got {max_steps}")

        def ret(start: float) -> float:
            k = self.steps_to_band(start)
            return -(k - 1.0) if k <= max_steps else -float(max_steps)

        if self.high == self.low:
            return ret(self.low)
        edges = (self.target - self.tolerance, self.target + self.tolerance)
        js = range(-(max_steps + 2), max_steps + 3)  # offsets beyond matter only via truncation
        points = {e - j * self.step_size for e in edges for j in js}
        grid = sorted({self.low, self.high} | {x for x in points if self.low < x < self.high})
        total = sum((b - a) * ret(0.5 * (a + b)) for a, b in zip(grid[:-1], grid[1:], strict=True))
        return total / (self.high - self.low)
