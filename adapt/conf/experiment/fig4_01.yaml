# @package _global_
# Figure 4.1 (thesis §4.1.1, Appendix A.1): ADAPT, exploitation-only, SGD versus Adam on
# FrozenLake, CliffWalking and Taxi. One dataset per run of the env's A.1 budget (5,000 / 20,000 /
# 75,000 steps: the env defaults) collected by the uniform policy, then 1,000 epochs of policy
# optimisation at lr 0.01, γ 0.99; 10 runs; both ADAPT objectives (printed and consistent J).
#   python -m adapt.train --multirun experiment=fig4_01          # the thesis' 120 runs
# The DVC pipeline adds the profile's overrides (pipeline.smoke below: 2 seeds, fewer epochs).
defaults:
  - override /algorithm: adapt
  - override /features: onehot

experiment_name: fig4_01
progress: false
algorithm:
  offline: true
  epochs: 1000
  gamma: 0.99
optimizer:
  lr: 0.01

hydra:
  sweeper:
    params:
      env: frozenlake,cliffwalking,taxi
      optimizer: sgd,adam
      algorithm.objective: printed,consistent
      seed: range(10)

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  # the claims of reports/claims.md its runs decide (pipelines/claims/thesis.py)
  claims: {1: true}
  sweeps:
  - algorithm=adapt
  smoke: seed=0,1 algorithm.epochs=100
  figures:
    fig4_01:
      title: 'Figure 4.1: ADAPT: SGD versus Adam (exploitation-only)'
      panels:
      - env.id
      curves:
      - label
      - optimizer._target_
      xlabel: Epochs
