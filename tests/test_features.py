"""Random Fourier Features (thesis §4.3.1): scale, bandwidth, kernel labels, shape, seeding."""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym
import numpy as np
import pytest
import torch
from scipy import stats

from adapt.core.features.rff import KERNELS, RandomFourierFeatures, sample_frequencies

BOX = gym.spaces.Box(-np.inf, np.inf, shape=(1,), dtype=np.float32)  # Temperature Control's
ACTIONS = gym.spaces.Discrete(2)
#: observations spread over a few length scales (Temperature Control's range is 15-30)
OBS = np.array([[15.0], [15.5], [16.3], [17.0], [18.8], [21.0], [22.5], [29.0]])

#: the distribution ω is drawn from (scale 1; divided by the bandwidth) for each thesis label
OMEGA_DISTRIBUTION = {"gaussian": "norm", "laplace": "laplace", "cauchy": "cauchy"}


def features(**kwargs) -> RandomFourierFeatures:
    return RandomFourierFeatures(BOX, ACTIONS, **kwargs)


def inputs(obs: np.ndarray) -> np.ndarray:
    """z = (x, e_a) for every observation and action, shape (m·|A|, 1 + |A|)."""
    eye = np.eye(ACTIONS.n)
    return np.array([np.concatenate([x, eye[a]]) for x in obs for a in range(ACTIONS.n)])


def gram(phi: RandomFourierFeatures, obs: np.ndarray) -> np.ndarray:
    """φ(x, a)ᵀφ(y, b) over every pair, in the order of :func:`inputs`."""
    rows = phi.encode_all(obs).reshape(len(obs) * ACTIONS.n, -1).numpy()
    return rows @ rows.T


def differences(obs: np.ndarray) -> np.ndarray:
    """z − z' for every pair: shape (m·|A|, m·|A|, 1 + |A|)."""
    z = inputs(obs)
    return z[:, None, :] - z[None, :, :]


#: the kernel ω's distribution gives by Bochner's theorem, E[cos(ωᵀΔ)] with ω = ω₀/ℓ:
#: normal → Gaussian, Laplace → Cauchy kernel Π_j 1/(1 + Δ_j²/ℓ²), Cauchy → Laplace kernel
KERNEL_OF_OMEGA: dict[str, Callable[[np.ndarray, float], np.ndarray]] = {
    "gaussian": lambda d, ell: np.exp(-(d**2).sum(-1) / (2 * ell**2)),
    "laplace": lambda d, ell: np.prod(1.0 / (1.0 + (d / ell) ** 2), axis=-1),
    "cauchy": lambda d, ell: np.exp(-np.abs(d).sum(-1) / ell),
}


# ---------------------------------------------------------------- the scale √(2/D)


@pytest.mark.parametrize("num_features", [2, 10, 30])
@pytest.mark.parametrize("kernel", KERNELS)
def test_cos_sin_features_have_unit_norm(kernel: str, num_features: int) -> None:
    """√(2/D)·[cos, sin] over D/2 frequencies: φᵀφ = (2/D)·(D/2)·(cos² + sin²) = 1 = k(x, x)."""
    phi = features(num_features=num_features, kernel=kernel, bandwidth=2.0, seed=3)
    encoded = phi.encode_all(OBS)
    assert encoded.shape == (len(OBS), ACTIONS.n, num_features)
    torch.testing.assert_close(
        (encoded**2).sum(-1), torch.ones(len(OBS), ACTIONS.n, dtype=torch.float64)
    )


def test_cos_only_features_have_unit_norm_in_expectation() -> None:
    """√(2/D)·cos over D frequencies: E[φᵀφ] = 2·E[cos²(ωᵀz + b)] = 1 (b uniform on [0, 2π])."""
    norms = (features(num_features=20_000, sine=False, seed=1).encode_all(OBS) ** 2).sum(-1)
    # each norm is a mean of D terms 2cos² (std 1/√2): its standard error is 0.005
    np.testing.assert_allclose(norms.numpy(), 1.0, atol=0.025)
    # with D = 2 the norm is a random 2cos²: not 1, so the √(2/D) holds only on average
    small = (features(num_features=2, sine=False, seed=1).encode_all(OBS) ** 2).sum(-1)
    assert not np.allclose(small.numpy(), 1.0, atol=0.05)


# ---------------------------------------------------------------- the bandwidth and kernels


@pytest.mark.parametrize("sine", [True, False])
@pytest.mark.parametrize("bandwidth", [0.5, 2.0, 5.0])
def test_gaussian_features_approximate_the_rbf_kernel_at_length_scale_bandwidth(
    bandwidth: float, sine: bool
) -> None:
    """φ(x, a)ᵀφ(y, b) → exp(−‖z − z'‖²/(2ℓ²)), z = (x, e_a), ℓ = ``bandwidth`` (D = 20,000)."""
    phi = features(num_features=20_000, kernel="gaussian", sine=sine, bandwidth=bandwidth)
    expected = KERNEL_OF_OMEGA["gaussian"](differences(OBS), bandwidth)
    assert expected.min() < 0.1 and expected.max() == 1.0  # the grid covers the kernel's range
    np.testing.assert_allclose(gram(phi, OBS), expected, atol=0.04)
    # the length scale is the bandwidth, not its square or its inverse
    for wrong in (bandwidth**2, 1 / bandwidth):
        off = np.abs(gram(phi, OBS) - KERNEL_OF_OMEGA["gaussian"](differences(OBS), wrong))
        assert off.max() > 0.1


@pytest.mark.parametrize("kernel", KERNELS)
def test_each_label_approximates_the_kernel_of_its_frequency_distribution(kernel: str) -> None:
    """Bochner: Laplace-distributed ω give the Cauchy kernel, Cauchy-distributed ω the Laplace
    kernel (the labels name ω's distribution, as the thesis does; rff.sample_frequencies)."""
    bandwidth = 2.0
    phi = features(num_features=20_000, kernel=kernel, bandwidth=bandwidth, seed=5)
    d = differences(OBS)
    np.testing.assert_allclose(gram(phi, OBS), KERNEL_OF_OMEGA[kernel](d, bandwidth), atol=0.04)
    for other in set(KERNELS) - {kernel}:
        assert np.abs(gram(phi, OBS) - KERNEL_OF_OMEGA[other](d, bandwidth)).max() > 0.1


@pytest.mark.parametrize("kernel", KERNELS)
def test_frequencies_follow_the_distribution_the_label_names(kernel: str) -> None:
    """ω·ℓ ~ N(0, 1), Laplace(0, 1) or Cauchy(0, 1): Kolmogorov-Smirnov against all three."""
    bandwidth = 2.5
    phi = features(num_features=10_000, kernel=kernel, bandwidth=bandwidth, seed=11)
    omega = phi.omega.numpy().ravel() * bandwidth  # 3 input dims × 5,000 frequencies
    assert omega.size == 15_000
    for label, distribution in OMEGA_DISTRIBUTION.items():
        p_value = stats.kstest(omega, distribution).pvalue
        if label == kernel:
            assert p_value > 1e-3, (label, p_value)
        else:
            assert p_value < 1e-6, (label, p_value)


def test_phases_are_uniform_on_zero_two_pi() -> None:
    phase = features(num_features=10_000, seed=2).phase.numpy()
    assert stats.kstest(phase, stats.uniform(0.0, 2 * np.pi).cdf).pvalue > 1e-3


def test_sample_frequencies_scales_by_one_over_the_bandwidth() -> None:
    unit = sample_frequencies("gaussian", (3, 4), 1.0, np.random.default_rng(0))
    scaled = sample_frequencies("gaussian", (3, 4), 4.0, np.random.default_rng(0))
    np.testing.assert_allclose(scaled, unit / 4.0)


def test_unknown_kernel_is_refused() -> None:
    with pytest.raises(ValueError, match="features.kernel=rbf"):
        features(kernel="rbf")


# ---------------------------------------------------------------- shape and seeding


def test_odd_num_features_with_sine_is_refused() -> None:
    """D/2 (cos, sin) pairs cannot make an odd D; before the fix φ silently had D − 1 entries."""
    with pytest.raises(ValueError, match="num_features=31: must be even with features.sine"):
        features(num_features=31, sine=True)
    cos_only = features(num_features=31, sine=False)  # D frequencies: any D
    assert cos_only.dim == 31 and cos_only.encode_all(OBS).shape[-1] == 31


def test_features_are_determined_by_their_seed_only() -> None:
    np.random.seed(0)
    torch.manual_seed(0)
    first = features(num_features=30, seed=7)
    np.random.seed(1)  # the global generators play no part
    torch.manual_seed(1)
    again = features(num_features=30, seed=7)
    other = features(num_features=30, seed=8)
    assert torch.equal(first.omega, again.omega) and torch.equal(first.phase, again.phase)
    assert torch.equal(first.encode_all(OBS), again.encode_all(OBS))
    assert not torch.allclose(first.encode_all(OBS), other.encode_all(OBS))


def test_encode_picks_the_taken_action_of_encode_all() -> None:
    phi = features(num_features=30, seed=0)
    actions = np.array([0, 1, 1, 0, 1, 0, 0, 1])
    torch.testing.assert_close(
        phi.encode(OBS, actions), phi.encode_all(OBS)[torch.arange(len(OBS)), actions]
    )
