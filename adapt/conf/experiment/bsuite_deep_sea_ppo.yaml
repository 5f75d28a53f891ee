# @package _global_
# PPO (stable-baselines3 defaults) on bsuite's deep_sea sweep, a peer of experiment=bsuite_deep_sea
# (issue 14); dvc.yaml runs it as two run groups: bsuite_deep_sea_ppo_n10_26 (N = 10..26, the whole
# budget: an unsolved run takes all 10,000·N steps) and bsuite_deep_sea_ppo_1000 (N = 28..50, cut
# at 1,000 episodes):
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_ppo
defaults:
  - _bsuite
  - override /algorithm: ppo

experiment_name: bsuite_deep_sea_ppo
