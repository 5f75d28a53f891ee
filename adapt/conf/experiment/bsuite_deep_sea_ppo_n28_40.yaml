# @package _global_
# PPO on bsuite's deep_sea sweep (experiment=bsuite_deep_sea_ppo), sizes N = 28..40 only: one of
# three run groups of PPO's sweep (dvc.yaml run@bsuite_deep_sea_ppo_n28_40), each a few hours of
# CPU at most (an unsolved run takes all 10,000·N steps at ~1,300 steps/s), so that each fits a
# sitting; together the 21 sizes.
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_ppo_n28_40
defaults:
  - bsuite_deep_sea_ppo

experiment_name: bsuite_deep_sea_ppo_n28_40

hydra:
  sweeper:
    params:
      n: range(28,41,2)
