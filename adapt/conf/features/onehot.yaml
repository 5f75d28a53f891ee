# @package _global_
# one-hot features of (state, action): tabular envs
names:
  features: onehot
features:
  _target_: adapt.core.features.onehot.OneHotFeatures
  dense: false   # true: the literal |S||A|-sized formulas (slow; for checks)
