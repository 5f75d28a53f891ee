"""``hydra/sweeper=adapt_optuna``: the Hydra Optuna sweeper made resumable (see adapt/sweep.py)."""
