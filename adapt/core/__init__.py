"""The core: envs, feature maps, objectives, algorithms, data and evaluation.

Pure computation: nothing here imports the run layer (:mod:`adapt.run`), the sweeps
(:mod:`adapt.sweeps`) or the pipelines, and nothing here talks to MLflow or Optuna.
"""
