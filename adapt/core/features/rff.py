"""Random Fourier Features of (state, one-hot action) (thesis §4.3.1, Rahimi & Recht 2007)."""

from __future__ import annotations

from typing import Literal

import gymnasium as gym
import numpy as np
import torch

from adapt.core.checks import Annotated, Joint, check_joint, integer, number
from adapt.core.data import TransitionBuffer
from adapt.core.features.base import Features

Tensor = torch.Tensor

KERNELS = ("gaussian", "laplace", "cauchy")


def sample_frequencies(
    kernel: str, shape: tuple[int, int], bandwidth: float, rng: np.random.Generator
) -> np.ndarray:
    """Frequencies ω drawn as the thesis prescribes (§4.3.1), scaled by 1/bandwidth.

    The thesis names each variant after the distribution ω is drawn from: ``gaussian`` →
    N(0, I) (the Gaussian/RBF kernel), ``laplace`` → Laplace(0, 1), ``cauchy`` → Cauchy(0, 1).
    By Bochner's theorem Laplace-distributed ω approximate the Cauchy kernel and
    Cauchy-distributed ω the Laplace kernel (Rahimi & Recht, 2007); we keep the thesis' labels.
    """
    draw = {
        "gaussian": rng.standard_normal,
        "laplace": lambda size: rng.laplace(0.0, 1.0, size),
        "cauchy": rng.standard_cauchy,
    }
    if kernel not in draw:
        raise ValueError(f"features.kernel={kernel}: allowed {', '.join(KERNELS)}")
    return draw[kernel](shape) / bandwidth


class RandomFourierFeatures(Features):
    """φ(x, a) = √(2/D)·[cos(ωᵢᵀz + bᵢ)]ᵢ or √(2/D)·[cos(ωᵢᵀz + bᵢ), sin(ωᵢᵀz + bᵢ)]ᵢ, z = (x, e_a).

    Args:
        observation_space, action_space: a Box (or Discrete, encoded as its index) and Discrete.
        num_features: D, the length of φ; with ``sine`` D/2 frequencies, so D must be even
            (an odd D raises ``ValueError``). The scale √(2/D) makes φ(z)ᵀφ(z) = 1 = k(z, z)
            exactly for cos-sin, in expectation for cosine-only.
        kernel: ``gaussian``, ``laplace`` or ``cauchy`` (see :func:`sample_frequencies`).
        sine: the cosine-sine variant (thesis "gaussian2") instead of cosine-only ("gaussian1").
        bandwidth: kernel length scale ℓ, in the units of the observation: ω = ω₀/ℓ, so
            ``gaussian`` approximates exp(−‖z − z'‖²/(2ℓ²)). It scales the one-hot action part
            of z too: two actions at the same x are √2 apart (kernel exp(−1/ℓ²) for gaussian).
        seed: seed of the frequencies and phases, independent of the run seed.
        max_transitions: the most transitions ADAPT keeps for its K×K fit when
            ``algorithm.buffer_size`` is null (memory stays bounded).
    """

    joint_rules = (
        Joint(
            ("num_features", "sine"),
            lambda num_features, sine: not sine or num_features % 2 == 0,
            "even with {prefix}sine=true",
        ),
    )

    def __init__(
        self,
        observation_space: gym.Space,
        action_space: gym.Space,
        num_features: Annotated[int, integer(1)] = 30,
        kernel: Literal["gaussian", "laplace", "cauchy"] = "gaussian",
        sine: bool = True,
        bandwidth: Annotated[float, number(0.0, low_open=True)] = 1.0,
        seed: Annotated[int, integer(0)] = 0,
        max_transitions: Annotated[int, integer(1)] = 100_000,
    ) -> None:
        check_joint(type(self), "features.", num_features=num_features, sine=sine)
        self.n_actions = int(action_space.n)
        self.obs_dim = int(np.prod(observation_space.shape)) if observation_space.shape else 1
        self.dim = num_features
        self.sine = sine
        n_freq = num_features // 2 if sine else num_features
        rng = np.random.default_rng(seed)
        input_dim = self.obs_dim + self.n_actions
        self.omega = torch.as_tensor(
            sample_frequencies(kernel, (input_dim, n_freq), bandwidth, rng)
        )
        self.phase = torch.as_tensor(rng.uniform(0.0, 2.0 * np.pi, n_freq))
        self.scale = np.sqrt(2.0 / num_features)
        self.max_transitions = max_transitions

    def dataset(self, capacity: int | None, trim_excess: bool = False) -> TransitionBuffer:
        bound = capacity if capacity is not None else self.max_transitions
        return TransitionBuffer(bound, trim_excess and capacity is not None)

    def encode_all(self, obs: np.ndarray) -> Tensor:
        x = torch.as_tensor(np.asarray(obs, dtype=np.float64).reshape(-1, self.obs_dim))
        m = len(x)
        eye = torch.eye(self.n_actions, dtype=torch.float64)
        z = torch.cat(
            [x[:, None, :].expand(m, self.n_actions, self.obs_dim), eye.expand(m, -1, -1)], dim=2
        )
        angle = z @ self.omega + self.phase
        parts = [torch.cos(angle), torch.sin(angle)] if self.sine else [torch.cos(angle)]
        return self.scale * torch.cat(parts, dim=2)
