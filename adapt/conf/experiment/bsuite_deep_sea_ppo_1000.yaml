# @package _global_
# PPO on bsuite's deep_sea sweep (experiment=bsuite_deep_sea_ppo) at N = 28..50, each run cut at
# 1,000 episodes (1,000·N steps) instead of bsuite's 10,000: an unsolved PPO run takes all its
# steps, and here PPO makes ~400 steps/s a core (2026-12-17; SB3's own loop ~620), so the whole
# budget at N = 28..50 would be ~9 h on 2 cores. An unsolved run of this group says only that PPO
# needs more than 1,000 episodes there: pipelines/bsuite.py names its agent ppo@1000 (bsuite's
# find_solution: not finished) and pipelines/beyond.py reports it as that lower bound, as it does
# rlberry's UCBVI cut at 1,000 at the same sizes. N = 10..26: the other group of PPO's preset.
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_ppo_1000
defaults:
  - bsuite_deep_sea_ppo

experiment_name: bsuite_deep_sea_ppo_1000
total_timesteps: ${adapt.mul:${n},1000}

hydra:
  sweeper:
    params:
      n: range(28,51,2)

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  sweeps:
  - ''
  smoke: seed=0 n=28
