# @package _global_
# Issue 14's last goal, beyond bsuite's sizes: Deep Sea at N = 100 (mapping_seed 42, 10,000
# episodes, 5 seeds), by the explorer of _bsuite_model_based.yaml (Counting + bonus; its sweep
# below gives it natural steps, algorithm.natural_step=10, the explorer that solves the sweep).
# bsuite's find_solution decides each run; N = 100 is in no bsuite score (pipelines/bsuite.py:
# solutions_unscored.csv), and pipelines/beyond.py reports it on its own.
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_counting_bonus_n100 algorithm.natural_step=10
defaults:
  - _bsuite_model_based

experiment_name: bsuite_deep_sea_counting_bonus_n100
n: 100

hydra:
  sweeper:
    params:
      n: 100

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  sweeps:
  - algorithm.natural_step=10
  smoke: seed=0
