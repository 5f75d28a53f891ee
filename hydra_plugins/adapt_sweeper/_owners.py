"""Who runs a trial (host, pid, process start time, in its user attrs), the heartbeat a sweep
writes into its in-flight trials, and when a RUNNING trial belongs to a dead sweep."""

from __future__ import annotations

import logging
import os
import socket
import threading
import time

import optuna
from optuna.trial import FrozenTrial

from adapt.run.owner import current_owner as current_owner  # re-exported for the loop
from adapt.run.owner import process_alive

log = logging.getLogger(__name__)

OWNER_ATTR = "adapt:owner"
HEARTBEAT_ATTR = "adapt:heartbeat"


def stale_reason(trial: FrozenTrial, grace: float, now: float) -> str:
    """Why RUNNING ``trial`` has nobody running it any more ("" if somebody may)."""
    owner = trial.user_attrs.get(OWNER_ATTR)
    if owner and owner.get("host") == socket.gethostname():
        if owner.get("pid") == os.getpid() or process_alive(owner["pid"], owner["started"]):
            return ""
        return f"its sweep process {owner['pid']} on {owner['host']} is gone"
    beat = trial.user_attrs.get(HEARTBEAT_ATTR)
    if beat is None and trial.datetime_start is not None:
        beat = trial.datetime_start.timestamp()
    if beat is None or now - float(beat) <= grace:
        return ""
    if owner:
        return f"no heartbeat for over {grace} s from its sweep on {owner.get('host', '?')}"
    return f"RUNNING for over {grace} s without an owner"


class Heartbeat:
    """Writes the time into the ``adapt:heartbeat`` user attr of every in-flight trial every
    ``interval`` seconds (a daemon thread)."""

    def __init__(self, interval: int) -> None:
        self.interval = interval
        self.trials: dict[int, optuna.Trial] = {}
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="adapt-heartbeat", daemon=True)
        self._thread.start()

    @staticmethod
    def _beat(trials: list[optuna.Trial]) -> None:
        for trial in trials:
            try:
                trial.set_user_attr(HEARTBEAT_ATTR, time.time())
            except Exception as error:  # finished meanwhile, or a missed beat: the next may pass
                log.debug("heartbeat of trial %d: %s", trial.number, error)

    def _loop(self) -> None:
        while not self._stop.wait(self.interval):
            with self._lock:
                trials = list(self.trials.values())
            self._beat(trials)

    def add(self, trial: optuna.Trial) -> None:
        self._beat([trial])
        with self._lock:
            self.trials[trial.number] = trial

    def discard(self, numbers: list[int]) -> None:
        with self._lock:
            for number in numbers:
                self.trials.pop(number, None)

    def stop(self) -> None:
        self._stop.set()
