# @package _global_
# bsuite's deep_sea sweep (experiment=bsuite_deep_sea: sizes, seeds, budget, batches, Adam) run
# by Counting without exploration (issue 14): the thesis' Counting, the reference the explorers
# are measured against. A run group of its own (dvc.yaml run@bsuite_deep_sea_counting) since
# an unsolved run uses the whole 10,000 episodes:
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_counting
defaults:
  - bsuite_deep_sea
  - override /exploration: none

experiment_name: bsuite_deep_sea_counting

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  sweeps:
  - ''
  smoke: seed=0 n=10,12
