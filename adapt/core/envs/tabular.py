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

    Two optional (|S|, |A|) tables complete the model, for what a table of expected rewards
    cannot say (``None``: there is none, and ``step`` draws and reports nothing more):

    - ``reward_noise_std[s, a]``: ``step`` adds N(0, std²) noise to the reward of acting ``a``
      in ``s`` (``P`` holds the expected reward);
    - ``bad_actions[s, a]``: taking ``a`` in ``s`` makes the episode *bad* (bsuite's bad
      episodes); every ``step`` reports ``info["bad_episode"]``, whether the episode is bad so far.

    ``step`` and ``reset`` sample with ``np_random`` only. The table collector
    (``adapt.core.data.TabularVectorCollector``) reads all of them.
    """

    metadata = {"render_modes": []}
    P: Table
    initial_state_distrib: np.ndarray
    reward_noise_std: np.ndarray | None = None
    bad_actions: np.ndarray | None = None
    s: int = 0
    _bad: bool = False

    def step(self, a: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        state, a = self.s, int(a)
        transitions = self.P[state][a]
        i = categorical_sample([t[0] for t in transitions], self.np_random)
        p, s, r, t = transitions[i]
        self.s = s
        info: dict[str, Any] = {"prob": p}
        if self.reward_noise_std is not None and self.reward_noise_std[state, a] > 0:
            r = r + float(self.reward_noise_std[state, a]) * float(self.np_random.standard_normal())
        if self.bad_actions is not None:
            self._bad = self._bad or bool(self.bad_actions[state, a])
            info["bad_episode"] = self._bad
        # time limits are the `TimeLimit` wrapper's business (`gymnasium.make`)
        return int(s), r, t, False, info

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[int, dict[str, Any]]:
        super().reset(seed=seed)
        self.s = int(categorical_sample(self.initial_state_distrib, self.np_random))
        self._bad = False
        return self.s, {"prob": 1.0}
