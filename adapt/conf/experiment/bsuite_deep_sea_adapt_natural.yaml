# @package _global_
# ADAPT itself as bsuite's deep_sea explorer (issue 33): the ridge fit (λ = 0.01) with the
# consistent J on one-hot features, the count bonus (β = 0.005) and natural policy gradient steps
# (η = 30), updating after every episode (batch_size = N steps: one Deep Sea episode) with 10
# natural steps per update, on bsuite's sweep (_bsuite_model_based.yaml: sizes, seeds, the
# 10,000-episode budget, the stop once solved). The settings: phase 6 of
# benchmarks/exploration.md, chosen on sizes bsuite does not score (15, 25, 41).
#   python -m adapt.train experiment=bsuite_deep_sea_adapt_natural n=10
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_adapt_natural   # bsuite's sweep
defaults:
  - _bsuite_model_based
  - override /algorithm: adapt

experiment_name: bsuite_deep_sea_adapt_natural

algorithm:
  objective: consistent
  natural_step: 30
  batch_size: ${n}     # one episode: Deep Sea's episodes all last N steps
  epochs: 10

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  sweeps:
  - ''
  smoke: seed=0 n=10,12
