"""Where sweep studies live and what they are called (README, "Sweeps", "Studies and storage").

Shared by the sweeper (``hydra_plugins/adapt_sweeper``) and ``python -m adapt.sweeps.contour``,
which reads the studies only; it imports neither of them.
"""

from __future__ import annotations

import hashlib
import os
import re
import unicodedata
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from omegaconf import DictConfig

from adapt.run.config import ConfigError
from adapt.run.tracking import home, redact, sqlite_lock  # noqa: F401  (sqlite_lock re-exported)

if TYPE_CHECKING:
    from optuna.storages import BaseStorage
    from optuna.trial import FrozenTrial

STORAGE_ENV = "ADAPT_SWEEP_STORAGE"
#: study user attr prefix of the study's MLflow parent run id (one per tracking store)
PARENT_ATTR = "adapt:mlflow_parent"
#: key of the PostgreSQL advisory lock under which a sweep creates the schema and its study
SCHEMA_LOCK_KEY = 0x4144415054  # "ADAPT"
#: the longest study name: the study's MLflow parent run is named after it (``runs.name`` is
#: ``VARCHAR(250)`` in MLflow's SQL stores; Optuna's ``study_name`` holds 512)
MAX_STUDY_NAME = 250
#: how a journal file's path ends (``hydra.sweeper.storage=/shared/sweeps/optuna.log``)
JOURNAL_SUFFIX = ".log"
#: a trial's user attr: its slot, the place in the study it takes (the sweeper's sampler seeds
#: its proposal from it; a trial asked after a cut-off one takes that one's slot)
SLOT_ATTR = "slot"
#: user attrs of a FAIL trial that never gave its objective (cut off, or skipped): its slot is free
FREEING_ATTRS = ("fail_reason", "skipped")


class SweepError(ConfigError):
    """Bad sweep input, reported in one line before any trial runs."""


def default_storage() -> str:
    """``$ADAPT_SWEEP_STORAGE`` or SQLite at ``<home>/optuna.db``
    (:func:`adapt.run.tracking.home`)."""
    return os.environ.get(STORAGE_ENV) or f"sqlite:///{home() / 'optuna.db'}"


def is_journal(storage: str) -> bool:
    """Whether ``storage`` names an Optuna journal file: a path (no ``://``) ending in
    :data:`JOURNAL_SUFFIX`, the spelling ``optuna-dashboard`` and Optuna's CLI read as well."""
    return "://" not in storage and storage.endswith(JOURNAL_SUFFIX)


def resolve_storage(storage: str | None) -> str:
    """A usable storage: a SQLAlchemy URL, or the absolute path of a journal file
    (:func:`is_journal`); relative SQLite and journal paths become absolute (one store, any
    cwd)."""
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError

    url = str(storage) if storage else default_storage()
    if is_journal(url):
        return str(_file_in_folder(url, Path(url)))
    try:
        parsed = make_url(url)
    except ArgumentError as error:
        raise SweepError(
            f"hydra.sweeper.storage={redact(url)}: not a SQLAlchemy URL ({redact(str(error))}) "
            f"nor a journal file (a path ending in {JOURNAL_SUFFIX})"
        ) from None
    if parsed.get_backend_name() == "sqlite":
        if not parsed.database or parsed.database == ":memory:":
            raise SweepError(
                f"hydra.sweeper.storage={redact(url)}: needs a file (a study must persist)"
            )
        url = f"sqlite:///{_file_in_folder(url, Path(parsed.database))}"
    return url


def _file_in_folder(url: str, path: Path) -> Path:
    """``path`` made absolute; a SweepError unless its folder exists and (for a journal file,
    whose lock files are made beside it) is writable."""
    path = Path(path).expanduser()
    if not path.is_absolute():
        path = Path.cwd() / path
    where = f"hydra.sweeper.storage={redact(url)}"
    if not path.parent.is_dir():
        raise SweepError(f"{where}: folder {path.parent} does not exist")
    if is_journal(url) and not os.access(path.parent, os.W_OK | os.X_OK):
        raise SweepError(f"{where}: folder {path.parent} is not writable")
    return path.resolve()


def open_storage(url: str) -> BaseStorage:
    """The Optuna storage of a resolved ``url`` (:func:`resolve_storage`): a journal file's
    ``JournalStorage`` (a file it cannot open or create is a one-line SweepError), else an
    ``RDBStorage`` (SQLite waits up to 120 s for a lock held by another sweep process); one
    written by another Optuna is a SweepError naming the command that upgrades it
    (:func:`storage_outdated`), never migrated here."""
    import optuna

    if is_journal(url):
        from optuna.storages.journal import JournalFileBackend

        try:
            return optuna.storages.JournalStorage(JournalFileBackend(url))
        except OSError as error:
            raise storage_error(url, error) from None
    engine_kwargs: dict[str, Any] = {}
    if url.startswith("sqlite"):
        engine_kwargs["connect_args"] = {"timeout": 120}
    try:
        return optuna.storages.RDBStorage(url, engine_kwargs=engine_kwargs)
    except RuntimeError:  # Optuna refuses a schema of another version; its versions say which
        probe = optuna.storages.RDBStorage(
            url, engine_kwargs, skip_compatibility_check=True, skip_table_creation=True
        )
        current, head = probe.get_current_version(), probe.get_head_version()
        if current == head:
            raise
        raise storage_outdated(url, current, head, current in probe.get_all_versions()) from None


@contextmanager
def schema_lock(url: str) -> Iterator[None]:
    """Serialise creating a store's schema and a study among sweeps started together: a file
    lock for SQLite (:func:`sqlite_lock`), an advisory lock for PostgreSQL, where two first users
    race in Optuna's ``CREATE TYPE studydirection`` (UniqueViolation, Optuna issue 1092); other
    databases and journal files (whose appends are locked by Optuna) are not serialised."""
    if is_journal(url):
        yield
        return
    if url.startswith("sqlite"):
        with sqlite_lock(url):
            yield
        return
    import sqlalchemy
    from sqlalchemy.pool import NullPool

    if sqlalchemy.engine.make_url(url).get_backend_name() != "postgresql":
        yield
        return
    engine = sqlalchemy.create_engine(url, poolclass=NullPool)
    try:
        with engine.connect() as connection:
            lock = sqlalchemy.text("SELECT pg_advisory_lock(:key)")
            connection.execute(lock, {"key": SCHEMA_LOCK_KEY})
            try:
                yield
            finally:
                unlock = sqlalchemy.text("SELECT pg_advisory_unlock(:key)")
                connection.execute(unlock, {"key": SCHEMA_LOCK_KEY})
    finally:
        engine.dispose()


def storage_error(url: str, error: BaseException) -> SweepError:
    """One line for a store that cannot be reached or refuses us (bad password, no password,
    no such database): the driver's own first line, the URL without its password."""
    reason = str(getattr(error, "orig", None) or error)
    lines = [" ".join(line.split()) for line in reason.splitlines() if line.strip()]
    first = next((line for line in lines if "FATAL" in line), lines[0] if lines else "")
    return SweepError(f"hydra.sweeper.storage={redact(url)}: cannot open: {redact(first)}")


def storage_outdated(url: str, current: str, head: str, known: bool) -> SweepError:
    """One line for a study storage whose schema (revision ``current``) another Optuna wrote:
    an older one's (``known``: a revision of this Optuna's migrations) names the command that
    upgrades it in place, never run here (the storage may be shared with older sweeps)."""
    import shlex

    import optuna

    from adapt.run.tracking import program

    where = f"hydra.sweeper.storage={redact(url)}: schema revision {current}"
    if not known:
        return SweepError(
            f"{where} is unknown to Optuna {optuna.__version__} (a newer Optuna wrote it) — "
            "install the Optuna that wrote it, or name another storage"
        )
    command = f"{program('optuna')} storage upgrade --storage {shlex.quote(redact(url))}"
    return SweepError(
        f"{where} is of an older Optuna (Optuna {optuna.__version__} needs {head}) — back it "
        f"up, then upgrade it in place: {command}"
    )


def study_name_for(job_cfg: DictConfig) -> str:
    """``<experiment_name>/<algorithm>[-<objective>]/<env>[-n<N>]``, e.g.
    ``<experiment>/adapt-consistent/deepsea-n5``: the two ADAPT objectives never share a study."""
    from adapt.run.names import run_names

    return f"{job_cfg.experiment_name}/{run_names(job_cfg).condition}"


def check_study_name(name: str, key: str = "hydra.sweeper.study_name") -> str:
    """``name`` if it can name a study; else a one-line SweepError. Any printable text is a name
    (it is passed as data: :func:`hydra_quoted`, bound SQL parameters, MLflow tag values, file
    names by :func:`adapt.sweeps.contour.file_name`); control characters (a newline would split
    every log line and error naming it) and names longer than :data:`MAX_STUDY_NAME` are not."""
    where = f"{key}: study name {name[:60]!r}"
    if not name.strip():
        raise SweepError(f"{where}: empty; name the study or leave it unset")
    if any(unicodedata.category(c) == "Cc" for c in name):
        raise SweepError(f"{where}: control characters (newline, tab, ...) cannot name a study")
    if len(name) > MAX_STUDY_NAME:
        raise SweepError(
            f"{where}...: {len(name)} characters; at most {MAX_STUDY_NAME} (the study's "
            "MLflow run is named after it)"
        )
    return name


def hydra_quoted(text: str) -> str:
    """``text`` as one quoted value of Hydra's override grammar, read back as ``text`` by the job
    (Hydra's "Quoted values" escaping): quotes and the backslashes before a quote or the end
    escaped with a backslash, and OmegaConf interpolations (``${``) escaped (``\\${``, the
    backslashes before them doubled), so that the value is never parsed or resolved."""
    out = re.sub(r"(\\*)('|$)", lambda m: m.group(1) * 2 + ("\\'" if m.group(2) else ""), text)
    out = re.sub(r"(\\*)\$\{", lambda m: m.group(1) * 2 + "\\${", out)
    return f"'{out}'"


def parent_attr(tracking_uri: str) -> str:
    """The study user attr holding its parent run's id in the MLflow store ``tracking_uri``."""
    return f"{PARENT_ATTR}:{hashlib.sha1(tracking_uri.encode()).hexdigest()[:10]}"


def held_slot(trial: FrozenTrial) -> int | None:
    """The slot ``trial`` holds: its user attr ``slot`` (its number if it has none: a trial of a
    study from before slots), None if it is a FAIL that never gave its objective."""
    from optuna.trial import TrialState

    slot = trial.user_attrs.get(SLOT_ATTR)
    if slot is None:
        return trial.number
    if trial.state == TrialState.FAIL and any(a in trial.user_attrs for a in FREEING_ATTRS):
        return None
    return int(slot)


def free_slot(trials: Sequence[FrozenTrial], number: int) -> int:
    """The smallest slot no trial of ``trials`` but trial ``number`` holds (:func:`held_slot`)."""
    held = {held_slot(t) for t in trials if t.number != number}
    return next(slot for slot in range(len(held) + 1) if slot not in held)
