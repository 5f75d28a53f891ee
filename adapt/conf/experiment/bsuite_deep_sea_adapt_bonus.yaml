# @package _global_
# bsuite's deep_sea sweep (_bsuite_model_based.yaml: sizes, seeds, budget, batches, Adam) run
# by ADAPT with the count bonus (issue 14): the thesis' ADAPT given the explorer's optimism:
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_adapt_bonus
defaults:
  - _bsuite_model_based
  - override /algorithm: adapt

experiment_name: bsuite_deep_sea_adapt_bonus

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  sweeps:
  - ''
  smoke: seed=0 n=10,12
