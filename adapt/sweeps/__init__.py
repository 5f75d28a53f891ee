"""Sweeps: Optuna study names and storages and the contour drawing of a study (the sweeper
itself is the Hydra plugin ``hydra_plugins/adapt_sweeper``)."""
