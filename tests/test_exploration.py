"""The exploration terms (adapt.core.exploration) against hand values, a learning test on Deep Sea,
and bsuite's deep_sea scoring (pipelines/bsuite.py) on synthetic logs whose answer is known."""

from __future__ import annotations

import math
from functools import partial

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
import torch

import adapt.core.envs  # noqa: F401
from adapt.core.algorithms.adapt import ADAPT
from adapt.core.algorithms.base import TrainingCallback, natural_ascend
from adapt.core.algorithms.counting import Counting
from adapt.core.envs.deepsea import BsuiteSolved
from adapt.core.exploration import (
    Bonus,
    NoExploration,
    Posterior,
    count_bonus,
    dirichlet_rows,
    elliptical_bonus,
    gaussian_rewards,
    gaussian_weights,
)
from adapt.core.features.onehot import OneHotFeatures
from adapt.core.objectives import TabularReturn
from adapt.core.policies import SoftmaxPolicy
from adapt.core.tabular import TabularModel, TransitionCounts, optimal_return, policy_return
from pipelines import bsuite
from pipelines.bsuite import bsuite_log, bsuite_logs, scores, solutions
from pipelines.episodes import compact, expand, mlflow_episodes, read_episodes
from tests.helpers import compose_train, one_state_bandit


def test_count_bonus_hand_values() -> None:
    """β(n+1)^-½ for visited pairs, β/(1-γ) for unvisited: β = 0.1, γ = 0.99."""
    np.testing.assert_allclose(
        count_bonus(np.array([0.0, 3.0, 8.0]), 0.1, 0.99), [10.0, 0.05, 0.1 / 3], rtol=1e-12
    )


def test_elliptical_bonus_hand_values() -> None:
    """β·sqrt(φᵀC⁻¹φ), C = diag(2, 4): φ = (1, 0) → β·sqrt(1/2); φ = (1, 1) → β·sqrt(3/4)."""
    c = torch.tensor([[2.0, 0.0], [0.0, 4.0]], dtype=torch.float64)
    phi = torch.tensor([[1.0, 0.0], [1.0, 1.0]], dtype=torch.float64)
    np.testing.assert_allclose(
        elliptical_bonus(phi, c, 0.2).numpy(), [0.2 * math.sqrt(0.5), 0.2 * math.sqrt(0.75)]
    )


def test_elliptical_bonus_is_count_bonus_for_one_hot() -> None:
    """One-hot features: C_λ = diag(n + λ), so the bonus is β/sqrt(n(s,a) + λ)."""
    n = torch.tensor([0.0, 1.0, 5.0], dtype=torch.float64)
    ridge = 0.5
    bonus = elliptical_bonus(torch.eye(3, dtype=torch.float64), torch.diag(n + ridge), 0.3)
    np.testing.assert_allclose(bonus.numpy(), 0.3 / np.sqrt(n.numpy() + ridge))


def _counts() -> TransitionCounts:
    """State 0, action 0 visited 4 times: to state 1 twice, to state 2 once, terminal once;
    action 1 visited twice, both to state 1. Rewards 2.0 (sum, action 0) and 1.0 (action 1)."""
    return TransitionCounts(
        n_states=3,
        n_actions=2,
        sa=np.array([0, 0, 1]),
        next_state=np.array([1, 2, 1]),
        count=np.array([2.0, 1.0, 2.0]),
        n_sa=np.array([4.0, 2.0, 0, 0, 0, 0]),
        reward_sum=np.array([2.0, 1.0, 0, 0, 0, 0]),
        start_counts=np.array([6.0, 0, 0]),
    )


def test_dirichlet_rows_mean_and_terminal_share() -> None:
    """E[P̃(s'|s,a)] = (N(s,a,s') + α)/Σ(N + α) times the continuation share 3/4 (one of the four
    visits of (0, 0) terminated); a pair with one next state keeps all of it (share 1)."""
    counts = _counts()
    rng = np.random.default_rng(0)
    draws = np.array([dirichlet_rows(counts, 1.0, rng) for _ in range(20000)])
    np.testing.assert_allclose(draws[:, 2], 1.0)
    np.testing.assert_allclose(draws[:, :2].sum(axis=1), 0.75)
    np.testing.assert_allclose(draws[:, 0].mean(), 0.75 * 3 / 5, atol=5e-3)  # (2+1)/(2+1+1+1)


def test_gaussian_rewards_variance() -> None:
    """r̃ ~ N(r̂, σ²/(n+1)): n = 3, σ = 2 → variance 1."""
    rng = np.random.default_rng(1)
    draws = gaussian_rewards(np.full(40000, 0.5), np.full(40000, 3.0), 2.0, rng)
    assert abs(draws.mean() - 0.5) < 0.02
    assert abs(draws.var() - 1.0) < 0.03


def test_gaussian_weights_covariance() -> None:
    """w̃ ~ N(ŵ, σ²C⁻¹): the sample covariance of many draws against σ²C⁻¹ for a 2x2 C."""
    c = torch.tensor([[2.0, 0.5], [0.5, 1.0]], dtype=torch.float64)
    mean = torch.tensor([1.0, -1.0], dtype=torch.float64)
    generator = torch.Generator().manual_seed(0)
    draws = torch.stack([gaussian_weights(mean, c, 0.5, generator) for _ in range(20000)])
    expected = 0.25 * torch.linalg.inv(c)
    np.testing.assert_allclose(draws.mean(0).numpy(), mean.numpy(), atol=0.01)
    np.testing.assert_allclose(np.cov(draws.numpy().T), expected.numpy(), atol=0.005)


def test_bonus_and_posterior_change_the_tabular_model() -> None:
    counts = _counts()
    model = TabularModel.from_counts(counts)
    boosted = Bonus(0.1).tabular(model, counts, 0.9)
    np.testing.assert_allclose(
        boosted.reward - model.reward,
        [[0.1 / math.sqrt(5), 0.1 / math.sqrt(3)], [1.0, 1.0], [1.0, 1.0]],
    )
    assert NoExploration().tabular(model, counts, 0.9) is model
    drawn = Posterior(scale=0.0).tabular(model, counts, 0.9)  # σ = 0: rewards unchanged
    np.testing.assert_allclose(drawn.reward, model.reward)
    np.testing.assert_allclose(drawn.prob[2], 1.0)  # the single next state of (0, 1)


class _Returns(TrainingCallback):
    def __init__(self) -> None:
        self.returns: list[float] = []

    def on_episodes(self, step: int, returns: list[float]) -> None:
        self.returns.extend(returns)


def _deep_sea_run(algorithm, exploration, size: int, episodes: int, seed: int, **kwargs):
    """The experiment=bsuite_deep_sea_counting_bonus settings: batches of 10 episodes, 10 epochs
    of Adam (lr 0.3, eps 1e-30) from a fresh optimizer state every batch (or natural steps)."""
    torch.manual_seed(seed)
    env = gym.make("adapt/DeepSea-v0", size=size)
    features = OneHotFeatures(env.observation_space, env.action_space)
    agent = algorithm(
        env,
        features,
        partial(torch.optim.Adam, lr=0.3, eps=1e-30),
        batch_size=10 * size,
        epochs=10,
        gamma=0.99,
        temperature=1.0,
        seed=seed,
        exploration=exploration,
        reset_optimizer=True,
        **kwargs,
    )
    callback = _Returns()
    agent.learn(episodes * size, callback)
    model = TabularModel.from_env(env)
    greedy = agent.action_probabilities(np.arange(model.n_states)).argmax(axis=1)
    final = policy_return(model, size, np.eye(2)[greedy])
    return callback.returns, final, optimal_return(model, size)


@pytest.mark.parametrize(
    ("algorithm", "seed", "size", "kwargs"),
    [
        (Counting, 0, 8, {}),
        (ADAPT, 1, 8, {}),
        (Counting, 2, 10, {"natural_step": 1.0}),
        (ADAPT, 2, 10, {"natural_step": 1.0}),
    ],
    ids=["counting", "adapt", "counting-natural", "adapt-natural"],
)
def test_explorer_solves_deep_sea_and_none_does_not(algorithm, seed, size, kwargs) -> None:
    """N = 8 (10 with natural steps), 300 episodes: with the bonus, bsuite's criterion is met and
    the final greedy policy is optimal (return ≥ 0.99 of the optimum 0.99); without it, neither
    (a random policy finds the +1 in 1 of 2^N episodes)."""
    returns, final, optimum = _deep_sea_run(algorithm, Bonus(0.005), size, 300, seed, **kwargs)
    assert BsuiteSolved()(returns)
    assert final >= 0.99 * optimum
    returns, final, optimum = _deep_sea_run(algorithm, NoExploration(), size, 300, seed, **kwargs)
    assert not BsuiteSolved()(returns)
    assert final < 0.5 * optimum


def test_a_natural_step_moves_every_logit_by_eta_times_its_advantage() -> None:
    """A one-state bandit, rewards (1, 0), uniform start: A = (0.5, −0.5), so η = 0.4 at τ = 2
    moves θ by η·τ·A = (0.4, −0.4) and π to softmax(0.2, −0.2); J before the step is 0.5."""
    model = one_state_bandit()
    features = OneHotFeatures(gym.spaces.Discrete(1), gym.spaces.Discrete(2))
    policy = SoftmaxPolicy(features, temperature=2.0)
    value = natural_ascend(policy, TabularReturn(model, 0.9), 0.4)
    assert value == pytest.approx(0.5)
    np.testing.assert_allclose(policy.theta.detach().numpy(), [0.4, -0.4])
    np.testing.assert_allclose(
        policy.table().detach().numpy()[0], np.exp([0.2, -0.2]) / np.exp([0.2, -0.2]).sum()
    )


def _one_natural_step(algorithm, seed: int, **kwargs) -> tuple[np.ndarray, TransitionCounts]:
    """One batch of 20 episodes of Deep Sea N = 6 under the uniform initial policy (the same
    transitions for the same seed), its model with the count bonus, one natural step (η = 3,
    τ = 0.5): the logits after it and the counts of the data."""
    torch.manual_seed(seed)
    env = gym.make("adapt/DeepSea-v0", size=6)
    features = OneHotFeatures(env.observation_space, env.action_space)
    agent = algorithm(
        env, features, partial(torch.optim.Adam, lr=0.3), batch_size=120, epochs=1, gamma=0.99,
        temperature=0.5, seed=seed, exploration=Bonus(0.005), natural_step=3.0, **kwargs,
    )
    agent.learn(120)
    return agent.policy.theta.detach().numpy().copy(), agent.dataset.counts()


def test_adapts_natural_step_is_countings_as_the_ridge_vanishes() -> None:
    """Same data, same initial policy: ADAPT's natural step (ridge fit, consistent J) moves the
    logits as Counting's does (α = 0) up to O(λ): denominators N(s, a) + λ against N(s, a).
    The largest gap is below λ at every λ (measured: 0.18·λ at λ = 1e-2, 1e-4, 1e-8), so it
    shrinks with λ; at λ = 0.01 it is visible (> 1e-4: ADAPT's own model, not Counting's)."""
    counting, counts = _one_natural_step(Counting, seed=3)
    assert np.abs(counting).max() > 0.01  # the step moved the logits
    gaps = []
    for ridge in (1e-2, 1e-4, 1e-8):
        theta, adapt_counts = _one_natural_step(ADAPT, seed=3, ridge=ridge)
        np.testing.assert_array_equal(adapt_counts.n_sa, counts.n_sa)  # the same data
        np.testing.assert_array_equal(adapt_counts.count, counts.count)
        gaps.append(np.abs(theta - counting).max())
        assert gaps[-1] < ridge
    assert gaps[0] > 1e-4 and gaps[0] > gaps[1] > gaps[2]


@pytest.mark.parametrize(
    "kwargs",
    [
        {"objective": "printed"},
        {"features": "dense"},
        {"features": "rff"},
    ],
    ids=["printed", "dense", "rff"],
)
def test_adapts_natural_step_takes_the_consistent_tabular_fit_only(kwargs) -> None:
    """The natural step is the advantages of a tabular model: the printed J, the dense K×K fit
    and RFF features have none; each combination is refused by one line naming the fix."""
    from adapt.core.features.rff import RandomFourierFeatures

    env = gym.make("adapt/DeepSea-v0", size=4)
    features = {
        "dense": OneHotFeatures(env.observation_space, env.action_space, dense=True),
        "rff": RandomFourierFeatures(env.observation_space, env.action_space, 8),
    }.get(kwargs.pop("features", None), OneHotFeatures(env.observation_space, env.action_space))
    with pytest.raises(ValueError, match=r"algorithm.natural_step needs algorithm.objective="
                       r"consistent with features=onehot \(features.dense=false\)") as error:
        ADAPT(env, features, partial(torch.optim.Adam), batch_size=4, epochs=1, gamma=0.9,
              temperature=1.0, natural_step=1.0, **kwargs)
    assert "\n" not in str(error.value)


class _Batches(TrainingCallback):
    """What the agent reports per batch: the returns of its episodes, its checkpoints (with the
    logits of ``policy`` there), its objective values."""

    def __init__(self, policy: SoftmaxPolicy) -> None:
        self.policy = policy
        self.episodes: list[tuple[int, int]] = []  # (step, episodes that ended)
        self.checkpoints: list[int] = []
        self.thetas: list[np.ndarray] = []
        self.objectives = 0

    def on_episodes(self, step: int, returns: list[float]) -> None:
        self.episodes.append((step, len(returns)))

    def on_checkpoint(self, step: int, final: bool = False) -> None:
        self.checkpoints.append(step)
        self.thetas.append(self.policy.theta.detach().numpy().copy())

    def on_objective(self, value: float) -> None:
        self.objectives += 1


class _FitsRecorded(ADAPT):
    """ADAPT that records the episodes and transitions of each model it fits."""

    def fit(self, dataset):
        counts = dataset.counts()
        self.fitted_on = [*getattr(self, "fitted_on", []), (counts.start_counts.sum(),
                                                            counts.n_sa.sum())]
        return super().fit(dataset)


def test_per_episode_updates_refit_on_every_episode_so_far() -> None:
    """Deep Sea N = 6, whose episodes all last N steps, with ``batch_size = N``: 30 batches of
    one episode each, each followed by a fit on all k episodes so far (k·N transitions) and
    ``epochs`` natural steps; the policy moves after every episode."""
    size, episodes, epochs = 6, 30, 2
    env = gym.make("adapt/DeepSea-v0", size=size)
    features = OneHotFeatures(env.observation_space, env.action_space)
    agent = _FitsRecorded(
        env, features, partial(torch.optim.Adam), batch_size=size, epochs=epochs, gamma=0.99,
        temperature=1.0, seed=0, exploration=Bonus(0.005), natural_step=1.0,
    )
    callback = _Batches(agent.policy)
    agent.learn(episodes * size, callback)
    steps = [size * k for k in range(1, episodes + 1)]
    assert agent.num_batches == episodes and agent.num_timesteps == episodes * size
    assert callback.episodes == [(step, 1) for step in steps]
    assert callback.checkpoints == steps
    assert callback.objectives == episodes * epochs
    assert agent.fitted_on == [(k, k * size) for k in range(1, episodes + 1)]
    thetas = callback.thetas
    assert all(np.abs(b - a).max() > 0 for a, b in zip(thetas, thetas[1:], strict=False))


def test_bsuite_scoring_on_synthetic_logs() -> None:
    """bsuite's find_solution/score through pipelines.bsuite: size 10 solved at episode 55
    (49 bad episodes, then good ones: 49/55 < 0.9), size 12 never solved (its last episode,
    2,000), size 14 solved at episode 16,400 (after bsuite's 10,000-episode cut: unsolved);
    score 1/3."""
    logs = pd.concat(
        [
            bsuite_log([0.0] * 49 + [0.99] * 100, 10, agent="x", seed=0),
            bsuite_log([0.0] * 2000, 12, agent="x", seed=0),
            bsuite_log([0.0] * 14760 + [0.99] * 2000, 14, agent="x", seed=0),
        ]
    )
    found = solutions(logs).set_index("size")
    assert found.loc[10, "episode"] == 55 and bool(found.loc[10, "solved"])
    assert found.loc[12, "episode"] == 2000 and not bool(found.loc[12, "solved"])
    assert not bool(found.loc[14, "solved"])
    scored = scores(logs)
    assert scored["score"].tolist() == pytest.approx([1 / 3])


def test_bsuite_scoring_leaves_matplotlibs_style_alone() -> None:
    """Importing bsuite's analysis sets plotnine's ggplot rcParams globally; scoring must not
    change how this process draws its figures afterwards."""
    import matplotlib

    before = {k: str(v) for k, v in matplotlib.rcParams.items()}
    scores(bsuite_log([0.0] * 20, 10, agent="x", seed=0))
    after = {k: str(v) for k, v in matplotlib.rcParams.items()}
    assert [k for k in before if before[k] != after[k]] == []


def test_mlflow_runs_become_one_episode_table_and_bsuite_logs(tmp_path) -> None:
    """Of two finished runs of one agent, seed and size the newest counts; sweep parents and
    unfinished runs are left out; bsuite's log of the table solves where the returns do."""

    def run(run_id, status="FINISHED", seed="0", **tags):
        return {
            "run_id": run_id,
            "status": status,
            "tags": {"label": "x", **tags},
            "params": {"seed": seed, "n": "10"},
            "start_time": 0,
            "end_time": 2500,
        }

    returns = {"old": [0.0] * 30, "new": [0.0] * 49 + [0.99] * 100, "s1": [0.0] * 20}

    def download(run_id):
        path = tmp_path / f"{run_id}.csv"
        pd.DataFrame({"return": returns[run_id]}).to_csv(path, index=False)
        return path

    runs = [
        run("old"),
        run("new"),
        run("s1", seed="1"),
        run("parent", **{"sweep.role": "p"}),
        run("dead", status="KILLED"),
    ]
    table = mlflow_episodes(runs, download)
    assert list(table.columns) == ["agent", "seed", "size", "episode", "return", "wall_seconds"]
    assert table.groupby("seed").size().to_dict() == {0: 149, 1: 20}
    assert (table["wall_seconds"] == 2.5).all()
    found = solutions(bsuite_logs(table).drop(columns="wall_seconds"))
    assert found.set_index("seed")["solved"].to_dict() == {0: True, 1: False}


def test_episode_tables_are_run_length_encoded_losslessly(tmp_path) -> None:
    """Two runs, by hand: a row wherever the run or the return changes (a return equal across
    the boundary of two runs still starts a row); expanding gives back every episode."""
    table = pd.DataFrame(
        {
            "agent": ["a"] * 7,
            "seed": [0, 0, 0, 0, 1, 1, 1],
            "size": 10,
            "episode": [1, 2, 3, 4, 1, 2, 3],
            "return": [-0.003, 0.0, 0.0, 0.99, 0.99, 0.99, -0.001],
            "wall_seconds": [2.0] * 4 + [3.0] * 3,
        }
    )
    rows = compact(table.sample(frac=1.0, random_state=0))  # any row order
    assert rows[["seed", "episode", "episodes", "return"]].values.tolist() == [
        [0, 1, 1, -0.003],
        [0, 2, 2, 0.0],
        [0, 4, 1, 0.99],
        [1, 1, 2, 0.99],
        [1, 3, 1, -0.001],
    ]
    pd.testing.assert_frame_equal(expand(rows), table)
    rows.to_csv(tmp_path / "t.csv.gz", index=False)
    pd.testing.assert_frame_equal(read_episodes(tmp_path / "t.csv.gz"), table)
    table.to_csv(tmp_path / "long.csv", index=False)  # rlberry's tables: one row per episode
    pd.testing.assert_frame_equal(read_episodes(tmp_path / "long.csv"), table)


def test_bsuite_scores_committed_tables_and_names_a_missing_one(tmp_path) -> None:
    """Scoring reads episode tables only; a missing table is a one-line error before any work."""
    episodes = pd.DataFrame(
        {
            "agent": "x",
            "seed": 0,
            "size": 10,
            "episode": range(1, 150),
            "return": [0.0] * 49 + [0.99] * 100,
            "wall_seconds": 1.0,
        }
    )
    compact(episodes).to_csv(tmp_path / "x.csv.gz", index=False)
    found = bsuite.export([tmp_path / "x.csv.gz"], tmp_path / "out")
    assert found["solutions"][["size", "episode", "solved"]].values.tolist() == [[10, 55, True]]
    assert (tmp_path / "out" / "scores.csv").is_file()
    with pytest.raises(SystemExit, match="no such episode table: .*missing.csv.gz"):
        bsuite.main([str(tmp_path / "x.csv.gz"), str(tmp_path / "missing.csv.gz")])


def test_a_table_cut_short_is_a_censored_agent_of_its_own(tmp_path) -> None:
    """By hand: agent x ran N = 10 with the whole budget (unsolved at 10,000) in one table and,
    in another, N = 12 cut at 30 episodes (unsolved) and N = 14 (solved at 55 before the cut):
    the second table's runs are x@30; r@40 (rlberry's --budget) keeps its name."""

    def table(name, agent, runs):
        rows = [
            pd.DataFrame(
                {
                    "agent": agent,
                    "seed": 0,
                    "size": n,
                    "episode": range(1, len(r) + 1),
                    "return": r,
                    "wall_seconds": 1.0,
                }
            )
            for n, r in runs
        ]
        compact(pd.concat(rows, ignore_index=True)).to_csv(tmp_path / name, index=False)
        return tmp_path / name

    tables = [
        table("whole.csv.gz", "x", [(10, [0.0] * 10_000)]),
        table("cut.csv.gz", "x", [(12, [0.0] * 30), (14, [0.0] * 49 + [0.99] * 10)]),
        table("peer.csv.gz", "r@40", [(10, [0.0] * 40)]),
    ]
    found = bsuite.export(tables, tmp_path / "out")
    columns = ["agent", "size", "episode", "solved", "finished"]
    assert found["solutions"][columns].values.tolist() == [
        ["r@40", 10, 40, False, False],
        ["x", 10, 10_000, False, True],
        ["x@30", 12, 30, False, False],
        ["x@30", 14, 55, True, True],
    ]
    assert found["scores"].set_index("agent")["sizes"].to_dict() == {"r@40": 1, "x": 1, "x@30": 2}


def test_a_size_outside_bsuites_sweep_is_found_but_not_scored(tmp_path) -> None:
    """By hand: x solves N = 10 at episode 55 and not N = 100 in 10,000 episodes. N = 100 is not
    in bsuite's sweep (10, ..., 50): its run goes to solutions_unscored.csv, and x's score is
    bsuite's over N = 10 alone (1.0 of 1 size, not 0.5 of 2)."""
    rows = [
        pd.DataFrame(
            {
                "agent": "x",
                "seed": 0,
                "size": n,
                "episode": range(1, len(r) + 1),
                "return": r,
                "wall_seconds": 1.0,
            }
        )
        for n, r in [(10, [0.0] * 49 + [0.99] * 10), (100, [0.0] * 10_000)]
    ]
    compact(pd.concat(rows, ignore_index=True)).to_csv(tmp_path / "x.csv.gz", index=False)
    found = bsuite.export([tmp_path / "x.csv.gz"], tmp_path / "out")
    columns = ["agent", "size", "episode", "solved", "finished"]
    assert found["solutions"][columns].values.tolist() == [["x", 10, 55, True, True]]
    assert found["unscored"][columns].values.tolist() == [["x", 100, 10_000, False, True]]
    assert found["scores"][["agent", "score", "sizes"]].values.tolist() == [["x", 1.0, 1]]
    on_disk = pd.read_csv(tmp_path / "out" / "solutions_unscored.csv")
    assert on_disk[columns].values.tolist() == [["x", 100, 10_000, False, True]]
    assert bsuite.sweep_sizes() == set(range(10, 51, 2))


@pytest.mark.parametrize("preset", ["bsuite_deep_sea_counting", "bsuite_deep_sea_adapt"])
def test_a_bsuite_group_run_becomes_its_committed_episode_table(preset, tmp_path) -> None:
    """The group's preset runs its agent without exploration in an MLflow experiment of its own;
    ``pipelines.episodes`` writes that experiment's training episodes, every one of them (N = 4,
    60 episodes), and an experiment without runs is a one-line error."""
    from adapt.run import cli as train
    from pipelines import episodes

    cfg = compose_train(f"experiment={preset}", "n=4", "seed=3", "total_timesteps=240")
    assert cfg.experiment_name == preset
    assert cfg.algorithm.exploration._target_ == "adapt.core.exploration.NoExploration"
    train.run(cfg)
    out = tmp_path / "episodes.csv.gz"
    assert episodes.main([preset, "--out", str(out)]) == 0
    table = read_episodes(out)
    agent = "adapt-consistent" if preset.endswith("adapt") else "counting"
    assert table[["agent", "seed", "size"]].drop_duplicates().values.tolist() == [[agent, 3, 4]]
    assert table["episode"].tolist() == list(range(1, 61))
    # nothing beside the table: results/episodes/ is the bsuite stage's dependency, whose hash a
    # leftover download folder would change on this machine only
    assert not (tmp_path / "artifacts").exists()
    with pytest.raises(SystemExit, match="no-such-group: no finished runs"):
        episodes.main(["no-such-group", "--out", str(tmp_path / "none.csv.gz")])


def test_a_censored_peer_is_a_lower_bound_in_its_agents_column() -> None:
    """By hand: UCBVI ran N = 10, 12 at full budget and N = 12, 14 cut at 1,000 episodes; ours
    solved everywhere. N = 12 keeps the whole-budget run; at N = 14 the cut run (unsolved at
    1,000) says only ">1000", which our 300 beats; at N = 10 UCBVI's 200 beats our 250."""
    from pipelines import beyond

    rows = [("counting-bonus-natural", 0, n, e, True) for n, e in ((10, 250), (12, 90), (14, 300))]
    rows += [
        ("rlberry-ucbvi", 0, 10, 200, True),
        ("rlberry-ucbvi", 0, 12, 740, True),
        ("rlberry-ucbvi@1000", 0, 12, 1000, False),
        ("rlberry-ucbvi@1000", 0, 14, 1000, False),
    ]
    found = pd.DataFrame(rows, columns=["agent", "seed", "size", "episode", "solved"])
    found["wall_seconds"] = 1.0
    assert beyond.censored_at("rlberry-ucbvi@1000") == 1000
    assert beyond.censored_at("rlberry-ucbvi") is None
    assert beyond.title("rlberry-ucbvi@1000") == "UCBVI (rlberry-scool), cut at 1,000 episodes"
    order = ["counting-bonus-natural", "rlberry-ucbvi", "rlberry-ucbvi@1000", "z"]
    assert beyond.agent_order(order[::-1]) == order
    table = beyond.per_size(found)
    assert table["UCBVI (rlberry-scool)"].to_dict() == {
        10: "200",
        12: "740",
        14: ">1000 (0/1, cut at 1,000)",
    }
    assert beyond.versus(found, "counting-bonus-natural", "rlberry-ucbvi") == {
        "no worse": [12, 14],
        "worse": [10],
        "undecided": [],
    }
    (line,) = beyond.versus_lines(found)
    assert "no worse at 2 sizes (12, 14); worse at 10; undecided at none" in line
    assert "cut at 1,000 episodes where it has no whole-budget run" in line


def test_the_bsuite_deep_sea_preset_solves_deep_sea_within_3n_episodes() -> None:
    """experiment=bsuite_deep_sea (its best explorer, ADAPT: ridge fit, consistent J, count bonus,
    natural steps, an update after every episode; benchmarks/exploration.md, phase 6) at N = 8, a
    size bsuite does not score, seed 0: bsuite's find_solution meets its criterion within 3·N = 24
    episodes, the run stops there (the preset's stop), and the greedy policy's exact return is the
    optimum 0.99."""
    from adapt.run.build import build

    cfg = compose_train("experiment=bsuite_deep_sea", "n=8", "seed=0")
    assert cfg.algorithm._target_ == "adapt.core.algorithms.adapt.ADAPT"
    assert cfg.algorithm.objective == "consistent" and cfg.algorithm.batch_size == 8
    assert cfg.algorithm.exploration._target_ == "adapt.core.exploration.Bonus"
    run = build(cfg)
    monitor = run.learn(run.monitor(lambda key, value, step: None))
    returns = monitor.episode_returns
    (found,) = solutions(bsuite_log(returns, 8, agent="x", seed=0)).itertuples()
    assert found.solved and found.episode <= 3 * 8
    assert len(returns) == found.episode  # stopped once solved
    assert run.evaluator.optimal_return == pytest.approx(0.99)
    assert monitor.history[-1]["eval/exact_return"] == pytest.approx(0.99)


def test_the_adapt_natural_groups_run_one_explorer() -> None:
    """ADAPT's N = 100 group runs the explorer of its bsuite-sizes group (their shared base), at
    N = 100 only; and bsuite's stochastic presets keep that base's ADAPT settings but their own
    step (phase 8 of benchmarks/exploration.md)."""
    from omegaconf import OmegaConf

    def plain(*overrides: str) -> dict:
        cfg = OmegaConf.to_container(compose_train(*overrides), resolve=True)
        cfg.pop("experiment_name"), cfg.pop("pipeline")  # the pipeline block is not run config
        return cfg

    assert plain("experiment=bsuite_deep_sea_n100") == plain("experiment=bsuite_deep_sea", "n=100")
    stochastic = compose_train("experiment=bsuite_deep_sea_stochastic_adapt", "n=12")
    assert stochastic.algorithm._target_ == "adapt.core.algorithms.adapt.ADAPT"
    assert (stochastic.algorithm.natural_step, stochastic.algorithm.batch_size) == (10, 12)
    assert stochastic.env.deterministic is False and stochastic.eval.stop_when.threshold == 0.8
    counting = compose_train("experiment=bsuite_deep_sea_stochastic", "n=12")
    assert counting.algorithm._target_ == "adapt.core.algorithms.counting.Counting"
    assert (counting.algorithm.natural_step, counting.algorithm.batch_size) == (10, 12)
