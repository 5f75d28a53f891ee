"""ADAPT: reference implementation of the thesis' algorithms, envs and experiments.

The configs ship inside the package (``adapt/conf/``, :data:`adapt.run.config.CONF_DIR`); the
command line is ``python -m adapt.train`` (README, "Quick start" and "Architecture").
"""

__version__ = "0.1.0"
