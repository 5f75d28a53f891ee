"""The makespan replay (pipelines/makespan.py): measured wall times through list scheduling."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from pipelines import makespan
from pipelines.episodes import compact
from pipelines.export import GZIP


def test_list_scheduling_by_hand() -> None:
    # 2 CPUs, in order 3, 3, 2, 2, 2: (3, 2, 2) and (3, 2) -> 7; the best is (3, 3), (2, 2, 2) -> 6
    assert makespan.list_schedule([3, 3, 2, 2, 2], 2) == 7
    assert makespan.lower_bound([3, 3, 2, 2, 2], 2) == 6
    # 1, 1, 4: in order the 4 waits for a 1 -> 5; longest first -> 4, the longest job
    table = makespan.makespans([makespan.Job("run@g", str(i), s) for i, s in enumerate([1, 1, 4])],
                               cpus=[1, 2, 8])
    assert table.to_dict("list") == {
        "cpus": [1, 2, 8], "fifo_s": [6, 5, 4], "longest_s": [6, 4, 4], "bound_s": [6, 4, 4]}
    with pytest.raises(ValueError, match="cpus=0"):
        makespan.list_schedule([1], 0)


def _index() -> dict:
    return {
        "run_groups": ["timed", "bsuite", "old"],
        "run": {"timed": {"count": 2}, "bsuite": {"count": 2}, "old": {"count": 3}},
        "contours": {"f1": {}, "f2": {}},  # a pair: f2 draws f1's studies
        "sweep": {"f1": {"count": 2}, "f2": {"count": 2}},
    }


def _results(root: Path) -> Path:
    (root / "timed").mkdir(parents=True)
    pd.DataFrame({"run_id": ["a", "a", "b"], "step": [0, 1, 0], "wall_seconds": [5.0, 5.0, 7.0]}
                 ).to_csv(root / "timed" / "curves.csv.gz", index=False, compression=GZIP)
    for group in ("bsuite", "old"):  # curves written before wall_seconds
        (root / group).mkdir()
        pd.DataFrame({"run_id": ["x"], "step": [0]}).to_csv(
            root / group / "curves.csv.gz", index=False, compression=GZIP)
    (root / "episodes").mkdir()
    episodes = pd.DataFrame({"agent": "c", "seed": [0, 0, 1], "size": 10, "episode": [1, 2, 1],
                             "return": 0.0, "wall_seconds": [2.0, 2.0, 3.0]})
    compact(episodes).to_csv(root / "episodes" / "bsuite.csv.gz", index=False, compression=GZIP)
    for figure, studies in (("f1", ["s", "s", "t"]), ("f2", ["s", "s", "t"])):
        (root / figure).mkdir()
        pd.DataFrame({"study": studies, "wall_seconds": [10.0, 20.0, None]}).to_csv(
            root / figure / "trials.csv", index=False)
    return root


def test_the_jobs_and_what_is_not_measured(tmp_path: Path) -> None:
    jobs, unmeasured = makespan.measured_jobs(_index(), _results(tmp_path))
    assert [(j.stage, j.name, j.seconds) for j in jobs] == [
        ("run@timed", "a", 5.0),
        ("run@timed", "b", 7.0),
        ("run@bsuite", "c seed=0 n=10", 2.0),
        ("run@bsuite", "c seed=1 n=10", 3.0),
        ("sweep@f1", "s", 30.0),  # its trials one after another; t has a trial still running
    ]
    assert unmeasured == {"run@old": 3, "sweep@f1": 1}  # f2: f1's studies, counted once
    text = makespan.markdown(jobs, unmeasured, [1, 2])
    assert "| 2 | 0.01 h | 0.01 h | 0.01 h |" in text
    assert "Critical path (the longest jobs): sweep@f1 s 30 s, run@timed b 7 s" in text
    assert "Not measured (no wall time in the committed tables): 4 jobs of 2 stages" in text


def test_the_committed_tables_replay(capsys) -> None:
    assert makespan.main(["--cpus", "2", "128"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("| CPUs | index order | longest first | lower bound |")
    assert "jobs measured" in out
