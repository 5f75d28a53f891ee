# @package _global_
# Shared by the Deep Sea contour presets (figures 4.14-4.25, 4.29, 4.30; thesis §4.2.1): the
# Optuna sweep of _sweep.yaml over batch size x epochs on Deep Sea, 10,000 episodes (10,000·N
# steps; protocol=thesis_code: the thesis code's Deep Sea, 10,000·(N-1) steps, and its
# algorithms). Each preset sets its algorithm, N and learning rate. A figure's panels are the
# studies of the Deep Sea contour presets of its N (Counting and ADAPT), each ADAPT study once
# per objective, under both protocols (pipelines/contour.py).
defaults:
  - _sweep
  - override /env: deepsea
  - override /features: onehot
  - override /optimizer: adam

# How the DVC pipeline runs and draws these groups (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  # smoke: text and thesis_code studies alike get 500·N steps
  smoke: hydra.sweeper.n_trials=3 sweep.seeds=1 total_timesteps='\${adapt.mul:\${n},500}'
