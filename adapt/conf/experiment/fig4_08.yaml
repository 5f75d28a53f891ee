# @package _global_
# Figure 4.8 (thesis §4.1.3, Appendix A.3): learning-rate sensitivity on Taxi, exploitation-only.
# One dataset of 75,000 steps (the env default) from the uniform policy, then 1,000 epochs with Adam
# at learning rates 0.001, 0.01, 0.1 and 1 ("rates up to 1"), γ 0.99; ADAPT (both objectives) and
# Counting; 10 runs.
#   python -m adapt.train --multirun experiment=fig4_08 algorithm=adapt 'algorithm.objective=printed,consistent'
#   python -m adapt.train --multirun experiment=fig4_08 algorithm=counting
defaults:
  - override /env: taxi
  - override /features: onehot
  - override /optimizer: adam

experiment_name: fig4_08
progress: false
algorithm:          # keys shared by ADAPT and Counting
  offline: true
  epochs: 1000
  gamma: 0.99

hydra:
  sweeper:
    params:
      optimizer.lr: 0.001,0.01,0.1,1.0
      seed: range(10)

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  # the claims of reports/claims.md its runs decide (pipelines/claims/thesis.py)
  claims: {3: true}
  sweeps:
  - algorithm=adapt algorithm.objective=printed,consistent
  - algorithm=counting
  smoke: seed=0,1 algorithm.epochs=100
  figures:
    fig4_08:
      title: 'Figure 4.8: Taxi (learning rates)'
      panels:
      - label
      curves:
      - optimizer.lr
      xlabel: Epochs
  benchmark_kinds: [one-hot-offline-counting]   # benchmarks/overhead.py's run kinds taken from this group
