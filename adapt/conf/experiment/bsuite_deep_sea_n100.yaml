# @package _global_
# The best deep_sea explorer (ADAPT itself, _bsuite_adapt_natural.yaml) beyond bsuite's sizes:
# Deep Sea at N = 100 (mapping_seed 42, 10,000 episodes, 5 seeds). Issue 33's goal: solved within
# 300 episodes by 5/5 seeds. bsuite's find_solution decides each run; N = 100 is in no bsuite
# score (pipelines/bsuite.py: solutions_unscored.csv), and pipelines/beyond.py reports it on its
# own. Counting's has a preset of its own (docs/guide/exploration.md).
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_n100
defaults:
  - _bsuite_adapt_natural

experiment_name: bsuite_deep_sea_n100
n: 100

hydra:
  sweeper:
    params:
      n: 100

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  sweeps:
  - ''
  smoke: seed=0
