# @package _global_
# Figure 4.39: online ADAPT on Temperature Control (thesis §4.3) with Gaussian cosine-sine
# random Fourier features (30 features, "gaussian2"); 20,000 steps (Figure 4.40), lr 0.01
# (Appendix A.10). python -m adapt.train --multirun experiment=fig4_39
defaults:
  - _sweep
  - override /env: temperature
  - override /algorithm: adapt
  - override /features: rff
  - override /optimizer: adam

experiment_name: fig4_39
total_timesteps: 20000
optimizer:
  lr: 0.01
features:
  num_features: 30
  kernel: gaussian
  sine: true
hydra:
  sweeper:
    params:
      # below 500 a trial costs minutes per seed (100 epochs x 40+ batches of RFF ridge fits)
      algorithm.batch_size: int(interval(500, 5000))
      algorithm.epochs: int(interval(1, 100))

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  # the claims of reports/claims.md its studies decide (pipelines/claims/thesis.py)
  claims: {11: true}
  contour:
    title: 'Figure 4.39: Temperature Control Environment: Contour Plot'
  smoke: hydra.sweeper.n_trials=3 sweep.seeds=1 total_timesteps=5000
