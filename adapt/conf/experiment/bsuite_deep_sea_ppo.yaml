# @package _global_
# PPO (stable-baselines3 defaults) on bsuite's deep_sea sweep, a peer of experiment=bsuite_deep_sea
# in the same MLflow experiment (issue 14):
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_ppo
defaults:
  - _bsuite
  - override /algorithm: ppo
