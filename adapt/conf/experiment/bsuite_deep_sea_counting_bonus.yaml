# @package _global_
# bsuite's deep_sea experiment run by the Counting explorers of issue 14: Counting with the count
# bonus, natural policy gradient steps (η = 10) and Adam, on bsuite's sweep
# (_bsuite_model_based.yaml). The best explorer has bsuite's name (docs/guide/exploration.md).
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_counting_bonus   # Adam
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_counting_bonus algorithm.natural_step=10
defaults:
  - _bsuite_model_based

experiment_name: bsuite_deep_sea_counting_bonus

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  sweeps:
  - algorithm=counting exploration=bonus algorithm.natural_step=10   # benchmarks/exploration.md, phase 5
  - algorithm=counting exploration=bonus
  smoke: seed=0 n=10,12
