"""Tests of the thesis environments (adapt.core.envs)."""

from __future__ import annotations

import inspect
import itertools
import math
import sys
import warnings
from collections import deque

import gymnasium
import numpy as np
import pytest
from absl import logging as absl_logging
from bsuite.environments import deep_sea  # the test dependency bsuite==0.3.6 (dev extra)
from gymnasium.envs.toy_text.frozen_lake import MAPS, generate_random_map
from gymnasium.utils.env_checker import check_env
from omegaconf import OmegaConf

from adapt.core.envs import (
    DeepSeaEnv,
    DeepSeaThesisCodeEnv,
    RiverSwimEnv,
    TemperatureControlEnv,
    frozenlake_map,
)
from adapt.core.envs.deepsea import BsuiteSolved, bsuite_bad_episodes
from adapt.core.tabular import TabularModel, optimal_return
from adapt.run.config import CONF_DIR

ENV_IDS = [
    "adapt/DeepSea-v0",
    "adapt/DeepSeaThesisCode-v0",
    "adapt/RiverSwim-v0",
    "adapt/TemperatureControl-v0",
]
# (id, kwargs) of envs with random transitions or starts
STOCHASTIC_ENVS = [
    ("FrozenLake-v1", {"is_slippery": True}),
    ("adapt/RiverSwim-v0", {}),
    ("adapt/TemperatureControl-v0", {}),
]
# warnings check_env is expected to give: wrapped env, and the (specified) infinite Box bounds
ALLOWED_WARNINGS = ("different from the unwrapped version", "infinity")

# bsuite imports absl, whose log handler holds the sys.stderr of import time (pytest's capture
# file) and closes it when any later logging.config.dictConfig (Hydra's) shuts handlers down,
# which killed the rest of the test session; point it at the real stderr, which it never closes.
absl_logging.get_absl_handler().python_handler.setStream(sys.__stderr__)


def rollout(env: gymnasium.Env, actions, seed: int) -> list:
    """Play `actions` over as many episodes as they last, seeding only the first reset."""
    obs, _ = env.reset(seed=seed)
    trace = [np.asarray(obs).tolist()]
    for a in actions:
        obs, r, term, trunc, _ = env.step(a)
        trace.append((np.asarray(obs).tolist(), r, term, trunc))
        if term or trunc:
            obs, _ = env.reset()
            trace.append(np.asarray(obs).tolist())
    return trace


def deepsea_return(
    env: DeepSeaEnv | DeepSeaThesisCodeEnv, rights: list[bool]
) -> tuple[float, int, bool]:
    """Play 'right' / 'left' moves; return (return, steps, terminated)."""
    s, _ = env.reset(seed=0)
    n, ret = env.size, 0.0
    for t, right in enumerate(rights):
        row, col = divmod(s, n)
        assert row == t
        a = int(env.action_mapping[row, col]) if right else 1 - int(env.action_mapping[row, col])
        s, r, term, trunc, _ = env.step(a)
        ret += r
        assert not trunc
        if term:
            return ret, t + 1, True
    return ret, len(rights), False


# ---------------------------------------------------------------- API / registration


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("wrapped", [False, True])
def test_check_env(env_id: str, wrapped: bool) -> None:
    env = gymnasium.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env if wrapped else env.unwrapped)
    unexpected = [
        str(w.message) for w in caught if not any(k in str(w.message) for k in ALLOWED_WARNINGS)
    ]
    assert unexpected == []


def test_registration() -> None:
    assert gymnasium.spec("adapt/DeepSea-v0").max_episode_steps is None
    assert gymnasium.spec("adapt/DeepSeaThesisCode-v0").max_episode_steps is None
    env = gymnasium.make("adapt/DeepSeaThesisCode-v0", size=9)
    assert isinstance(env.unwrapped, DeepSeaThesisCodeEnv) and env.unwrapped.size == 9
    assert not isinstance(env.unwrapped, DeepSeaEnv)
    assert gymnasium.spec("adapt/RiverSwim-v0").max_episode_steps == 20
    assert gymnasium.spec("adapt/TemperatureControl-v0").max_episode_steps == 100
    assert isinstance(gymnasium.make("adapt/DeepSea-v0").unwrapped, DeepSeaEnv)
    assert isinstance(gymnasium.make("adapt/RiverSwim-v0").unwrapped, RiverSwimEnv)
    env = gymnasium.make("adapt/TemperatureControl-v0")
    assert isinstance(env.unwrapped, TemperatureControlEnv)


@pytest.mark.parametrize(("env_id", "kwargs"), STOCHASTIC_ENVS, ids=[e for e, _ in STOCHASTIC_ENVS])
def test_determinism_given_seed(env_id: str, kwargs: dict) -> None:
    """On stochastic envs: the same seed gives the same trajectory (also on a fresh env, so no
    global random state is used), a different seed a different one (the seed is used)."""
    env = gymnasium.make(env_id, **kwargs)
    actions = np.random.default_rng(1).integers(0, env.action_space.n, size=300).tolist()
    a = rollout(env, actions, seed=3)
    assert rollout(gymnasium.make(env_id, **kwargs), actions, seed=3) == a
    assert rollout(env, actions, seed=3) == a
    assert rollout(env, actions, seed=4) != a


# ---------------------------------------------------------------- tabular models


def tabular_envs() -> list[gymnasium.Env]:
    return [
        DeepSeaEnv(size=5),
        DeepSeaEnv(size=1),
        DeepSeaEnv(size=4, randomize_actions=False),
        DeepSeaThesisCodeEnv(size=5),
        DeepSeaThesisCodeEnv(size=2),
        DeepSeaThesisCodeEnv(size=6, randomize_actions=True, mapping_seed=1),
        RiverSwimEnv(),
        RiverSwimEnv(n_states=2, p_right=(0.3, 0.7, 0.0)),
    ]


@pytest.mark.parametrize("env", tabular_envs(), ids=lambda e: repr(e))
def test_tabular_model_is_well_formed(env) -> None:
    n_s, n_a = env.observation_space.n, env.action_space.n
    assert sorted(env.P) == list(range(n_s))
    assert env.initial_state_distrib.shape == (n_s,)
    assert env.initial_state_distrib.sum() == pytest.approx(1.0, abs=1e-12)
    for s in range(n_s):
        assert sorted(env.P[s]) == list(range(n_a))
        for a in range(n_a):
            rows = env.P[s][a]
            assert sum(p for p, *_ in rows) == pytest.approx(1.0, abs=1e-12)
            next_states = [s2 for _, s2, _, _ in rows]
            assert len(next_states) == len(set(next_states))  # merged duplicates
            for p, s2, r, term in rows:
                assert p > 0 and 0 <= s2 < n_s
                assert isinstance(r, float) and isinstance(term, bool)


@pytest.mark.parametrize("env", tabular_envs(), ids=lambda e: repr(e))
def test_step_follows_table(env) -> None:
    """Every sampled transition is an entry of P (with that entry's reward/terminated)."""
    rng = np.random.default_rng(0)
    s, _ = env.reset(seed=0)
    assert env.initial_state_distrib[s] > 0
    for _ in range(500):
        a = int(rng.integers(env.action_space.n))
        s2, r, term, trunc, _ = env.step(a)
        assert (s2, r, term) in {(x[1], x[2], x[3]) for x in env.P[s][a]}
        assert not trunc
        s = s2
        if term:
            s, _ = env.reset()


def test_riverswim_empirical_transitions() -> None:
    env = RiverSwimEnv()
    env.reset(seed=123)
    n = 20000
    counts = {1: 0, 2: 0, 3: 0}
    for _ in range(n):
        env.s = 2
        s2, r, term, trunc, _ = env.step(1)
        counts[s2] += 1
        assert r == 0.0 and not term and not trunc
    for s2, p in [(3, 0.35), (2, 0.6), (1, 0.05)]:
        se = math.sqrt(p * (1 - p) / n)
        assert abs(counts[s2] / n - p) < 5 * se, (s2, counts[s2] / n, p)


def test_riverswim_model() -> None:
    env = RiverSwimEnv()
    P = env.P
    assert env.initial_state_distrib.tolist() == [1.0, 0, 0, 0, 0, 0]
    assert P[0][0] == [(1.0, 0, 0.005, False)]
    assert P[3][0] == [(1.0, 2, 0.0, False)]
    assert {s2: p for p, s2, _, _ in P[0][1]} == pytest.approx({1: 0.35, 0: 0.65})
    assert {s2: p for p, s2, _, _ in P[2][1]} == pytest.approx({3: 0.35, 2: 0.6, 1: 0.05})
    assert {s2: p for p, s2, _, _ in P[5][1]} == pytest.approx({5: 0.95, 4: 0.05})
    assert all(r == 1.0 for _, _, r, _ in P[5][1])  # whatever the outcome
    assert all(r == 0.0 for s in range(1, 6) for _, _, r, _ in P[s][0])
    assert all(r == 0.0 for s in range(5) for _, _, r, _ in P[s][1])
    assert not any(t for s in P for a in P[s] for *_, t in P[s][a])


def test_riverswim_truncates_at_20() -> None:
    env = gymnasium.make("adapt/RiverSwim-v0")
    env.reset(seed=0)
    for t in range(1, 21):
        _, _, term, trunc, _ = env.step(1)
        assert not term and trunc == (t == 20)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"n_states": 1},
        {"p_right": (0.5, 0.6, 0.05)},
        {"p_right": (-0.05, 1.0, 0.05)},
        {"p_right": (float("nan"), 0.6, 0.05)},
        {"p_right": (0.5, 0.5)},
    ],
)
def test_riverswim_validation(kwargs) -> None:
    with pytest.raises(ValueError):
        RiverSwimEnv(**kwargs)


# ---------------------------------------------------------------- Deep Sea


@pytest.mark.parametrize("size", [1, 2, 5, 10])
@pytest.mark.parametrize("randomize", [True, False])
def test_deepsea_all_right_is_optimal(size: int, randomize: bool) -> None:
    env = DeepSeaEnv(size=size, randomize_actions=randomize, mapping_seed=7)
    ret, steps, term = deepsea_return(env, [True] * (size + 5))
    assert term and steps == size
    assert ret == pytest.approx(0.99, abs=1e-12)
    assert env.s == (size - 1) * size + size - 1


@pytest.mark.parametrize("size", [1, 2, 3, 6])
def test_deepsea_every_other_sequence_is_worse(size: int) -> None:
    env = DeepSeaEnv(size=size)
    for rights in itertools.product([True, False], repeat=size):
        ret, steps, term = deepsea_return(env, list(rights))
        assert term and steps == size
        if not all(rights):
            assert ret < 0.99 - 1e-9
            assert ret <= 0.0


def test_deepsea_rewards_and_final_observation() -> None:
    env = DeepSeaEnv(size=4, randomize_actions=False)
    assert env.initial_state_distrib.tolist() == [1.0] + [0.0] * 15
    s, _ = env.reset(seed=0)
    assert s == 0
    s, r, term, _, _ = env.step(0)  # left at the wall: clipped, free
    assert (s, r, term) == (4, 0.0, False)
    s, r, term, _, _ = env.step(1)  # right: costs move_cost / N
    assert (s, r, term) == (9, -0.01 / 4, False)
    s, r, term, _, _ = env.step(1)
    assert (s, r, term) == (14, -0.01 / 4, False)
    s, r, term, _, _ = env.step(1)  # ends in the bottom row, column 3, no bonus (was at col 2)
    assert (s, r, term) == (15, -0.01 / 4, True)


def test_deepsea_validation() -> None:
    with pytest.raises(ValueError):
        DeepSeaEnv(size=0)


# (randomize_actions, mapping_seed); bsuite's deep_sea experiment uses mapping_seed 42
BSUITE_MAPPINGS = [(True, 0), (True, 1), (True, 42), (True, 123), (False, 42)]


def bsuite_deep_sea(size: int, randomize_actions: bool, mapping_seed: int) -> deep_sea.DeepSea:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the debug-mode warning of randomize_actions=False
        return deep_sea.DeepSea(
            size=size,
            deterministic=True,
            unscaled_move_cost=0.01,
            randomize_actions=randomize_actions,
            mapping_seed=mapping_seed,
        )


def bsuite_cell(size: int, observation: np.ndarray) -> int | None:
    """Cell index of bsuite's one-hot observation, None for its all-zero terminal one."""
    assert observation.shape == (size, size)
    if not observation.any():
        return None
    assert observation.sum() == 1.0
    return int(np.argmax(observation))


@pytest.mark.parametrize(("randomize", "mapping_seed"), BSUITE_MAPPINGS)
def test_deepsea_equals_bsuite_in_every_cell(randomize: bool, mapping_seed: int) -> None:
    """Every (cell, action) of our table against bsuite's DeepSea stepped from that cell."""
    for size in range(5, 21):
        ours = DeepSeaEnv(size=size, randomize_actions=randomize, mapping_seed=mapping_seed)
        theirs = bsuite_deep_sea(size, randomize, mapping_seed)
        for row, col, action in itertools.product(range(size), range(size), range(2)):
            theirs.reset()
            theirs._row, theirs._column = row, col
            step = theirs.step(action)
            [(p, s2, r, term)] = ours.P[row * size + col][action]
            assert p == 1.0
            assert r == step.reward  # exactly, not approximately
            assert term == step.last()
            if term:
                assert bsuite_cell(size, step.observation) is None
                assert s2 == (size - 1) * size + theirs._column  # ours: the bottom-row cell
            else:
                assert s2 == bsuite_cell(size, step.observation)


@pytest.mark.parametrize(("randomize", "mapping_seed"), BSUITE_MAPPINGS)
def test_deepsea_episodes_equal_bsuite(randomize: bool, mapping_seed: int) -> None:
    """Whole episodes of random actions, our env (reset with varying seeds) against bsuite's."""
    rng = np.random.default_rng(mapping_seed)
    for size in range(5, 21):
        ours = gymnasium.make(
            "adapt/DeepSea-v0", size=size, randomize_actions=randomize, mapping_seed=mapping_seed
        )
        theirs = bsuite_deep_sea(size, randomize, mapping_seed)
        # random actions, plus bsuite's "right" everywhere (finds the bonus)
        episodes = [rng.integers(0, 2, size=size).tolist() for _ in range(20)]
        episodes.append([int(theirs._action_mapping[t, t]) for t in range(size)])
        for episode, actions in enumerate(episodes):
            s, _ = ours.reset(seed=episode)
            first = theirs.reset()
            assert bsuite_cell(size, first.observation) == s == 0
            ret = 0.0
            for t, a in enumerate(actions):
                s, r, term, trunc, _ = ours.step(a)
                step = theirs.step(a)
                assert (r, term, trunc) == (step.reward, step.last(), False)
                ret += r
                if t < size - 1:
                    assert s == bsuite_cell(size, step.observation)
                else:
                    assert term and bsuite_cell(size, step.observation) is None
        assert ret == pytest.approx(0.99, abs=1e-12)  # the last episode went right throughout


def test_deepsea_default_mapping_is_bsuite_experiment() -> None:
    default = inspect.signature(DeepSeaEnv).parameters["mapping_seed"].default
    conf = OmegaConf.load(CONF_DIR / "env" / "deepsea.yaml")
    assert default == conf.env.mapping_seed == 42 and conf.env.randomize_actions is True
    theirs = bsuite_deep_sea(10, True, 42)
    np.testing.assert_array_equal(DeepSeaEnv(size=10).action_mapping, theirs._action_mapping)


# ---------------------------------------------------------------- Deep Sea, thesis code


def thesis_code_optimum(size: int, move_cost: float = 0.01) -> float:
    return 1.0 - (size - 1) * move_cost / size


@pytest.mark.parametrize("size", [2, 3, 5, 9, 10, 30])
@pytest.mark.parametrize("randomize", [False, True])
def test_deepsea_thesis_code_all_right(size: int, randomize: bool) -> None:
    env = DeepSeaThesisCodeEnv(size=size, randomize_actions=randomize, mapping_seed=3)
    ret, steps, term = deepsea_return(env, [True] * (size + 5))
    assert term and steps == size - 1
    assert ret == pytest.approx(thesis_code_optimum(size), abs=1e-12)
    assert env.s == size * size - 1


@pytest.mark.parametrize("size", [2, 3, 4, 6, 9])
@pytest.mark.parametrize("randomize", [False, True])
def test_deepsea_thesis_code_every_other_sequence_is_worse(size: int, randomize: bool) -> None:
    env = DeepSeaThesisCodeEnv(size=size, randomize_actions=randomize)
    for rights in itertools.product([True, False], repeat=size - 1):
        ret, steps, term = deepsea_return(env, list(rights))
        assert term and steps == size - 1
        if not all(rights):
            assert ret <= 0.0 < thesis_code_optimum(size)


@pytest.mark.parametrize("size", [2, 3, 9, 10, 14])
def test_deepsea_thesis_code_optimum_by_dp(size: int) -> None:
    env = gymnasium.make("adapt/DeepSeaThesisCode-v0", size=size)
    model = TabularModel.from_env(env)
    for horizon in (size - 1, 2 * size):  # terminal, so a longer horizon adds nothing
        assert optimal_return(model, horizon) == pytest.approx(thesis_code_optimum(size), abs=1e-9)
    assert optimal_return(model, size - 2) == pytest.approx(0.0, abs=1e-12)  # bonus out of reach


def test_deepsea_thesis_code_table() -> None:
    env = DeepSeaThesisCodeEnv(size=4)
    assert (env.action_mapping == 1).all() and env.move_cost == 0.01
    assert env.initial_state_distrib.tolist() == [1.0] + [0.0] * 15
    s, _ = env.reset(seed=0)
    assert s == 0
    s, r, term, _, _ = env.step(0)  # left at the wall: clipped, free
    assert (s, r, term) == (4, 0.0, False)
    s, r, term, _, _ = env.step(1)  # right costs move_cost / N
    assert (s, r, term) == (9, -0.01 / 4, False)
    s, r, term, _, _ = env.step(1)  # enters the bottom row (column 2): terminated, no bonus
    assert (s, r, term) == (14, -0.01 / 4, True)
    env.reset()
    assert [env.step(1)[:3] for _ in range(3)] == [
        (5, -0.01 / 4, False),
        (10, -0.01 / 4, False),
        (15, 1.0 - 0.01 / 4, True),  # enters the bottom-right cell: +1
    ]
    assert env.P[10][0] == [(1.0, 13, 0.0, True)]  # row 2, column 2, left
    assert env.P[11][1] == [(1.0, 15, 1.0 - 0.01 / 4, True)]  # right at the wall, clipped
    # bottom-row cells, never acted on: the code's step keeps row N - 1 and terminates
    assert env.P[12][0] == [(1.0, 12, 0.0, True)]
    assert env.P[12][1] == [(1.0, 13, -0.01 / 4, True)]
    assert env.P[14][1] == [(1.0, 15, 1.0 - 0.01 / 4, True)]
    assert env.P[15][1] == [(1.0, 15, 1.0 - 0.01 / 4, True)]
    assert env.P[15][0] == [(1.0, 14, 0.0, True)]
    # terminated exactly when the step enters (or stays in) the bottom row
    assert all(env.P[s][a][0][3] == (s >= 8) for s in range(16) for a in (0, 1))


def test_deepsea_thesis_code_mapping_is_bsuite() -> None:
    env = DeepSeaThesisCodeEnv(size=10, randomize_actions=True)
    np.testing.assert_array_equal(env.action_mapping, bsuite_deep_sea(10, True, 42)._action_mapping)
    assert 0 < env.action_mapping.mean() < 1


def test_deepsea_thesis_code_validation() -> None:
    with pytest.raises(ValueError):
        DeepSeaThesisCodeEnv(size=1)


# ---------------------------------------------------------------- Temperature Control


def test_temperature_dynamics_and_rewards() -> None:
    env = TemperatureControlEnv()
    obs, _ = env.reset(seed=0)
    assert obs.shape == (1,) and obs.dtype == np.float32 and 15.0 <= obs[0] <= 30.0
    env.temperature = 21.5
    obs, r, term, trunc, _ = env.step(1)
    assert obs[0] == pytest.approx(21.75) and (r, term, trunc) == (-1.0, False, False)
    obs, r, term, _, _ = env.step(1)
    assert obs[0] == pytest.approx(22.0) and (r, term) == (0.0, True)  # band edge included
    env.temperature = 22.5
    _, r, term, _, _ = env.step(0)
    assert (r, term) == (0.0, True)  # a start inside the band still steps, checked after
    env.temperature = 22.1
    obs, r, term, _, _ = env.step(0)
    assert obs[0] == pytest.approx(21.85) and (r, term) == (-1.0, False)  # left the band
    env.temperature = 24.0
    _, r, term, _, _ = env.step(1)
    assert (r, term) == (-1.0, False)


def test_temperature_start_uniform() -> None:
    env = TemperatureControlEnv()
    starts = np.array([env.reset(seed=k)[0][0] for k in range(2000)])
    assert starts.min() >= 15.0 and starts.max() <= 30.0
    assert abs(starts.mean() - 22.5) < 5 * 15 / math.sqrt(12 * 2000)


def test_temperature_truncates_at_100() -> None:
    env = gymnasium.make("adapt/TemperatureControl-v0")
    env.reset(seed=0)
    env.unwrapped.temperature = 15.0
    for t in range(1, 101):
        _, r, term, trunc, _ = env.step(0)  # away from the band
        assert r == -1.0 and not term and trunc == (t == 100)


def optimal_action(temperature: float, target: float) -> int:
    # toward the target: outside the band this is toward the band, inside it keeps the
    # temperature inside (tolerance >= step_size / 2), so it is optimal for the defaults
    return 1 if temperature < target else 0


def test_temperature_optimal_return_exact() -> None:
    env = TemperatureControlEnv()
    # by hand: from below k = ceil((22 - T) / 0.25) is uniform on 1..28 (same above),
    # return -(k - 1), inside the band the return is 0
    assert env.optimal_return() == pytest.approx(2 * (7 / 15) * -13.5, abs=1e-12)
    assert env.optimal_return() == pytest.approx(-12.6, abs=1e-12)
    assert env.optimal_return(10) > env.optimal_return()  # truncation caps the losses
    # one step: only starts within step_size of the band (or in it, 1.5 of 15) reach it
    assert env.optimal_return(1) == pytest.approx(-13.5 / 15, abs=1e-12)


def test_temperature_optimal_return_vs_monte_carlo() -> None:
    env = gymnasium.make("adapt/TemperatureControl-v0")
    env.reset(seed=2024)
    returns = []
    for _ in range(4000):
        obs, _ = env.reset()
        ret, done = 0.0, False
        while not done:
            obs, r, term, trunc, _ = env.step(optimal_action(float(obs[0]), 22.5))
            ret += r
            done = term or trunc
        returns.append(ret)
    returns = np.array(returns)
    se = returns.std(ddof=1) / math.sqrt(len(returns))
    assert abs(returns.mean() - env.unwrapped.optimal_return()) < 4 * se


def bfs_steps(env: TemperatureControlEnv, start: float, limit: int) -> float:
    """Fewest steps to the band from `start`, by breadth-first search over action sequences."""
    lo, hi = env.target - env.tolerance, env.target + env.tolerance
    frontier, seen = deque([(0, 0)]), {0}
    while frontier:
        j, depth = frontier.popleft()
        if depth >= limit:
            continue
        for dj in (-1, 1):
            x = start + (j + dj) * env.step_size
            if lo <= x <= hi:
                return depth + 1
            if j + dj not in seen:
                seen.add(j + dj)
                frontier.append((j + dj, depth + 1))
    return math.inf


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"tolerance": 0.1}, {"tolerance": 0.1, "step_size": 0.3}, {"low": 22.0, "high": 23.0}],
)
def test_temperature_optimal_return_vs_search(kwargs) -> None:
    """steps_to_band vs. breadth-first search, and optimal_return vs. a midpoint rule on a grid
    fine enough (cells of 0.0125) that every breakpoint is a cell edge, hence exact."""
    env = TemperatureControlEnv(**kwargs)
    max_steps = 30
    n = round((env.high - env.low) / 0.0125)
    starts = env.low + (np.arange(n) + 0.5) * (env.high - env.low) / n
    vals = []
    for x in starts.tolist():
        k = min(bfs_steps(env, x, max_steps), max_steps + 1)
        assert min(env.steps_to_band(x), max_steps + 1) == k
        vals.append(-(k - 1) if k <= max_steps else -max_steps)
    assert env.optimal_return(max_steps) == pytest.approx(np.mean(vals), abs=1e-9)


@pytest.mark.parametrize(
    "kwargs", [{"low": 30.0, "high": 15.0}, {"step_size": 0.0}, {"tolerance": -1.0}]
)
def test_temperature_validation(kwargs) -> None:
    with pytest.raises(ValueError):
        TemperatureControlEnv(**kwargs)


# ---------------------------------------------------------------- FrozenLake maps


def test_frozenlake_map() -> None:
    assert frozenlake_map(4) == MAPS["4x4"] == ["SFFF", "FHFH", "FFFH", "HFFG"]
    assert frozenlake_map(8) == MAPS["8x8"]
    m = frozenlake_map(6)
    assert m == generate_random_map(size=6, p=0.8, seed=0) == frozenlake_map(6)
    assert len(m) == 6 and all(len(row) == 6 for row in m) and m[0][0] == "S" and m[-1][-1] == "G"
    frozenlake_map(4).append("XXXX")
    assert frozenlake_map(4) == MAPS["4x4"] and len(MAPS["4x4"]) == 4
    with pytest.raises(ValueError):
        frozenlake_map(1)


@pytest.mark.parametrize("size", [5, 10, 17])
def test_bsuite_bad_episodes_equal_bsuite_counter(size: int) -> None:
    """Our bad-episode rule from returns (adapt.core.envs.deepsea.bsuite_bad_episodes) against
    bsuite's own ``total_bad_episodes``, on the same actions in our env and in bsuite's:
    random episodes, biased towards "right" so that good ones occur."""
    rng = np.random.default_rng(size)
    ours = DeepSeaEnv(size=size)
    theirs = bsuite_deep_sea(size, True, 42)
    returns, counter = [], []
    for episode in range(300):
        p_right = 1.0 if episode % 3 == 0 else rng.uniform(0.5, 1.0)
        s, _ = ours.reset(seed=episode)
        theirs.reset()
        total, done = 0.0, False
        while not done:
            row, col = divmod(s, size)
            right = rng.random() < p_right
            action = (
                int(ours.action_mapping[row, col])
                if right
                else 1 - int(ours.action_mapping[row, col])
            )
            s, r, done, _, _ = ours.step(action)
            theirs.step(action)
            total += r
        returns.append(total)
        counter.append(theirs.bsuite_info()["total_bad_episodes"])
    ours_total = np.cumsum(bsuite_bad_episodes(np.array(returns)))
    assert 0 < ours_total[-1] < len(returns)  # both kinds of episode occurred
    np.testing.assert_array_equal(ours_total, counter)


def test_bsuite_solved_criterion() -> None:
    """bsuite's 0.9 running bad fraction: 49 bad then good episodes cross it at episode 55."""
    solved = BsuiteSolved()
    returns = [0.0] * 49 + [0.99] * 5
    assert not solved(returns)  # 49/54 = 0.907
    assert solved(returns + [0.99])  # 49/55 = 0.891
    assert not solved([])


@pytest.mark.parametrize(
    "name", sorted(p.stem for p in (CONF_DIR / "env").glob("*.yaml") if p.stem != "gym")
)
def test_every_env_config_makes_its_env(name: str) -> None:
    """Each ``env=<name>`` config, composed as a run composes it, builds its env with the
    config's keyword arguments (River Swim's once named arguments its env no longer took), and
    the env passes gymnasium's checker."""
    from hydra.utils import instantiate

    from tests.helpers import compose_train

    cfg = compose_train(f"env={name}")
    env = instantiate(cfg.env)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()
