# @package _global_
# Figures 4.35 (J per epoch) and 4.36 (reward per epoch) (thesis §4.3.2, Appendix A.8):
# Temperature Control, exploitation-only: 10,000 steps from the uniform policy, then 100 epochs at
# lr 0.01 (Adam), for the six RFF variants — gaussian / laplace / cauchy frequencies, cosine-only
# ("gaussian1") or cosine-sine ("gaussian2") — with 30 features; both ADAPT objectives; 10 runs
# (the captions; the text says five). The sampled greedy return is evaluated every epoch. Each
# run draws its own random features (features.seed = seed).
#   python -m adapt.train --multirun experiment=fig4_35
defaults:
  - override /env: temperature
  - override /algorithm: adapt
  - override /features: rff
  - override /optimizer: adam

experiment_name: fig4_35
progress: false
total_timesteps: 10000
algorithm:
  offline: true
  epochs: 100
  gamma: 0.99
optimizer:
  lr: 0.01
features:
  num_features: 30
  seed: ${seed}
eval:
  every_epochs: 1

hydra:
  sweeper:
    params:
      features.kernel: gaussian,laplace,cauchy
      features.sine: false,true
      algorithm.objective: printed,consistent
      seed: range(10)

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  # the claims of reports/claims.md its runs decide (pipelines/claims/thesis.py)
  claims: {10: rff variants}
  sweeps:
  - algorithm=adapt
  smoke: seed=0,1 algorithm.epochs=50 eval.every_epochs=5
  figures:
    fig4_35:
      title: 'Figure 4.35: Average J versus number of epochs (lr=0.01)'
      panels:
      - label
      curves:
      - features.kernel
      - features.sine
      metric: train/objective
      xlabel: Epochs
      ylabel: Average J
      optimum: false
      curve_name: kernel
    fig4_36:
      title: 'Figure 4.36: Average Reward versus number of epochs (lr=0.01)'
      panels:
      - label
      curves:
      - features.kernel
      - features.sine
      metric: eval/return
      xlabel: Epochs
      curve_name: kernel
  benchmark_kinds: [rff-offline]   # benchmarks/overhead.py's run kinds taken from this group
