"""``hydra/sweeper=adapt_optuna``: resumable Optuna sweeps on Hydra's public Sweeper interface.

Modules (those starting with ``_`` hold the heavy imports: Hydra's plugin scan skips them):
``config`` (the structured config), ``sweeper`` (the plugin class), ``_space`` (sweep syntax to
Optuna distributions), ``_sampler`` (per-trial seeding, no repeats), ``_owners`` (who runs a
trial, heartbeats, stale trials), ``_study`` (opening and checking a study, settling trials),
``_runs`` (the MLflow parent run) and ``_loop`` (the batches).
"""
