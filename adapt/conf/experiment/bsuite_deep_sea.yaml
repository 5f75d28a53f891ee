# @package _global_
# bsuite's deep_sea experiment run by its best explorer (issue 33): ADAPT itself -- the ridge fit,
# the consistent J, the count bonus and natural steps after every episode
# (_bsuite_adapt_natural.yaml) -- on bsuite's sweep, scored by the bsuite stage: score 1.0 and
# the fewest episodes of every explorer run (reports/beyond.md). The Counting explorers of
# issue 14 have a preset of their own (docs/guide/exploration.md).
#   python -m adapt.train experiment=bsuite_deep_sea n=10
#   python -m adapt.train --multirun experiment=bsuite_deep_sea   # bsuite's sweep
defaults:
  - _bsuite_adapt_natural

experiment_name: bsuite_deep_sea

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  sweeps:
  - ''
  smoke: seed=0 n=10,12
