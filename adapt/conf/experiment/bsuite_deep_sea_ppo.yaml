# @package _global_
# PPO (stable-baselines3 defaults) on bsuite's deep_sea sweep, a peer of the explorers (issue 14);
# the pipeline runs it as two run groups that extend this preset: N = 10..26 with the whole budget
# (an unsolved run takes all 10,000·N steps) and N = 28..50 cut at 1,000 episodes:
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_ppo
defaults:
  - _bsuite
  - override /algorithm: ppo

experiment_name: bsuite_deep_sea_ppo
