"""ADAPT: reference implementation of the thesis' algorithms, envs and experiments.

The configs ship inside the package (``adapt/conf/``, :data:`adapt.run.config.CONF_DIR`); the
command line is ``python -m adapt.train`` (or the ``adapt-train`` console script; README, "Quick
start" and "Architecture"), the Python API :mod:`adapt.api` (``train``, ``sweep``). A user's own
envs, agents and presets live in their own package and config folder (Hydra's
``hydra.searchpath=[file://<dir>]``).
"""

from adapt.cpu_dispatch import pin as _pin_cpu_dispatch

_pin_cpu_dispatch()  # before anything loads numpy or torch: adapt/cpu_dispatch.py

__version__ = "0.1.0"
