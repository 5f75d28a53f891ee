# @package _global_
# ADAPT itself as bsuite's deep_sea explorer (issue 33): the ridge fit (λ = 0.01) with the
# consistent J on one-hot features, the count bonus (β = 0.005) and natural policy gradient steps
# (η = 30), updating after every episode (batch_size = N steps: one Deep Sea episode) with 10
# natural steps per update, on bsuite's sweep (_bsuite_model_based.yaml: sizes, seeds, the
# 10,000-episode budget, the stop once solved). The settings: phase 6 of
# benchmarks/exploration.md, chosen on sizes bsuite does not score (15, 25, 41). Shared by the
# run groups of this explorer: bsuite's sizes and N = 100.
defaults:
  - _bsuite_model_based
  - override /algorithm: adapt

algorithm:
  objective: consistent
  natural_step: 30
  batch_size: ${n}     # one episode: Deep Sea's episodes all last N steps
  epochs: 10
