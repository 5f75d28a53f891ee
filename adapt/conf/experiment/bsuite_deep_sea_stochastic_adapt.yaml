# @package _global_
# ADAPT itself (ridge fit, consistent J, count bonus, natural steps after every episode:
# _bsuite_adapt_natural.yaml) on bsuite's deep_sea_stochastic sweep (_bsuite_stochastic.yaml),
# with its own best step in phase 8 of benchmarks/exploration.md (eta = 10; 30 on deep_sea).
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_stochastic_adapt
defaults:
  - _bsuite_adapt_natural
  - _bsuite_stochastic

experiment_name: bsuite_deep_sea_stochastic_adapt

algorithm:
  natural_step: 10

# How the DVC pipeline runs this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  sweeps:
  - ''
  smoke: seed=0 n=10,12
