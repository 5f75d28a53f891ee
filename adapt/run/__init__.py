"""One run: the CLI (``python -m adapt.train``), config validation, names, the build of a run
from its config and MLflow tracking (the only module that talks to MLflow)."""
