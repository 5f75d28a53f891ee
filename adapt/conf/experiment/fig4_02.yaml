# @package _global_
# Figure 4.2 (thesis §4.1.1, Appendix A.1): the Counting algorithm, exploitation-only, SGD versus
# Adam on FrozenLake, CliffWalking and Taxi: datasets of 5,000 / 20,000 / 75,000 steps from the
# uniform policy, 1,000 epochs at lr 0.01, γ 0.99; 10 runs.
#   python -m adapt.train --multirun experiment=fig4_02
# The pipeline also runs Counting on the true model (algorithm.perfect_model=true, Adam) as a
# reference line, since §4.1 speaks of "a perfect model of the environment".
defaults:
  - override /algorithm: counting
  - override /features: onehot

experiment_name: fig4_02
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
      seed: range(10)

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  # the claims of reports/claims.md its runs decide (pipelines/claims/thesis.py)
  claims: {1: true}
  sweeps:
  - algorithm=counting
  - algorithm=counting algorithm.perfect_model=true optimizer=adam
  smoke: seed=0,1 algorithm.epochs=100
  figures:
    fig4_02:
      title: 'Figure 4.2: Counting Algorithm: SGD versus Adam (exploitation-only)'
      panels:
      - env.id
      curves:
      - label
      - optimizer._target_
      xlabel: Epochs
