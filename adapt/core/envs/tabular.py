"""Shared machinery of the tabular envs: dynamics given as a toy_text table ``P``."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import Env
from gymnasium.envs.toy_text.utils import categorical_sample

Table = dict[int, dict[int, list[tuple[float, int, float, bool]]]]


class TabularEnv(Env):
    """An env whose dynamics *are* ``P[s][a] = [(p, s', r, terminated), …]`` and
    ``initial_state_distrib``, as in gymnasium's toy_text envs; subclasses build both.

    ``step`` and ``reset`` sample from them with ``np_random`` only.
    """

    metadata = {"render_modes": []}
    P: Table
    initial_state_distrib: np.ndarray
    s: int = 0

    def step(self, a: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        transitions = self.P[self.s][int(a)]
        i = categorical_sample([t[0] for t in transitions], self.np_random)
        p, s, r, t = transitions[i]
        self.s = s
        # time limits are the `TimeLimit` wrapper's business (`gymnasium.make`)
        return int(s), r, t, False, {"prob": p}

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[int, dict[str, Any]]:
        super().reset(seed=seed)
        self.s = int(categorical_sample(self.initial_state_distrib, self.np_random))
        return self.s, {"prob": 1.0}
