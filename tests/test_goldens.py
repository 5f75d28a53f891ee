"""Golden runs (pipelines/goldens.py): committed runs re-run for their first checkpoints must give
the recorded floats bit for bit and the committed tables' rows. A failure is a change of
behaviour: CONTRIBUTING.md, "The results version"."""

from __future__ import annotations

from pathlib import Path

import pytest

from pipelines.goldens import Golden, bit_differences, bump_message, replay, table_differences

GOLDENS = sorted((Path(__file__).parent / "goldens").glob("*.yaml"))


@pytest.mark.parametrize("path", GOLDENS, ids=[p.stem for p in GOLDENS])
def test_a_golden_run_gives_its_committed_numbers(path: Path) -> None:
    golden = Golden.load(path)
    series = replay(golden.config, golden.checkpoints)
    problems = bit_differences(golden, series) + table_differences(golden, series)
    assert not problems, bump_message(golden, problems)
