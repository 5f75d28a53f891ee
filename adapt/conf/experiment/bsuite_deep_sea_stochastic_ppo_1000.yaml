# @package _global_
# PPO (stable-baselines3 defaults; experiment=bsuite_deep_sea_ppo) on bsuite's deep_sea_stochastic
# sweep (_bsuite_stochastic.yaml), every size N = 10..50 cut at 1,000 episodes (1,000·N steps)
# instead of bsuite's 10,000, as PPO's deep_sea group at N = 28..50 is: the whole budget would
# take ~10 h of this machine (deep_sea's PPO groups: 34,757 s at N = 10..26 alone). An unsolved
# run of this group says only that PPO needs more than 1,000 episodes there: pipelines/bsuite.py
# names its agent ppo@1000 and pipelines/beyond.py reports it as that lower bound.
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_stochastic_ppo_1000
defaults:
  - bsuite_deep_sea_ppo
  - _bsuite_stochastic

experiment_name: bsuite_deep_sea_stochastic_ppo_1000
total_timesteps: ${adapt.mul:${n},1000}

# How the DVC pipeline runs this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  sweeps:
  - ''
  smoke: seed=0 n=10
