# one-hot features of (state, action): tabular envs
_target_: adapt.features.onehot.OneHotFeatures
dense: false   # true: the literal |S||A|-sized formulas (slow; for checks)
