"""Baselines: tabular REINFORCE (squaremax) and the stable-baselines3 PPO/A2C wrapper."""

from __future__ import annotations

import itertools
from functools import partial

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

from adapt.core.algorithms.base import Agent, NumericalError, TrainingCallback
from adapt.core.algorithms.reinforce import Reinforce, discounted_returns
from adapt.core.algorithms.sb3 import StableBaselinesAgent
from adapt.core.data import Transitions
from adapt.core.tabular import TabularModel, optimal_return, policy_return

torch.set_num_threads(1)


class Bandit(gym.Env):
    """One state, one step per episode, deterministic reward ``rewards[a]``."""

    observation_space = gym.spaces.Discrete(1)

    def __init__(self, rewards=(0.0, 1.0)) -> None:
        self.rewards = rewards
        self.action_space = gym.spaces.Discrete(len(rewards))

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        return 0, {}

    def step(self, action):
        return 0, float(self.rewards[int(action)]), True, False, {}


R0 = (0.3, 1.0)  # reward of a_0 in state 0, which leads to state 1 + a_0
R1 = ((1.0, -0.5), (0.0, 2.0))  # reward of a_1 in state 1 + a_0, then the episode ends


class TwoStep(gym.Env):
    """State 0 --a--> state 1 + a (reward R0[a]) --b--> end (reward R1[a][b])."""

    observation_space = gym.spaces.Discrete(3)
    action_space = gym.spaces.Discrete(2)

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        self.state = 0
        return 0, {}

    def step(self, action):
        if self.state == 0:
            self.state = 1 + int(action)
            return self.state, R0[int(action)], False, False, {}
        return 0, R1[self.state - 1][int(action)], True, False, {}


class Recorder(TrainingCallback):
    def __init__(self) -> None:
        self.checkpoints: list[tuple[int, bool]] = []
        self.returns: list[float] = []
        self.episode_steps: list[int] = []
        self.progress: list[tuple[int, int]] = []
        self.objectives: list[float] = []

    def on_objective(self, value: float) -> None:
        self.objectives.append(value)

    def on_episodes(self, step: int, returns: list[float]) -> None:
        self.episode_steps.append(step)
        self.returns.extend(returns)

    def on_checkpoint(self, step: int, final: bool = False) -> None:
        self.checkpoints.append((step, final))

    def on_progress(self, done: int, total: int) -> None:
        self.progress.append((done, total))


def frozen_lake() -> gym.Env:
    return gym.make("FrozenLake-v1", is_slippery=False, map_name="4x4")


def sgd(lr: float):
    return partial(torch.optim.SGD, lr=lr)


FROZEN_LAKE = TabularModel.from_env(frozen_lake())
FROZEN_LAKE_OPTIMUM = optimal_return(FROZEN_LAKE, 100)  # 1.0: the goal within the time limit


def greedy_exact_return(agent: Agent) -> float:
    """Exact return on the deterministic 4x4 FrozenLake of the agent's greedy policy."""
    greedy = agent.action_probabilities(np.arange(16)).argmax(axis=1)
    return policy_return(FROZEN_LAKE, 100, np.eye(4)[greedy])


def optimal_actions(model: TabularModel, gamma: float = 0.9) -> np.ndarray:
    """Greedy actions of the discounted optimal values: a shortest path to the goal."""
    matrix, values = model.transition_matrix(), np.zeros(model.n_states)
    for _ in range(500):
        q = model.reward + gamma * (matrix @ values).reshape(model.n_states, model.n_actions)
        values = q.max(axis=1)
    return q.argmax(axis=1)


# ---------------------------------------------------------------- REINFORCE


def test_reinforce_needs_discrete_observations():
    with pytest.raises(ValueError, match="Discrete observation"):
        Reinforce(gym.make("CartPole-v1"))


def test_discounted_returns():
    np.testing.assert_allclose(discounted_returns(np.array([1.0, 0.0, 2.0]), 0.5), [1.5, 1.0, 2.0])


def _trajectories():
    """All four episodes of TwoStep as Transitions."""
    for a0, a1 in itertools.product(range(2), range(2)):
        yield (
            a0,
            a1,
            Transitions(
                obs=np.array([0, 1 + a0]),
                actions=np.array([a0, a1]),
                rewards=np.array([R0[a0], R1[a0][a1]]),
                next_obs=np.array([1 + a0, 0]),
                terminated=np.array([False, True]),
                episode_start=np.array([True, False]),
            ),
        )


@pytest.mark.parametrize("discount_weighting", [True, False])
def test_reinforce_gradient_is_unbiased_for_the_discounted_return(discount_weighting):
    """E_τ[∇ Σ_t γ^t G_t log π(a_t|s_t)] = ∇_θ E[Σ_t γ^t r_t], computed by enumerating τ."""
    gamma = 0.5
    agent = Reinforce(TwoStep(), optimizer=sgd(0.1), gamma=gamma)
    agent.discount_weighting = discount_weighting
    theta = agent.policy.theta
    with torch.no_grad():
        theta.copy_(torch.tensor([[0.7, 1.3], [1.1, 0.4], [-0.6, 0.9]], dtype=torch.float64))

    table = agent.policy.table()
    exact = sum(
        table[0, a0] * table[1 + a0, a1] * (R0[a0] + gamma * R1[a0][a1])
        for a0, a1, _ in _trajectories()
    )
    (true_gradient,) = torch.autograd.grad(exact, theta)

    expected_estimate = torch.zeros_like(theta)
    for _, _, episode in _trajectories():
        (estimate,) = torch.autograd.grad(agent.episode_objective(episode), theta)
        with torch.no_grad():
            p = torch.prod(agent.policy.probs(episode.obs)[torch.arange(2), episode.actions])
        expected_estimate += p * estimate

    close = torch.allclose(expected_estimate, true_gradient, atol=1e-12)
    assert close == discount_weighting  # without γ^t the estimator is biased


def test_reinforce_update_is_plain_gradient_ascent_on_the_squaremax_score():
    """One SGD step after a rewarded pull: Δθ = lr·G·∇log π(a), ∇_b = 2δ_ab/θ_a − 2θ_b/Σθ²."""
    agent = Reinforce(Bandit((0.0, 2.0)), optimizer=sgd(0.1))
    before = agent.policy.theta.detach().clone()
    episode = Transitions(
        obs=np.array([0]),
        actions=np.array([1]),
        rewards=np.array([2.0]),
        next_obs=np.array([0]),
        terminated=np.array([True]),
        episode_start=np.array([True]),
    )
    p_before = agent.action_probabilities(np.array([0]))[0, 1]
    agent.update(episode)
    theta = before[0]
    score = -2 * theta / (theta**2).sum()
    score[1] += 2 / theta[1]
    torch.testing.assert_close(agent.policy.theta.detach()[0], theta + 0.1 * 2.0 * score)
    assert agent.action_probabilities(np.array([0]))[0, 1] > p_before


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_reinforce_learns_the_better_arm(seed):
    agent = Reinforce(Bandit((0.0, 1.0)), optimizer=sgd(0.01), seed=seed)
    agent.learn(300)
    assert agent.num_episodes == 300
    assert agent.action_probabilities(np.array([0]))[0, 1] > 0.9


def test_reinforce_learns_a_two_step_mdp():
    """Best: a_0 = 1 (reward 1) then b = 1 (reward 2); a_0 = 0 then b = 0 gives only 1.3."""
    agent = Reinforce(TwoStep(), optimizer=sgd(0.05), seed=0)
    agent.learn(2000)
    greedy = agent.action_probabilities(np.arange(3)).argmax(axis=1)
    assert greedy[0] == 1 and greedy[2] == 1


def test_reinforce_is_deterministic_for_a_seed():
    def train(seed):
        agent = Reinforce(frozen_lake(), optimizer=sgd(0.1), seed=seed)
        return agent.learn(3000).policy.theta.detach()

    first = train(3)
    assert torch.equal(first, train(3))
    assert not torch.equal(first, train(4))


def test_reinforce_callbacks():
    agent = Reinforce(frozen_lake(), optimizer=sgd(0.01), seed=0, eval_every=250)
    recorder = Recorder()
    agent.learn(1000, recorder)
    assert recorder.checkpoints == [(250, False), (500, False), (750, False), (1000, True)]
    assert recorder.episode_steps == [250, 500, 750, 1000]
    assert recorder.progress[-1] == (1000, 1000)
    assert len(recorder.returns) == len(recorder.objectives) == agent.num_episodes > 0
    assert agent.num_timesteps == 1000
    # a second call continues the count (and the running episode)
    agent.learn(1500, recorder)
    assert recorder.checkpoints[4:] == [(1250, False), (1500, True)]


def test_reinforce_reports_the_undiscounted_return_of_every_finished_episode() -> None:
    """TwoStep's four episodes return 1.3, −0.2, 1.0 or 3.0 (γ = 0.99 would give 1.29, …)."""
    agent = Reinforce(TwoStep(), optimizer=sgd(0.01), seed=0, eval_every=100)
    recorder = Recorder()
    agent.learn(401, recorder)  # 200 episodes and the first step of the next
    episode_returns = {R0[a] + R1[a][b] for a, b in itertools.product(range(2), range(2))}
    assert agent.num_episodes == len(recorder.returns) == 200
    assert set(recorder.returns) <= episode_returns
    assert len(set(recorder.returns)) > 1
    assert recorder.episode_steps == [100, 200, 300, 400, 401]


def test_reinforce_raises_on_a_degenerate_policy():
    agent = Reinforce(Bandit(), optimizer=sgd(0.01))
    with torch.no_grad():
        agent.policy.theta.zero_()
    with pytest.raises(NumericalError):
        agent.learn(10)


def test_evaluate_policy_accepts_reinforce():
    agent = Reinforce(Bandit((0.0, 1.0)), optimizer=sgd(0.05), seed=0).learn(300)
    vec_env = DummyVecEnv([lambda: Monitor(Bandit((0.0, 1.0)))] * 2)  # vectorised observations
    mean, std = evaluate_policy(agent, vec_env, n_eval_episodes=10, deterministic=True)
    assert (mean, std) == (1.0, 0.0)
    # single (unvectorised) env: the greedy mean is the exact return of the greedy table
    agent = Reinforce(frozen_lake())
    uniform_mean, _ = evaluate_policy(agent, Monitor(frozen_lake()), n_eval_episodes=3)
    assert uniform_mean == greedy_exact_return(agent) == 0.0  # argmax of ties: LEFT, forever
    with torch.no_grad():  # a squaremax table whose greedy policy is a shortest path
        agent.policy.theta[torch.arange(16), torch.as_tensor(optimal_actions(FROZEN_LAKE))] = 3.0
    mean, std = evaluate_policy(agent, Monitor(frozen_lake()), n_eval_episodes=3)
    assert (mean, std) == (FROZEN_LAKE_OPTIMUM, 0.0) == (1.0, 0.0)


# ---------------------------------------------------------------- stable-baselines3

SMALL_PPO = {"n_steps": 128, "batch_size": 64, "n_epochs": 2}


def test_sb3_needs_discrete_actions():
    with pytest.raises(ValueError, match="Discrete action space"):
        StableBaselinesAgent("stable_baselines3.PPO", gym.make("MountainCarContinuous-v0"))


def test_sb3_ppo_trains_with_callbacks():
    agent = StableBaselinesAgent(
        "stable_baselines3.PPO", frozen_lake(), seed=0, eval_every=100, **SMALL_PPO
    )
    assert agent.model.n_steps == 128  # hyperparameters reach the model
    recorder = Recorder()
    agent.learn(500, recorder)
    assert agent.num_timesteps == 512  # SB3 completes its last rollout
    assert recorder.checkpoints == [(k, False) for k in (100, 200, 300, 400)] + [(500, True)]
    assert recorder.episode_steps[-1] == 500
    assert recorder.progress[-1] == (500, 500)
    assert len(recorder.returns) > 0

    probs = agent.action_probabilities(np.arange(16))
    assert probs.shape == (16, 4)
    np.testing.assert_allclose(probs.sum(axis=1), 1.0, rtol=1e-6)
    assert agent.action_probabilities(np.int64(5)).shape == (1, 4)  # a single observation

    actions, _ = agent.predict(np.arange(16), deterministic=True)
    np.testing.assert_array_equal(actions, probs.argmax(axis=1))
    mean, _ = evaluate_policy(agent, Monitor(frozen_lake()), n_eval_episodes=2)
    assert mean == greedy_exact_return(agent)  # deterministic env: sampled = exact


def test_sb3_learn_writes_no_log_folder(tmp_path, monkeypatch):
    folder = tmp_path / "sb3-log"  # SB3's default logger would create it (SB3_LOGDIR or /tmp)
    monkeypatch.setenv("SB3_LOGDIR", str(folder))
    StableBaselinesAgent("stable_baselines3.A2C", frozen_lake(), seed=0).learn(50)
    assert not folder.exists()


def test_sb3_class_or_import_path():
    from stable_baselines3 import A2C

    agent = StableBaselinesAgent(A2C, frozen_lake(), seed=0)
    assert isinstance(agent.model, A2C) and agent.model.device.type == "cpu"


def test_sb3_is_deterministic_for_a_seed():
    def train(seed):
        agent = StableBaselinesAgent("stable_baselines3.PPO", frozen_lake(), seed=seed, **SMALL_PPO)
        agent.learn(256)
        actions, _ = agent.predict(np.tile(np.arange(16), 4), deterministic=False)
        return agent.action_probabilities(np.arange(16)), actions

    probs, actions = train(1)
    probs_again, actions_again = train(1)
    np.testing.assert_array_equal(probs, probs_again)
    np.testing.assert_array_equal(actions, actions_again)
    assert not np.array_equal(probs, train(2)[0])


@pytest.mark.slow
@pytest.mark.parametrize(("algorithm", "budget"), [("A2C", 5000), ("PPO", 10240)])
def test_sb3_solves_deterministic_frozen_lake(algorithm, budget):
    """Default hyperparameters; measured: A2C greedy-solves by 3k steps, PPO by 9k (seeds 0-4)."""
    agent = StableBaselinesAgent(f"stable_baselines3.{algorithm}", frozen_lake(), seed=0)
    agent.learn(budget)
    mean, _ = evaluate_policy(agent, Monitor(frozen_lake()), n_eval_episodes=1, deterministic=True)
    assert mean == greedy_exact_return(agent) == FROZEN_LAKE_OPTIMUM == 1.0
