"""Each objective and its gradient against a literal dense implementation of its formula."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch

import adapt.core.envs  # noqa: F401
from adapt.core import objectives
from adapt.core.algorithms.fits import fit_ridge
from adapt.core.data import Transitions
from adapt.core.features.onehot import OneHotFeatures
from adapt.core.features.rff import RandomFourierFeatures
from adapt.core.policies import SoftmaxPolicy
from adapt.core.tabular import TabularModel, optimal_return
from tests.helpers import one_state_bandit

GAMMA = 0.9


def random_transitions(n_states: int, n_actions: int, m: int, seed: int) -> Transitions:
    rng = np.random.default_rng(seed)
    obs = rng.integers(0, n_states, m)
    terminated = rng.random(m) < 0.15
    start = np.zeros(m, dtype=bool)
    start[0] = True
    start[1:] = terminated[:-1] | (rng.random(m - 1) < 0.1)
    return Transitions(
        obs=obs,
        actions=rng.integers(0, n_actions, m),
        rewards=rng.normal(size=m),
        next_obs=rng.integers(0, n_states, m),
        terminated=terminated,
        episode_start=start,
    )


def random_policy(features, seed: int, scale: float = 1.0) -> SoftmaxPolicy:
    policy = SoftmaxPolicy(features, temperature=0.7)
    with torch.no_grad():
        generator = torch.Generator().manual_seed(seed)
        policy.theta.copy_(
            scale * torch.randn(features.dim, generator=generator, dtype=torch.float64)
        )
    return policy


def fitted(features, data: Transitions, ridge: float, gamma: float):
    dataset = features.dataset(None)
    dataset.add(data)
    return fit_ridge(features, dataset, ridge, gamma)


def literal_statistics(features, policy, data: Transitions, ridge: float):
    """X, Y, R, C_λ, D, E, W exactly as written in thesis §3.2.1 (one row per transition)."""
    k = features.dim
    x = torch.stack(
        [
            features.encode(np.array([s]), np.array([a]))[0]
            for s, a in zip(data.obs, data.actions, strict=True)
        ]
    )
    rows = []
    for s_next, done in zip(data.next_obs, data.terminated, strict=True):
        probs = policy.probs(np.array([s_next]))[0]
        mu = sum(
            probs[b] * features.encode(np.array([s_next]), np.array([b]))[0]
            for b in range(features.n_actions)
        )
        rows.append(torch.zeros(k, dtype=torch.float64) if done else mu)
    y = torch.stack(rows)
    r = torch.as_tensor(data.rewards)
    c = x.T @ x + ridge * torch.eye(k, dtype=torch.float64)
    starts = data.start_obs
    w = sum(
        sum(
            policy.probs(np.array([s0]))[0][b] * features.encode(np.array([s0]), np.array([b]))[0]
            for b in range(features.n_actions)
        )
        for s0 in starts
    ) / len(starts)
    return c, x.T @ y, x.T @ r, w


def literal_printed(c, d, e, w, gamma):
    return (torch.linalg.inv(c) @ e) @ torch.linalg.inv(c - gamma * d) @ c @ w


def literal_consistent(c, d, e, w, gamma):
    """ŵᵀ(I − γM̂)⁻¹W with ŵ = C⁻¹E and M̂ = DᵀC⁻¹ (the ridge fit of M̂φ ≈ y)."""
    k = c.shape[0]
    w_hat = torch.linalg.inv(c) @ e
    m_hat = d.T @ torch.linalg.inv(c)
    return w_hat @ torch.linalg.inv(torch.eye(k, dtype=c.dtype) - gamma * m_hat) @ w


def value_and_grad(fn, policy):
    policy.theta.grad = None
    value = fn(policy)
    (grad,) = torch.autograd.grad(value, policy.theta)
    return value.detach(), grad


@pytest.mark.parametrize("kind", ["printed", "consistent"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_onehot_fast_path_equals_formula(kind: str, seed: int) -> None:
    n_states, n_actions, ridge = 6, 3, 0.3
    features = OneHotFeatures(gym.spaces.Discrete(n_states), gym.spaces.Discrete(n_actions))
    data = random_transitions(n_states, n_actions, 80, seed)
    policy = random_policy(features, seed)
    literal = literal_printed if kind == "printed" else literal_consistent

    def formula(p):
        return literal(*literal_statistics(features, p, data, ridge), GAMMA)

    fast = getattr(fitted(features, data, ridge, GAMMA), kind)
    dense_features = OneHotFeatures(features_space(n_states), features_space(n_actions), dense=True)
    dense = getattr(fitted(dense_features, data, ridge, GAMMA), kind)
    j_formula, g_formula = value_and_grad(formula, policy)
    for path in (fast, dense):
        j, g = value_and_grad(path, policy)
        assert abs(j - j_formula) < 1e-9
        assert torch.allclose(g, g_formula, atol=1e-9, rtol=0)
    assert g_formula.abs().max() > 1e-3  # the gradient is not trivially zero


def features_space(n: int) -> gym.spaces.Discrete:
    return gym.spaces.Discrete(n)


@pytest.mark.parametrize("kind", ["printed", "consistent"])
def test_rff_path_equals_formula(kind: str) -> None:
    rng = np.random.default_rng(3)
    m = 40
    data = Transitions(
        obs=rng.uniform(15, 30, (m, 1)),
        actions=rng.integers(0, 2, m),
        rewards=-np.ones(m),
        next_obs=rng.uniform(15, 30, (m, 1)),
        terminated=rng.random(m) < 0.1,
        episode_start=np.r_[True, rng.random(m - 1) < 0.2],
    )
    box = gym.spaces.Box(-np.inf, np.inf, (1,))
    features = RandomFourierFeatures(box, gym.spaces.Discrete(2), num_features=8, bandwidth=3.0)
    policy = random_policy(features, 0)
    literal = literal_printed if kind == "printed" else literal_consistent

    def formula(p):
        return literal(*literal_statistics(features, p, data, 0.05), GAMMA)

    j_formula, g_formula = value_and_grad(formula, policy)
    j, g = value_and_grad(getattr(fitted(features, data, 0.05, GAMMA), kind), policy)
    assert abs(j - j_formula) < 1e-9
    assert torch.allclose(g, g_formula, atol=1e-9, rtol=0)


def test_counting_objective_matches_formula() -> None:
    n_states, n_actions = 5, 2
    features = OneHotFeatures(gym.spaces.Discrete(n_states), gym.spaces.Discrete(n_actions))
    data = random_transitions(n_states, n_actions, 120, 7)
    policy = random_policy(features, 7)
    counts = features.counts(data)
    for alpha in (0.0, 1.0):
        model = TabularModel.from_counts(counts, pseudo_count=alpha)

        def formula(p, model=model, alpha=alpha):
            # P̂(s'|s,a) = (N(s,a,s') + α)/(N(s,a) + α|S|), R̂ = ΣR/N, v̂ = N₀/ΣN₀, literally
            n_sas = np.zeros((n_states, n_actions, n_states))
            n_sa = np.zeros((n_states, n_actions))
            r_sum = np.zeros((n_states, n_actions))
            for s, a, r, s2, done in zip(
                data.obs, data.actions, data.rewards, data.next_obs, data.terminated, strict=True
            ):
                n_sa[s, a] += 1
                r_sum[s, a] += r
                if not done:
                    n_sas[s, a, s2] += 1
            with np.errstate(invalid="ignore", divide="ignore"):
                p_hat = (n_sas + alpha) / (n_sa + alpha * n_states)[:, :, None]
                r_hat = np.where(n_sa > 0, r_sum / n_sa, 0.0)
            p_hat = np.nan_to_num(p_hat)
            v = np.bincount(data.start_obs, minlength=n_states) / len(data.start_obs)
            pi = p.table()
            p_pi = torch.einsum("sa,sat->st", pi, torch.as_tensor(p_hat))
            r_pi = (pi * torch.as_tensor(r_hat)).sum(1)
            inverse = torch.linalg.inv(torch.eye(n_states, dtype=torch.float64) - GAMMA * p_pi)
            return torch.as_tensor(v) @ inverse @ r_pi

        j_formula, g_formula = value_and_grad(formula, policy)
        j, g = value_and_grad(
            lambda p, model=model: objectives.tabular_return(model, p.table(), GAMMA), policy
        )
        assert abs(j - j_formula) < 1e-9
        assert torch.allclose(g, g_formula, atol=1e-9, rtol=0)


def test_consistent_equals_counting_as_ridge_vanishes() -> None:
    n_states, n_actions = 6, 3
    features = OneHotFeatures(gym.spaces.Discrete(n_states), gym.spaces.Discrete(n_actions))
    data = random_transitions(n_states, n_actions, 150, 11)
    policy = random_policy(features, 11)
    counting = objectives.tabular_return(
        TabularModel.from_counts(features.counts(data)), policy.table(), GAMMA
    )
    gaps = []
    for ridge in (1e-2, 1e-4, 1e-6, 1e-8):
        fit = fitted(features, data, ridge, GAMMA)
        gaps.append(abs(float(fit.consistent(policy).detach() - counting.detach())))
        printed_gap = abs(float(fit.printed(policy).detach() - counting.detach()))
    assert gaps[-1] < 1e-6
    assert all(a > b for a, b in zip(gaps, gaps[1:], strict=False))  # converges as λ → 0
    assert printed_gap > 1e-2  # the printed objective is a different quantity


def test_printed_objective_on_deep_sea_sees_only_the_first_reward() -> None:
    """No transition of Deep Sea returns to the start, so the printed J = Σ_a π(a|s₀) ŵ(s₀, a)."""
    env = gym.make("adapt/DeepSea-v0", size=4)
    features = OneHotFeatures(env.observation_space, env.action_space)
    rng = np.random.default_rng(0)
    obs_list, actions, rewards, next_list, terminated, starts = [], [], [], [], [], []
    obs, _ = env.reset(seed=0)
    start = True
    for _ in range(400):
        action = int(rng.integers(0, 2))
        next_obs, reward, term, trunc, _ = env.step(action)
        obs_list.append(obs)
        actions.append(action)
        rewards.append(reward)
        next_list.append(next_obs)
        terminated.append(term)
        starts.append(start)
        start = term or trunc
        obs = env.reset()[0] if start else next_obs
    data = Transitions(
        np.array(obs_list),
        np.array(actions),
        np.array(rewards),
        np.array(next_list),
        np.array(terminated),
        np.array(starts),
    )
    fit = fitted(features, data, 0.01, 0.99)
    policy = random_policy(features, 1)
    first_reward = (policy.table()[0] * torch.as_tensor(fit.model.reward[0])).sum().item()
    assert abs(fit.printed(policy).item() - first_reward) < 1e-12
    with torch.no_grad():  # change the policy everywhere but the start: printed J stays put
        policy.theta[features.n_actions :] += torch.randn(
            features.dim - features.n_actions, dtype=torch.float64
        )
    assert abs(fit.printed(policy).item() - first_reward) < 1e-12
    consistent_before = fit.consistent(policy).item()
    with torch.no_grad():
        policy.theta[features.n_actions :: 2] += 3.0  # shift the odd action's logits only
    assert abs(fit.consistent(policy).item() - consistent_before) > 1e-6


def test_discounted_return_two_state_closed_form() -> None:
    """Two states swapping deterministically, rewards 1 and 0: V(0) = 1/(1 − γ²)."""
    p_pi = torch.tensor([[0.0, 1.0], [1.0, 0.0]], dtype=torch.float64)
    value = objectives.discounted_return(
        torch.tensor([1.0, 0.0], dtype=torch.float64),
        p_pi,
        torch.tensor([1.0, 0.0], dtype=torch.float64),
        0.9,
    )
    assert abs(float(value) - 1 / (1 - 0.81)) < 1e-12


@pytest.mark.parametrize(
    ("env_id", "kwargs", "expected"),
    [
        ("adapt/DeepSea-v0", {"size": 10}, 0.99),
        ("adapt/DeepSea-v0", {"size": 30, "randomize_actions": False}, 0.99),
        ("CliffWalking-v1", {}, -13.0),
    ],
)
def test_dynamic_programming_optimum(env_id: str, kwargs: dict, expected: float) -> None:
    model = TabularModel.from_env(gym.make(env_id, **kwargs))
    assert abs(optimal_return(model, 500) - expected) < 1e-9


def test_frozenlake_optimum_is_below_one_and_grows_with_horizon() -> None:
    model = TabularModel.from_env(gym.make("FrozenLake-v1"))
    short, long = optimal_return(model, 100), optimal_return(model, 2000)
    assert 0.7 < short < long < 0.83  # 0.8235... is the known infinite-horizon optimum


def random_sparse_model(n_states: int, n_actions: int, seed: int) -> TabularModel:
    """A random MDP with 1–3 successors per (s, a) and some termination mass."""
    rng = np.random.default_rng(seed)
    sa, nxt, prob = [], [], []
    for index in range(n_states * n_actions):
        successors = rng.choice(n_states, size=rng.integers(1, 4), replace=False)
        weights = rng.dirichlet(np.ones(len(successors))) * rng.uniform(0.7, 1.0)
        sa += [index] * len(successors)
        nxt += list(successors)
        prob += list(weights)
    initial = rng.dirichlet(np.ones(n_states))
    return TabularModel(
        n_states,
        n_actions,
        np.array(sa),
        np.array(nxt),
        np.array(prob),
        rng.normal(size=(n_states, n_actions)),
        initial,
    )


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize(
    "objective", [objectives.tabular_return, objectives.tabular_printed_objective]
)
def test_sparse_adjoint_gradient_equals_dense(seed: int, objective) -> None:
    n_states, n_actions = 150, 4
    model = random_sparse_model(n_states, n_actions, seed)
    features = OneHotFeatures(gym.spaces.Discrete(n_states), gym.spaces.Discrete(n_actions))
    policy = random_policy(features, seed, scale=2.0)
    results = [
        value_and_grad(lambda p, s=s: objective(model, p.table(), 0.95, sparse=s), policy)
        for s in (True, False)
    ]
    (j_sparse, g_sparse), (j_dense, g_dense) = results
    assert abs(j_sparse - j_dense) < 1e-9
    assert torch.allclose(g_sparse, g_dense, atol=1e-9, rtol=0)
    assert g_dense.abs().max() > 1e-3


def test_sparse_solve_reports_a_singular_system() -> None:
    model = TabularModel(
        2,
        1,
        np.array([0, 1]),
        np.array([0, 1]),
        np.array([1.0, 1.0]),
        np.ones((2, 1)),
        np.array([1.0, 0.0]),
    )
    with pytest.raises(torch.linalg.LinAlgError):
        objectives.tabular_return(model, torch.ones(2, 1, dtype=torch.float64), 1.0, sparse=True)


def test_advantages_of_a_one_step_bandit_by_hand() -> None:
    """One state, rewards 1 and 0, every action ends the episode: V = 0.5 under the uniform
    policy, so A = (+0.5, −0.5); under π = (0.8, 0.2), V = 0.8 and A = (0.2, −0.8)."""
    model = one_state_bandit()
    for pi, expected in (([0.5, 0.5], [0.5, -0.5]), ([0.8, 0.2], [0.2, -0.8])):
        table = torch.tensor([pi], dtype=torch.float64)
        advantages = objectives.tabular_advantages(model, table, GAMMA)
        assert torch.allclose(advantages, torch.tensor([expected], dtype=torch.float64))


@pytest.mark.parametrize(("seed", "sparse"), [(0, True), (1, False), (2, None)])
def test_advantages_are_the_gradient_without_the_occupancy(seed: int, sparse) -> None:
    """The policy gradient theorem: ∂J/∂θ(s, a) = d(s)·π(a|s)·A(s, a)/τ with
    d = v̂ᵀ(I − γP_π)⁻¹, checked against autograd's gradient of J (sparse and dense solves)."""
    n_states, n_actions, gamma = 120, 3, 0.95
    model = random_sparse_model(n_states, n_actions, seed)
    features = OneHotFeatures(gym.spaces.Discrete(n_states), gym.spaces.Discrete(n_actions))
    policy = random_policy(features, seed, scale=2.0)
    _, grad = value_and_grad(
        lambda p: objectives.tabular_return(model, p.table(), gamma, sparse=sparse), policy
    )
    pi = policy.table().detach()
    p_pi = objectives.policy_transition(model, pi)
    eye = torch.eye(n_states, dtype=torch.float64)
    occupancy = torch.linalg.solve((eye - gamma * p_pi).T, torch.as_tensor(model.initial))
    advantages = objectives.tabular_advantages(model, pi, gamma, sparse=sparse)
    expected = occupancy[:, None] * pi * advantages / policy.temperature
    assert torch.allclose(grad.reshape(n_states, n_actions), expected, atol=1e-10, rtol=0)
    assert torch.allclose((pi * advantages).sum(dim=1), torch.zeros(n_states).double(), atol=1e-12)
    assert grad.abs().max() > 1e-3


def test_advantages_with_pseudo_counts_follow_the_dense_model() -> None:
    """With pseudo-count mass (P̂ dense) Q = R̂ + γP̂V uses the uniform part too."""
    n_states, n_actions = 5, 2
    features = OneHotFeatures(gym.spaces.Discrete(n_states), gym.spaces.Discrete(n_actions))
    model = TabularModel.from_counts(
        features.counts(random_transitions(n_states, n_actions, 60, 3)), pseudo_count=1.0
    )
    pi = random_policy(features, 3).table().detach()
    dense = torch.as_tensor(model.transition_matrix().toarray()).reshape(n_states, n_actions, -1)
    p_pi = torch.einsum("sa,sat->st", pi, dense)
    reward = torch.as_tensor(model.reward)
    values = torch.linalg.solve(
        torch.eye(n_states, dtype=torch.float64) - GAMMA * p_pi, (pi * reward).sum(1)
    )
    q = reward + GAMMA * dense @ values
    expected = q - (pi * q).sum(1, keepdim=True)
    assert torch.allclose(objectives.tabular_advantages(model, pi, GAMMA), expected, atol=1e-12)
