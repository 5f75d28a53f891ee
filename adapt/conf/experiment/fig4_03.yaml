# @package _global_
# Figure 4.3 (thesis §4.1.2, Appendix A.2): sample efficiency on FrozenLake, exploitation-only.
# One dataset of each size (800,1000,2000,5000,10000 steps) from the uniform policy, then 1,000 epochs
# (Adam, lr 0.01, γ 0.99); ADAPT (both objectives) versus Counting; 10 runs.
#   python -m adapt.train --multirun experiment=fig4_03 algorithm=adapt 'algorithm.objective=printed,consistent'
#   python -m adapt.train --multirun experiment=fig4_03 algorithm=counting
defaults:
  - override /env: frozenlake
  - override /features: onehot
  - override /optimizer: adam

experiment_name: fig4_03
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
      total_timesteps: 800,1000,2000,5000,10000
      seed: range(10)

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  # the claims of reports/claims.md its runs decide (pipelines/claims/thesis.py)
  claims: {2: true}
  sweeps:
  - algorithm=adapt algorithm.objective=printed,consistent
  - algorithm=counting
  smoke: seed=0,1 algorithm.epochs=100 total_timesteps=800,10000
  figures:
    fig4_03:
      title: 'Figure 4.3: Frozen Lake sample efficiency'
      panels:
      - total_timesteps
      xlabel: Epochs
