# @package _global_
# Figure 4.5 (thesis §4.1.2, Appendix A.2): sample efficiency on Taxi, exploitation-only.
# One dataset of each size (80000,100000 steps) from the uniform policy, then 1,000 epochs
# (Adam, lr 0.01, γ 0.99); ADAPT (both objectives) versus Counting; 10 runs.
#   python -m adapt.train --multirun experiment=fig4_05 algorithm=adapt 'algorithm.objective=printed,consistent'
#   python -m adapt.train --multirun experiment=fig4_05 algorithm=counting
defaults:
  - override /env: taxi
  - override /features: onehot
  - override /optimizer: adam

experiment_name: fig4_05
progress: false
algorithm:          # keys shared by ADAPT and Counting
  offline: true
  epochs: 1000
  gamma: 0.99
optimizer:
  lr: 0.01

hydra:
  sweeper:
    params:
      total_timesteps: 80000,100000
      seed: range(10)

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  # the claims of reports/claims.md its runs decide (pipelines/claims/thesis.py)
  claims: {2: true}
  sweeps:
  - algorithm=adapt algorithm.objective=printed,consistent
  - algorithm=counting
  smoke: seed=0,1 algorithm.epochs=100
  figures:
    fig4_05:
      title: 'Figure 4.5: Taxi sample efficiency'
      panels:
      - total_timesteps
      xlabel: Epochs
