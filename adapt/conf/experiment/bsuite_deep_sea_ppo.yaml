# @package _global_
# PPO (stable-baselines3 defaults) on bsuite's deep_sea sweep, a peer of experiment=bsuite_deep_sea
# (issue 14); dvc.yaml runs it as three run groups of sizes, bsuite_deep_sea_ppo_n10_26, _n28_40
# and _n42_50 (an unsolved run takes all 10,000·N steps):
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_ppo
defaults:
  - _bsuite
  - override /algorithm: ppo

experiment_name: bsuite_deep_sea_ppo
