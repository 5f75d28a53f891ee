"""Feature maps φ(x, a) ∈ R^K (the ``features`` config group)."""

from adapt.features.base import Features
from adapt.features.onehot import OneHotFeatures
from adapt.features.rff import RandomFourierFeatures

__all__ = ["Features", "OneHotFeatures", "RandomFourierFeatures"]
