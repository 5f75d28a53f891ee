# @package _global_
# Figures 4.37 (J per epoch) and 4.38 (reward per epoch) (thesis §4.3.2, Appendix A.9):
# Temperature Control, exploitation-only, learning-rate sensitivity of ADAPT with the cosine-sine
# Gaussian RFF ("gaussian2", 30 features): 10,000 steps, then 100 epochs at lr 0.001, 0.01, 0.1
# and 1 (Adam); both objectives; 5 runs. The sampled greedy return is evaluated every epoch.
#   python -m adapt.train --multirun experiment=fig4_37
defaults:
  - override /env: temperature
  - override /algorithm: adapt
  - override /features: rff
  - override /optimizer: adam

experiment_name: fig4_37
progress: false
total_timesteps: 10000
algorithm:
  offline: true
  epochs: 100
  gamma: 0.99
features:
  num_features: 30
  kernel: gaussian
  sine: true
  seed: ${seed}
eval:
  every_epochs: 1

hydra:
  sweeper:
    params:
      optimizer.lr: 0.001,0.01,0.1,1.0
      algorithm.objective: printed,consistent
      seed: range(5)

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  # the claims of reports/claims.md its runs decide (pipelines/claims/thesis.py)
  claims: {10: learning rates}
  sweeps:
  - algorithm=adapt
  smoke: seed=0,1 algorithm.epochs=50 eval.every_epochs=5
  figures:
    fig4_37:
      title: 'Figure 4.37: Average J versus number of epochs (gaussian2)'
      panels:
      - label
      curves:
      - optimizer.lr
      metric: train/objective
      xlabel: Epochs
      ylabel: Average J
      optimum: false
    fig4_38:
      title: 'Figure 4.38: Average Reward versus number of epochs (gaussian2)'
      panels:
      - label
      curves:
      - optimizer.lr
      metric: eval/return
      xlabel: Epochs
