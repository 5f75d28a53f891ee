"""Where sweep studies live and what they are called (README, "Sweeps", "Studies and storage").

Shared by the sweeper (``hydra_plugins/adapt_sweeper``) and ``python -m adapt.contour``, which
reads the studies only; it imports neither of them.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from omegaconf import DictConfig

from adapt.config import ConfigError
from adapt.tracking import home, sqlite_lock  # noqa: F401  (re-exported)

STORAGE_ENV = "ADAPT_SWEEP_STORAGE"
#: study user attr prefix of the study's MLflow parent run id (one per tracking store)
PARENT_ATTR = "adapt:mlflow_parent"


class SweepError(ConfigError):
    """Bad sweep input, reported in one line before any trial runs."""


def default_storage() -> str:
    """``$ADAPT_SWEEP_STORAGE`` or SQLite at ``<home>/optuna.db`` (:func:`adapt.tracking.home`)."""
    return os.environ.get(STORAGE_ENV) or f"sqlite:///{home() / 'optuna.db'}"


def resolve_storage(storage: str | None) -> str:
    """A usable SQLAlchemy URL; relative SQLite paths become absolute (one store, any cwd)."""
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError

    url = str(storage) if storage else default_storage()
    try:
        parsed = make_url(url)
    except ArgumentError as error:
        raise SweepError(f"hydra.sweeper.storage={url}: not a SQLAlchemy URL ({error})") from None
    if parsed.get_backend_name() == "sqlite":
        if not parsed.database or parsed.database == ":memory:":
            raise SweepError(f"hydra.sweeper.storage={url}: needs a file (a study must persist)")
        path = Path(parsed.database).expanduser()
        if not path.is_absolute():
            path = Path.cwd() / path
        if not path.parent.is_dir():
            raise SweepError(f"hydra.sweeper.storage={url}: folder {path.parent} does not exist")
        url = f"sqlite:///{path.resolve()}"
    return url


def redact(url: str) -> str:
    """The storage URL without its password (for logs and MLflow tags)."""
    from sqlalchemy.engine import make_url

    parsed = make_url(url)
    return parsed.render_as_string(hide_password=True) if parsed.password else url


def study_name_for(job_cfg: DictConfig) -> str:
    """``<experiment_name>/<algorithm>[-<objective>]/<env>[-n<N>]``, e.g.
    ``fig4_15/adapt-consistent/deepsea-n5``: the two ADAPT objectives never share a study."""
    from adapt.names import run_names

    return f"{job_cfg.experiment_name}/{run_names(job_cfg).condition}"


def parent_attr(tracking_uri: str) -> str:
    """The study user attr holding its parent run's id in the MLflow store ``tracking_uri``."""
    return f"{PARENT_ATTR}:{hashlib.sha1(tracking_uri.encode()).hexdigest()[:10]}"
