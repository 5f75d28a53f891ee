"""The objectives J(θ) of Counting (Algorithm 5) and ADAPT (Algorithm 6) as pure functions.

Every function is differentiable with torch autograd and has a direct dense counterpart
that follows the thesis' formula literally; ``tests/test_objectives.py`` checks each fast
form against its formula to 1e-9 in float64.

Notation (thesis §3.2.1): features φ(x, a) ∈ R^K, data rows X_i = φ(x_i, a_i),
Y_i = Σ_b π(b|x'_i) φ(x'_i, b) (zero when the step terminated), R_i = r_i;
C_λ = XᵀX + λI, D = XᵀY, E = XᵀR, W = mean over episode starts of Σ_b π(b|x_0) φ(x_0, b).

Ridge scaling: λ is added to XᵀX unscaled, as in the thesis' closed forms M̂ = (XᵀX + λI)⁻¹XᵀY
and ŵ = (XᵀX + λI)⁻¹XᵀR. The objective §3.2.1 writes beside them carries a 1/m factor,
(1/m)Σᵢ‖M̂φ(xᵢ, aᵢ) − yᵢ‖² + λ‖M̂‖², whose minimiser is (XᵀX + mλI)⁻¹XᵀY instead: we follow
the printed closed form, so the same λ weighs relatively less as the data grow (m = rows of X).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from adapt.core.sparse import sparse_solve
from adapt.core.tabular import TabularModel

Tensor = torch.Tensor


def discounted_return(initial: Tensor, p_pi: Tensor, r_pi: Tensor, gamma: float) -> Tensor:
    """J = vᵀ(I − γP_π)⁻¹R_π (thesis §3.1, Algorithm 5 line 10)."""
    eye = torch.eye(p_pi.shape[0], dtype=p_pi.dtype, device=p_pi.device)
    values = torch.linalg.solve(eye - gamma * p_pi, r_pi)
    return initial @ values


def ridge_statistics(x: Tensor, rewards: Tensor, ridge: float) -> tuple[Tensor, Tensor]:
    """C_λ = XᵀX + λI and E = XᵀR (thesis §3.2.1): what a ridge fit keeps of a batch; the third
    statistic, D = XᵀY with Y the next states' mean embeddings, depends on π (each epoch).

    Args:
        x: the data rows X (m, K).
        rewards: the rewards R (m,).
        ridge: λ, added to XᵀX as it is: C_λ = XᵀX + λI, the thesis' printed closed form
            (XᵀX + λI)⁻¹XᵀY. The 1/m-scaled objective §3.2.1 writes next to it,
            (1/m)Σᵢ‖M̂φ(xᵢ, aᵢ) − yᵢ‖² + λ‖M̂‖², would give (XᵀX + mλI)⁻¹XᵀY, i.e. C_{mλ};
            pass ``ridge = m·λ`` for that reading.
    """
    eye = torch.eye(x.shape[1], dtype=x.dtype)
    return x.T @ x + ridge * eye, x.T @ rewards


def printed_objective(
    c: Tensor, d: Tensor, e: Tensor, w: Tensor, gamma: float, reward_weights: Tensor | None = None
) -> Tensor:
    """The thesis' printed ADAPT objective J = (C_λ⁻¹E)ᵀ(C_λ − γD)⁻¹C_λW (Algorithm 6, line 7).

    It follows from M̂ = C_λ⁻¹D, the transpose of the ridge fit of M̂φ(x,a) ≈ y.
    ``reward_weights`` may pass C_λ⁻¹E when it is already known.
    """
    if reward_weights is None:
        reward_weights = torch.linalg.solve(c, e)
    return reward_weights @ torch.linalg.solve(c - gamma * d, c @ w)


def consistent_objective(c: Tensor, d: Tensor, e: Tensor, w: Tensor, gamma: float) -> Tensor:
    """Expected discounted return of the fitted linear model, J = Eᵀ(C_λ − γDᵀ)⁻¹W.

    The ridge fit of M̂φ(x_i, a_i) ≈ y_i is M̂ = DᵀC_λ⁻¹ and ŵ = C_λ⁻¹E, so
    J = ŵᵀ(I − γM̂)⁻¹W = Eᵀ((I − γDᵀC_λ⁻¹)C_λ)⁻¹W = Eᵀ(C_λ − γDᵀ)⁻¹W (derived from §3.2.1).
    """
    return e @ torch.linalg.solve(c - gamma * d.T, w)


#: Below this many states the dense LU solve is faster than the sparse one.
SPARSE_MIN_STATES = 100


def policy_transition(model: TabularModel, pi: Tensor) -> Tensor:
    """P_π(s, s') = Σ_a π(a|s) P(s'|s, a), dense (|S|, |S|), built from the sparse model."""
    n_states = model.n_states
    weights = torch.as_tensor(model.prob, dtype=pi.dtype) * pi.reshape(-1)[model.sa_tensor]
    p_pi = torch.zeros(n_states, n_states, dtype=pi.dtype)
    p_pi = p_pi.index_put(
        (torch.as_tensor(model.state_of), torch.as_tensor(model.next_state)),
        weights,
        accumulate=True,
    )
    if model.uniform is not None:
        uniform = torch.as_tensor(model.uniform, dtype=pi.dtype)
        p_pi = p_pi + (pi * uniform).sum(dim=1, keepdim=True)
    return p_pi


def solve_policy_system(
    model: TabularModel, pi: Tensor, gamma: float, b: Tensor, sparse: bool | None = None
) -> Tensor:
    """x = (I − γP_π)⁻¹b, sparse (SuperLU + adjoint) or dense (``None``: by problem size).

    The sparse path keeps one nonzero per stored transition; a model with pseudo-count mass
    (dense P̂) always takes the dense path.
    """
    if sparse is None:
        sparse = model.uniform is None and model.n_states >= SPARSE_MIN_STATES
    if not sparse:
        eye = torch.eye(model.n_states, dtype=pi.dtype)
        return torch.linalg.solve(eye - gamma * policy_transition(model, pi), b)
    if model.uniform is not None:
        raise ValueError("the sparse solve takes a model without pseudo-count mass")
    weights = torch.as_tensor(model.prob, dtype=pi.dtype) * pi.reshape(-1)[model.sa_tensor]
    values = torch.cat([-gamma * weights, torch.ones(model.n_states, dtype=pi.dtype)])
    return sparse_solve(values, b, *model.system_pattern)


def tabular_return(
    model: TabularModel, pi: Tensor, gamma: float, sparse: bool | None = None
) -> Tensor:
    """Counting objective v̂ᵀ(I − γP̂_π)⁻¹R̂_π on a tabular model and policy table π (|S|, |A|).

    With ``model = TabularModel.from_counts(counts, ridge=λ)`` this is also ADAPT's
    *consistent* objective with one-hot features: C_λ is diagonal and D factors through
    the state space, so the |S||A| system reduces to one |S|×|S| solve. λ is unscaled here
    too (denominators N(s,a) + λ, not N(s,a) + mλ; see the module's "Ridge scaling").
    """
    reward = torch.as_tensor(model.reward, dtype=pi.dtype)
    initial = torch.as_tensor(model.initial, dtype=pi.dtype)
    values = solve_policy_system(model, pi, gamma, (pi * reward).sum(dim=1), sparse)
    return initial @ values


def tabular_advantages(
    model: TabularModel, pi: Tensor, gamma: float, sparse: bool | None = None
) -> Tensor:
    """A_π(s, a) = Q_π(s, a) − Σ_b π(b|s)Q_π(s, b) of a tabular model, shape (|S|, |A|).

    Q_π = R̂ + γP̂V_π with V_π = (I − γP̂_π)⁻¹R̂_π, the values behind the Counting objective
    J = v̂ᵀV_π (thesis §3.1). For π = softmax(θ/τ) the policy gradient theorem (Sutton et al.
    2000, Theorem 1) gives ∂J/∂θ(s, a) = d_π(s)·π(a|s)·A_π(s, a)/τ with the occupancy
    d_π = v̂ᵀ(I − γP̂_π)⁻¹: A_π is ∇J without the factor d_π(s), which is vanishingly small at
    states the policy rarely reaches (``benchmarks/exploration.md``, phase 4). Not differentiated.
    """
    with torch.no_grad():
        reward = torch.as_tensor(model.reward, dtype=pi.dtype)
        values = solve_policy_system(model, pi, gamma, (pi * reward).sum(dim=1), sparse)
        continuation = model.transition_matrix() @ values.numpy()
        q = reward + gamma * torch.as_tensor(continuation, dtype=pi.dtype).reshape(reward.shape)
        return q - (pi * q).sum(dim=1, keepdim=True)


@dataclass(frozen=True)
class TabularReturn:
    """The Counting objective of one fitted model as the callable an agent ascends:
    ``J(policy)`` is :func:`tabular_return` of ``policy.table()``; ``advantages(policy)`` is
    :func:`tabular_advantages`, the direction of a natural step."""

    model: TabularModel
    gamma: float

    def __call__(self, policy) -> Tensor:
        return tabular_return(self.model, policy.table(), self.gamma)

    def advantages(self, policy) -> Tensor:
        return tabular_advantages(self.model, policy.table().detach(), self.gamma)


def printed_reward_flow(model: TabularModel) -> Tensor:
    """g(s') = Σ_{s,a} ŵ(s,a) P̃(s'|s,a): the θ-independent part of the printed one-hot objective."""
    flow = torch.zeros(model.n_states, dtype=torch.float64)
    reward = torch.as_tensor(model.reward.reshape(-1))
    return flow.index_add(
        0, torch.as_tensor(model.next_state), reward[model.sa_tensor] * torch.as_tensor(model.prob)
    )


def tabular_printed_objective(
    model: TabularModel,
    pi: Tensor,
    gamma: float,
    reward_flow: Tensor | None = None,
    sparse: bool | None = None,
) -> Tensor:
    """The printed objective with one-hot features, reduced to one |S|×|S| solve.

    With C_λ = diag(N(s,a) + λ), ŵ = r̃ and W(s,a) = v̂(s)π(a|s), solving (C_λ − γD)z = C_λW
    gives z(s,a) = W(s,a) + γΣ_s' P̃(s'|s,a)Z(s'), Z = (I − γP̃_π)⁻¹W_π with
    W_π(s) = v̂(s)Σ_a π(a|s)². Hence J = ŵᵀW + γ gᵀZ with g = :func:`printed_reward_flow`.
    ``model`` must come from ``TabularModel.from_counts(counts, ridge=λ)`` (no pseudo-counts;
    λ unscaled, see the module's "Ridge scaling").
    """
    if model.uniform is not None:
        raise ValueError("the printed one-hot objective takes a model without pseudo-counts")
    if reward_flow is None:
        reward_flow = printed_reward_flow(model)
    reward = torch.as_tensor(model.reward, dtype=pi.dtype)
    initial = torch.as_tensor(model.initial, dtype=pi.dtype)
    start_weights = initial[:, None] * pi
    z = solve_policy_system(model, pi, gamma, (start_weights * pi).sum(dim=1), sparse)
    return (reward * start_weights).sum() + gamma * reward_flow.to(pi.dtype) @ z
