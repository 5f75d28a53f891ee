"""Which process runs a thing (host, pid, process start time) and whether it still does: how a
run (:mod:`adapt.run.tracking`) or an Optuna trial (the sweeper) left RUNNING by a killed process
is told from one still running."""

from __future__ import annotations

import os
import socket
from typing import Any


def current_owner() -> dict[str, Any]:
    """This process: host, pid and start time (a pid may be reused, its start time not)."""
    import psutil

    started = psutil.Process().create_time()
    return {"host": socket.gethostname(), "pid": os.getpid(), "started": started}


def process_alive(pid: int, started: float) -> bool:
    """Whether process ``pid`` of this host, started at ``started``, is running."""
    import psutil

    try:
        return abs(psutil.Process(pid).create_time() - started) < 1.0
    except (psutil.NoSuchProcess, psutil.AccessDenied, ValueError):
        return False


def gone(owner: dict[str, Any]) -> bool:
    """Whether ``owner`` (:func:`current_owner` of some process) is a process of this host that
    has ended (False for another host's: nothing here can tell)."""
    if owner.get("host") != socket.gethostname():
        return False
    if int(owner.get("pid", -1)) == os.getpid():
        return False
    return not process_alive(int(owner["pid"]), float(owner["started"]))
