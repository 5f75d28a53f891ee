"""A run's tracking operations on local disk before they reach the MLflow store.

A tracked run (:class:`adapt.run.tracking.TrackedRun`) writes every metric, tag, artifact and its
end into its spool first, ``<home>/spool/<run id>/`` (:func:`adapt.run.tracking.home`), and a
background thread delivers them to the store, so training never waits for the store and nothing
measured is lost when the store goes away: a spool still undelivered when the run ends is kept
and ``python -m adapt.sync <spool>`` delivers it later (W&B's offline mode and ``wandb sync``,
for MLflow; MLflow's own async logging keeps its queue in memory only).

Files of a spool:

- ``run.json``: the store's URI (its password masked) and the run's id;
- ``ops.jsonl``: one operation per line, in order: ``{"m": [key, value, timestamp, step]}`` (a
  metric), ``{"tags": {...}}``, ``{"artifact": <file in artifacts/>, "path": <artifact path>}``,
  ``{"end": <status>, "time": <ms>}``;
- ``delivered``: how many of the operations the store has (delivery is in order; a line
  delivered twice is harmless: MLflow drops a metric logged twice with the same timestamp, and
  tags and artifacts overwrite);
- ``artifacts/``: copies of the artifacts.

No MLflow here: only the files.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

OPS = "ops.jsonl"
DELIVERED = "delivered"
RUN = "run.json"
ARTIFACTS = "artifacts"


@dataclass
class Spool:
    """The spool of one run in ``folder`` (see the module's docstring)."""

    folder: Path

    @classmethod
    def create(cls, folder: Path, store: str, run_id: str, owner: Mapping[str, Any]) -> Spool:
        """A new spool of run ``run_id`` of ``store`` (masked), run by process ``owner``."""
        folder.mkdir(parents=True, exist_ok=True)
        info = {"store": store, "run_id": run_id, "owner": dict(owner)}
        (folder / RUN).write_text(json.dumps(info) + "\n")
        spool = cls(folder)
        spool.open()
        return spool

    def open(self) -> None:
        """Open the operations file for :meth:`append` (after a line a full disk cut short)."""
        path = self.folder / OPS
        cut = path.is_file() and path.stat().st_size and not path.read_bytes().endswith(b"\n")
        self._handle = path.open("a", encoding="utf-8")
        if cut:
            self._handle.write("\n")

    @property
    def run_id(self) -> str:
        return str(self.info()["run_id"])

    def info(self) -> dict[str, Any]:
        return json.loads((self.folder / RUN).read_text())

    def append(self, op: Mapping[str, Any]) -> None:
        """Write ``op`` to disk (the OS has it once this returns: a killed process loses none)."""
        self._handle.write(json.dumps(op, separators=(",", ":")) + "\n")
        self._handle.flush()

    def artifact(self, path: Path, artifact_path: str | None) -> dict[str, Any]:
        """Copy file ``path`` into the spool; its operation (not written yet)."""
        folder = self.folder / ARTIFACTS
        index = len(list(folder.iterdir())) if folder.is_dir() else 0
        target = self.folder / ARTIFACTS / f"{index:03d}" / path.name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(path, target)
        return {"artifact": str(target.relative_to(self.folder)), "path": artifact_path}

    def close(self) -> None:
        handle = getattr(self, "_handle", None)
        if handle is not None:
            handle.close()

    def ops(self) -> list[dict[str, Any]]:
        """Every operation written (a line cut short by a kill or a full disk is dropped)."""
        path = self.folder / OPS
        if not path.is_file():
            return []
        ops = []
        for line in path.read_text(encoding="utf-8").splitlines():
            try:
                ops.append(json.loads(line))
            except json.JSONDecodeError:
                continue
        return ops

    def delivered(self) -> int:
        path = self.folder / DELIVERED
        return int(path.read_text() or 0) if path.is_file() else 0

    def mark_delivered(self, count: int) -> None:
        path = self.folder / DELIVERED
        temporary = path.with_suffix(".tmp")
        temporary.write_text(str(count))
        os.replace(temporary, path)

    def remove(self) -> None:
        self.close()
        shutil.rmtree(self.folder, ignore_errors=True)


def metric_op(key: str, value: float, timestamp: int, step: int) -> dict[str, Any]:
    return {"m": [key, float(value), int(timestamp), int(step)]}


def tags_op(values: Mapping[str, str]) -> dict[str, Any]:
    return {"tags": {k: str(v) for k, v in values.items()}}


def end_op(status: str, timestamp: int) -> dict[str, Any]:
    return {"end": status, "time": int(timestamp)}


def batches(ops: list[dict[str, Any]], start: int, size: int) -> Iterator[tuple[int, list]]:
    """``(end, ops)``: the operations from ``start`` on, consecutive metrics in groups of at most
    ``size``, every other operation alone; ``end`` is the index after the group."""
    i = start
    while i < len(ops):
        j = i + 1
        if "m" in ops[i]:
            while j < len(ops) and j - i < size and "m" in ops[j]:
                j += 1
        yield j, ops[i:j]
        i = j


def counts(ops: list[dict[str, Any]]) -> dict[str, int]:
    """How many operations, metrics and artifacts ``ops`` hold."""
    return {
        "operations": len(ops),
        "metrics": sum(1 for op in ops if "m" in op),
        "artifacts": sum(1 for op in ops if "artifact" in op),
    }


def series(ops: list[dict[str, Any]]) -> dict[str, dict[int, float]]:
    """The metrics of ``ops`` as ``{key: {step: value}}`` (the last value logged at a step)."""
    out: dict[str, dict[int, float]] = {}
    for op in ops:
        if "m" in op:
            key, value, _, step = op["m"]
            out.setdefault(key, {})[int(step)] = float(value)
    return out
