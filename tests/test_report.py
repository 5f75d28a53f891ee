"""The claims report (pipelines/report.py)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from pipelines import report
from pipelines.claims import thesis
from tests.synthetic import river_swim_tables

#: two run groups and what the smoke profile adds to their sweeps
SMOKE = {"fig4_27": ["seed=0,1", "eval.episodes=5"], "fig4_34": ["seed=0,1"]}


def test_report_renders_every_claim_and_warns_on_smoke(tmp_path: Path) -> None:
    tables = river_swim_tables(tmp_path, adapt_final=1.0)
    text = report.render(tables, "smoke", SMOKE)
    assert "not evidence" in text and "## Profile `smoke`" in text
    assert "| fig4_27 | `seed=0,1 eval.episodes=5` |\n| fig4_34 | `seed=0,1` |" in text
    rows = [
        line for line in text.splitlines() if line.startswith("| ") and line[2:4].strip().isdigit()
    ]
    numbers = [int(line.split("|")[1]) for line in rows if "Thesis" not in line]
    assert sorted(set(numbers)) == list(range(1, 15))
    assert "Fig. 4.34" in text and "**reproduced**" in text
    full = report.render(tables, "full", dict.fromkeys(SMOKE, []))
    assert "not evidence" not in full
    assert "| fig4_34 | `(none: the thesis' settings)` |" in full


def test_the_profile_section_lists_the_overrides_each_preset_adds() -> None:
    """Each run group of the index with its preset's overrides under the index's profile."""
    smoke = report.profile_overrides({"run_groups": ["fig4_27"], "for_profile": "smoke"})
    added = "seed=0,1 eval.episodes=5 total_timesteps=4500 eval.every=900"
    assert smoke == {"fig4_27": added.split()}
    full = report.profile_overrides({"run_groups": ["fig4_27"], "for_profile": "full"})
    assert full == {"fig4_27": []}


def test_the_verdicts_read_back_from_a_report_are_the_ones_it_rendered(tmp_path: Path) -> None:
    tables = river_swim_tables(tmp_path, adapt_final=1.0)
    text = report.render(tables, "full", {})
    results = report.evaluate(tables)
    rendered = {c.number: c.verdicts(results[c.number]) for c in thesis.CLAIMS}
    assert report.verdicts_of(text) == rendered


def test_moved_lists_each_changed_verdict_and_the_scopes_one_report_lacks() -> None:
    def rendered(*rows: tuple[int, str]) -> str:
        head = "## Verdicts\n\n| # | Thesis | Measured | Seeds | Rule | Verdict |\n| --- |"
        body = [f"| {n} | t \\| x | ✓ a<br>✗ b | 0–9 | r | {cell} |" for n, cell in rows]
        return "\n".join([head, *body, "", "## Next", "| 9 | a | **reproduced** |"])

    old = rendered(
        (1, "printed J: **not reproduced**<br>consistent J: **inconclusive**"),
        (
            6,
            "randomised mapping, printed J: **not reproduced**<br>"
            "fixed mapping, printed J: **not run**",
        ),
        (13, "**reproduced**"),
    )
    new = rendered(
        (1, "printed J: **not reproduced**<br>consistent J: **reproduced**"),
        (6, "text, printed J: **not reproduced**"),
        (13, "**reproduced**"),
        (14, "**not reproduced**"),
    )
    assert report.moved(old, new) == [
        "claim 1: consistent J: inconclusive → reproduced",
        "claim 6: scopes were randomised mapping, printed J: not reproduced; fixed mapping, "
        "printed J: not run; now text, printed J: not reproduced",
        "claim 13: unchanged",
        "claim 14: new (all: not reproduced)",
    ]
    with pytest.raises(SystemExit, match="no such report: nowhere.md"):
        report.main(["--moved-from", "nowhere.md"])


def test_report_ends_with_the_beyond_section_from_the_bsuite_tables(tmp_path: Path) -> None:
    tables = river_swim_tables(tmp_path, adapt_final=1.0)
    assert "Not run: no bsuite/solutions.csv" in report.render(tables, "full", {})
    folder = tmp_path / "bsuite"
    folder.mkdir()
    pd.DataFrame(
        {
            "agent": ["counting-bonus"] * 2 + ["counting"] * 2,
            "seed": [0, 1, 0, 1],
            "size": [20] * 4,
            "episode": [300, 500, 10000, 10000],
            "solved": [True, True, False, False],
            "finished": [True] * 4,
            "wall_seconds": [10.0, 20.0, 90.0, 95.0],
        }
    ).to_csv(folder / "solutions.csv", index=False)
    pd.DataFrame(
        {
            "agent": ["counting-bonus"] * 2 + ["counting"] * 2,
            "seed": [0, 1, 0, 1],
            "score": [1.0, 1.0, 0.0, 0.0],
            "sizes": [1] * 4,
        }
    ).to_csv(folder / "scores.csv", index=False)
    assert "Not run: no bsuite/solutions_unscored.csv" in report.render(tables, "full", {})
    pd.DataFrame(
        {
            "agent": ["counting-bonus-natural"] * 2,
            "seed": [0, 1],
            "size": [100] * 2,
            "episode": [686, 10000],
            "solved": [True, False],
            "finished": [True] * 2,
            "wall_seconds": [30.0, 75.0],
        }
    ).to_csv(folder / "solutions_unscored.csv", index=False)
    text = report.render(tables, "full", {})
    section = text[text.index("## Beyond the thesis") :]
    n100 = "| Counting + bonus, natural steps (ours) | 100 | 686, >10000 | 5343 | 1/2 | 52.5 |"
    assert n100 in section
    adam = "| Counting + bonus, Adam (ours) | 1.000 [1.00, 1.00]; 1 | 2/2 | 1/1 | 400 (2/2) |"
    assert adam in section
    assert "| Counting (thesis) | 0.000 [0.00, 0.00]; 1 | 0/2 | 0/1 | – (0/2) |" in section
    assert "| 20 | 400 | >10000 (0/2) |" in section


def test_the_report_starts_with_a_summary_table_and_a_section_per_claim(tmp_path: Path) -> None:
    """At a glance: the first table is one row per claim (what the thesis says, what was
    measured in one line, the verdict per scope); then each claim's checks in its own section;
    the rules in Markdown, no Sphinx markup."""
    tables = river_swim_tables(tmp_path, adapt_final=1.0)
    text = report.render(tables, "full", {})
    results = report.evaluate(tables)
    first = text.index("\n## ")
    assert text[first:].startswith("\n## Summary\n\n| # | The thesis says (figure) | Measured")
    summary = text[first:].split("\n## ", 2)[1].splitlines()
    rows = [line for line in summary if line.startswith("| ") and line[2].isdigit()]
    assert [int(row.split(" | ")[0][2:]) for row in rows] == [c.number for c in thesis.CLAIMS]
    for claim, row in zip(thesis.CLAIMS, rows, strict=True):
        cells = row.strip("| ").split(" | ")
        assert len(cells) == 4, row
        assert cells[1] == report._cell(f"{claim.words} ({report._figures(claim)})")
        assert cells[2] == report._cell(report.measured_line(claim, results[claim.number]))
        assert cells[3] == report.verdict_text(claim, results[claim.number])
    river = rows[8].split(" | ")
    assert river[1].endswith("(Fig. 4.34)") and "final reward — " in river[2]
    decided = results[9].checks
    counts = [sum(c.outcome is o for c in decided) for o in (True, False, None)]
    shown = ", ".join(f"{n} {m}" for n, m in zip(counts, "✓✗?", strict=True) if n)
    assert river[2].endswith(f"{len(decided)} checks: {shown}")
    assert "ours; Fig. 4.27" in rows[13] and "(ours)" in rows[12]
    assert "no data (" in rows[0].split(" | ")[2]  # claim 1's tables are not in the fixture
    rules = text.split("## How verdicts are decided", 1)[1].split("\n## ", 1)[0]
    assert not any(mark in rules for mark in (":class:", ":mod:", ":func:", "``"))
    assert "(`Runs`: a run group, a label, config values; `Study`: Optuna trials)" in rules
    claim9 = text.split("### Claim 9 (Fig. 4.34)", 1)[1].split("\n### ", 1)[0]
    assert "- Verdict: printed J: **" in claim9 and "- Runs: seeds " in claim9
    assert sum(line.startswith(("| ✓ |", "| ✗ |", "| ? |")) for line in claim9.splitlines()) == (
        len(decided)
    )
    assert report.moved(text, text) == [f"claim {c.number}: unchanged" for c in thesis.CLAIMS]
