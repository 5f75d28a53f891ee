"""The Python API: one run (:func:`train`) or one sweep (:func:`sweep`) from a script or a
notebook, checked, trained and tracked in MLflow exactly as ``python -m adapt.train`` (or the
``adapt-train`` console script) does::

    from adapt.api import sweep, train

    run = train(["env=deepsea", "n=5", "total_timesteps=2000", "progress=false"])
    print(run.metrics, run.run_id)

A user's own envs, agents and presets come in through their config folder, Hydra's
``hydra.searchpath=[file://<dir>]`` among the overrides.
"""

from adapt.run.api import RunResult, compose, train
from adapt.sweeps.api import SweepResult, sweep

__all__ = ["RunResult", "SweepResult", "compose", "sweep", "train"]
