"""The DVC pipeline's stages (dvc.yaml): run, sweep, tables, figures and the claims report."""

import adapt  # noqa: F401  (first: pins numpy's and torch's CPU dispatch, adapt/cpu_dispatch.py)
