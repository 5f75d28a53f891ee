# @package _global_
# PPO (stable-baselines3 defaults) on bsuite's deep_sea sweep, a peer of experiment=bsuite_deep_sea
# (issue 14), in a run group of its own (dvc.yaml run@bsuite_deep_sea_ppo):
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_ppo
defaults:
  - _bsuite
  - override /algorithm: ppo

experiment_name: bsuite_deep_sea_ppo
