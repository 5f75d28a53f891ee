# @package _global_
# ADAPT itself (ridge fit, consistent J, count bonus, natural steps after every episode:
# _bsuite_adapt_natural.yaml) on bsuite's deep_sea sweep, scored by the bsuite stage.
#   python -m adapt.train experiment=bsuite_deep_sea_adapt_natural n=10
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_adapt_natural   # bsuite's sweep
defaults:
  - _bsuite_adapt_natural

experiment_name: bsuite_deep_sea_adapt_natural

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  sweeps:
  - ''
  smoke: seed=0 n=10,12
