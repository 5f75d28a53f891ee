# @package _global_
# bsuite's deep_sea sweep (_bsuite_model_based.yaml: sizes, seeds, budget, batches, Adam) run
# by Counting without exploration (issue 14): the thesis' Counting, the reference the explorers
# are measured against. A run group of its own since an unsolved run uses the whole 10,000
# episodes:
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_counting
defaults:
  - _bsuite_model_based
  - override /exploration: none

experiment_name: bsuite_deep_sea_counting

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  sweeps:
  - ''
  smoke: seed=0 n=10,12
