"""Feature maps φ(x, a) ∈ R^K (the ``features`` config group)."""

from adapt.core.features.base import Features
from adapt.core.features.onehot import OneHotFeatures
from adapt.core.features.rff import RandomFourierFeatures

__all__ = ["Features", "OneHotFeatures", "RandomFourierFeatures"]
