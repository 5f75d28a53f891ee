# @package _global_
# Shared by the contour presets (fig*.yaml): the resumable Optuna sweeper of
# hydra_plugins/adapt_sweeper over batch size x epochs per batch. README, "Sweeps".
defaults:
  - override /hydra/sweeper: adapt_optuna

progress: false
sweep:
  seeds: 3          # seeds per trial; the objective is the mean of their final returns
  panels: null      # label -> overrides of each study drawn in the contour PNG

hydra:
  sweeper:
    sampler:
      seed: 0       # re-seeded from the trial number, so a resumed study proposes new points
    n_trials: 50
    params:
      algorithm.batch_size: int(interval(200, 5000))
      algorithm.epochs: int(interval(1, 100))
