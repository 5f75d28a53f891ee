# @package _global_
# Random Fourier Features of (state, one-hot action) (thesis §4.3.1)
names:
  features: rff
features:
  _target_: adapt.core.features.rff.RandomFourierFeatures
  num_features: 30
  kernel: gaussian   # gaussian | laplace | cauchy (distribution of the frequencies, thesis labels)
  sine: true         # cosine-sine ("gaussian2") or cosine-only ("gaussian1")
  bandwidth: 2.0        # length scale; see README (scan on Temperature Control)
  seed: 0
  max_transitions: 100000   # bound of the data kept when algorithm.buffer_size is null
