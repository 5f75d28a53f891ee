# @package _global_
# bsuite's deep_sea_stochastic sweep (_bsuite_stochastic.yaml) by its best explorer in phase 8 of
# benchmarks/exploration.md (sizes bsuite does not score: 15, 25, 41): Counting with the count
# bonus and natural steps (eta = 10, 10 steps) after every episode (batch_size = N steps).
#   python -m adapt.train experiment=bsuite_deep_sea_stochastic n=10
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_stochastic   # bsuite's sweep
defaults:
  - _bsuite_model_based
  - _bsuite_stochastic

experiment_name: bsuite_deep_sea_stochastic

algorithm:
  natural_step: 10
  batch_size: ${n}     # one episode: Deep Sea's episodes all last N steps
  epochs: 10

# How the DVC pipeline runs this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  sweeps:
  - ''
  smoke: seed=0 n=10,12
