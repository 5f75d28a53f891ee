# @package _global_
# PPO on bsuite's deep_sea sweep (experiment=bsuite_deep_sea_ppo), sizes N = 10..26 with the whole
# 10,000 episodes: one of PPO's two run groups (the other: N = 28..50 cut at 1,000 episodes). An
# unsolved run takes all 10,000·N steps, at
# ~400 steps/s a core here (2026-12-17): ~4 h on 2 cores for the group.
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_ppo_n10_26
defaults:
  - bsuite_deep_sea_ppo

experiment_name: bsuite_deep_sea_ppo_n10_26

hydra:
  sweeper:
    params:
      n: range(10,27,2)

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  sweeps:
  - ''
  smoke: seed=0 n=10
