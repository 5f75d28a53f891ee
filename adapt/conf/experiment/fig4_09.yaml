# @package _global_
# Figure 4.9: Counting (left) and ADAPT (right) on FrozenLake 4x4 (slippery), 1,000 steps of
# data, lr 0.01 (thesis §4.2). ADAPT: python -m adapt.train --multirun experiment=fig4_09
# Counting: python -m adapt.train --multirun experiment=fig4_09 algorithm=counting
defaults:
  - _sweep
  - override /env: frozenlake
  - override /algorithm: adapt
  - override /features: onehot
  - override /optimizer: adam

experiment_name: fig4_09
n: 4
total_timesteps: 1000
optimizer:
  lr: 0.01
sweep:
  panels:
    Counting: [algorithm=counting]
    ADAPT: [algorithm=adapt]
hydra:
  sweeper:
    params:
      # a batch larger than the 1,000-step budget is the same run as a batch of 1,000
      algorithm.batch_size: int(interval(10, 1000))
      algorithm.epochs: int(interval(1, 100))

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  # the claims of reports/claims.md its studies decide (pipelines/claims/thesis.py)
  claims: {4: true}
  contour:
    title: 'Figure 4.9: Contour plots of the counting (LHS) and ADAPT (RHS) algorithms'
  smoke: hydra.sweeper.n_trials=3 sweep.seeds=1
