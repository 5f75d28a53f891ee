"""``python -m adapt.sync <spool>``: deliver a run's spooled tracking to its MLflow store.

A run whose store stopped answering ends with one line naming its spool and this command
(:mod:`adapt.run.spool`, :func:`adapt.run.tracking.sync_main`).
"""

from adapt.run.tracking import sync_main

if __name__ == "__main__":
    sync_main()
