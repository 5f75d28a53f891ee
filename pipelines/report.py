"""``python -m pipelines.report``: write ``reports/claims.md`` from the tables under ``results/``.

Generated, never hand-edited: the claims, their rules and the verdict logic are code
(``pipelines.claims``); this module only evaluates and renders them, with the run groups and
their profile's overrides from the index and the presets.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Mapping
from pathlib import Path

import pandas as pd

from pipelines.beyond import SECTION, TABLES, scored_tables, sections
from pipelines.claims.rules import NOT_RUN
from pipelines.claims.statistics import objective_differences
from pipelines.claims.tables import OBJECTIVES, Tables, protocols
from pipelines.claims.thesis import CLAIMS
from pipelines.claims.thesis import __doc__ as RULES
from pipelines.claims.verdicts import Claim, Result, scope_name
from pipelines.export import RESULTS
from pipelines.index import load_index
from pipelines.spec import load_group_files

PROJECT_ROOT = Path(__file__).resolve().parents[1]
REPORT = PROJECT_ROOT / "reports" / "claims.md"
MARK = {True: "✓", False: "✗", None: "?"}


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _seeds(seeds: set[int]) -> str:
    if not seeds:
        return "—"
    ordered = sorted(seeds)
    if ordered == list(range(ordered[0], ordered[-1] + 1)) and len(ordered) > 2:
        return f"{ordered[0]}–{ordered[-1]} ({len(ordered)} per condition)"
    return ", ".join(map(str, ordered)) + f" ({len(ordered)} per condition)"


def evaluate(tables: Tables) -> dict[int, Result]:
    return {claim.number: claim.evaluate(tables) for claim in CLAIMS}


def verdict_text(claim: Claim, result: Result) -> str:
    verdicts = claim.verdicts(result)
    if list(verdicts) == ["all"]:
        return f"**{verdicts['all']}**"
    return "<br>".join(f"{scope}: **{v}**" for scope, v in verdicts.items())


#: what a statistic says of its interval, dropped from the summary's one line
_INTERVAL = re.compile(
    r"\s*\((?:bootstrap CI|bootstrap CI of the mean)\)$|, exact binomial CI \[lo, hi\].*$"
)


def measured_line(claim: Claim, result: Result) -> str:
    """What was measured, in one line: the statistics of the claim's checks (their intervals
    left to the claim's section, ADAPT's objectives as one) and how many checks came out how."""
    whats: dict[str, None] = {}
    for check in claim.checks:
        what = _INTERVAL.sub("", check.statistic.what)
        whats.setdefault(re.sub(r"ADAPT-(?:printed|consistent)", "ADAPT", what))
    outcomes = [c.outcome for c in result.checks]
    counts = ", ".join(
        f"{outcomes.count(outcome)} {MARK[outcome]}"
        for outcome in (True, False, None)
        if outcome in outcomes
    )
    plural = "s" if len(outcomes) != 1 else ""
    tally = f"{len(outcomes)} check{plural}: {counts}" if outcomes else ""
    if result.missing:
        tally = "; ".join([*([tally] if tally else []), f"no data ({len(result.missing)})"])
    return f"{'; '.join(whats)} — {tally}"


def _figures(claim: Claim) -> str:
    """``Fig. 4.1, 4.2``; a claim of ours: ``ours`` (``ours; Fig. 4.27, 4.28``)."""
    parts = [part.strip() for part in claim.figures.split(";")]
    return "; ".join(part if part == "ours" else f"Fig. {part}" for part in parts)


def summary_table(results: dict[int, Result]) -> list[str]:
    """The report's first table: each claim, what the thesis says, what was measured (one
    line) and its verdict per scope (the cell :func:`verdicts_of` reads back)."""
    lines = [
        "| # | The thesis says (figure) | Measured (✓ supported, ✗ contradicted, ? undecided) | "
        "Verdict |",
        "| --- | --- | --- | --- |",
    ]
    for claim in CLAIMS:
        result = results[claim.number]
        cells = [
            str(claim.number),
            _cell(f"{claim.words} ({_figures(claim)})"),
            _cell(measured_line(claim, result)),
            verdict_text(claim, result),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def claim_sections(results: dict[int, Result]) -> list[str]:
    """One section per claim: its words and the thesis' quote, its verdict, rule and runs, and
    every check with its outcome."""
    lines = [
        "## The claims, check by check",
        "",
        "Each claim with the thesis' words, its verdict, the rule its checks are decided by, the "
        "runs they read, and every check: ✓ supported, ✗ contradicted, ? undecided.",
    ]
    for claim in CLAIMS:
        result = results[claim.number]
        verdicts = claim.verdicts(result)
        verdict = (
            f"**{verdicts['all']}**"
            if list(verdicts) == ["all"]
            else "; ".join(f"{scope}: **{v}**" for scope, v in verdicts.items())
        )
        lines += [
            "",
            f"### Claim {claim.number} ({_figures(claim)})",
            "",
            claim.words,
            "",
            f"> *“{claim.quote}”*",
            "",
            f"- Verdict: {verdict}",
            f"- Rule: {claim.rule}",
            f"- Runs: {result.trials or 'seeds ' + _seeds(result.seeds)}",
            "",
            "| | Check |",
            "| --- | --- |",
            *[f"| {MARK[c.outcome]} | {_cell(c.text)} |" for c in result.checks],
            *[f"| no data | {_cell(m)} |" for m in result.missing],
        ]
    return lines


def rules_markdown(doc: str) -> list[str]:
    """A module docstring but its title line, as Markdown: Sphinx roles
    (``:class:`~.tables.Runs```) and double backticks as plain code, paragraphs and list items
    each on one line."""
    text = re.sub(
        r":(?:class|func|mod|meth|attr|data|obj|exc):`~?\.?([^`]+)`",
        lambda m: f"`{m[1].rsplit('.', 1)[-1] if m[0].count('~') else m[1]}`",
        doc,
    )
    text = re.sub(r"``([^`]+)``", r"`\1`", text)
    blocks: list[list[str]] = []
    for line in text.strip().split("\n\n", 1)[-1].splitlines():  # after the module's title
        line = line.strip()
        if not line:
            blocks.append([])
        elif line.startswith("* ") or not blocks or not blocks[-1]:
            blocks.append([line])
        else:
            blocks[-1].append(line)
    out: list[str] = []
    for block in blocks:
        if not block:
            if out and out[-1] != "":
                out.append("")
            continue
        out.append(" ".join(block))
    return out


def protocol_section(results: dict[int, Result]) -> list[str]:
    text, code = protocols()["text"], protocols()["thesis_code"]
    lines = [
        "## Deep Sea: the thesis' text versus its code",
        "",
        "The Deep Sea claims under `protocol=text` (the default: Algorithms 5/6 as the thesis "
        "writes them, on bsuite's Deep Sea) and `protocol=thesis_code` (what the thesis' "
        "published code does: its Deep Sea, Counting's accumulating pseudo-counts, ADAPT's "
        "printed J on a trimmed 10,000-transition deque, 200-step episodes); README, "
        '"Protocols". Claim 14 is about the thesis code alone (above).',
        "",
        "| Claim | Objective | text | thesis code | Verdict changes? |",
        "| --- | --- | --- | --- | --- |",
    ]
    for claim in CLAIMS:
        if not claim.by_protocol:
            continue
        verdicts = claim.verdicts(results[claim.number])
        for objective in OBJECTIVES if claim.by_objective else ("all",):
            a, b = verdicts[scope_name(text, objective)], verdicts[scope_name(code, objective)]
            changes = "— (not run with both)" if NOT_RUN in (a, b) else "yes" if a != b else "no"
            shown = f"{objective} J" if objective != "all" else "—"
            lines.append(f"| {claim.number} | {shown} | {a} | {b} | {changes} |")
    return lines


def _per_protocol(verdicts: dict[str, str], objective: str) -> str:
    """An objective's verdict, or its verdict per protocol ("text: …; thesis code: …")."""
    if f"{objective} J" in verdicts:
        return verdicts[f"{objective} J"]
    return "; ".join(
        f"{p}: {verdicts[scope_name(p, objective)]}"
        for p in protocols().values()
        if scope_name(p, objective) in verdicts
    )


def objectives_section(results: dict[int, Result], tables: Tables) -> list[str]:
    lines = [
        "## Printed versus consistent J (claim 13)",
        "",
        "Verdicts of the claims under each ADAPT objective (checks not involving ADAPT count for "
        "both):",
        "",
        "| Claim | printed J | consistent J | Same? |",
        "| --- | --- | --- | --- |",
    ]
    for claim in CLAIMS:
        if not claim.by_objective:
            continue
        verdicts = claim.verdicts(results[claim.number])
        printed, consistent = (_per_protocol(verdicts, o) for o in ("printed", "consistent"))
        lines.append(
            f"| {claim.number} | {printed} | {consistent} | "
            f"{'yes' if printed == consistent else 'no'} |"
        )
    groups = (
        sorted(p.name for p in tables.root.iterdir() if (p / "curves.csv.gz").exists())
        if tables.root.exists()
        else []
    )
    diffs = objective_differences(tables, groups)
    lines += [
        "",
        "Where the two objectives differ: mean reward over the learning curve (area under the "
        "curve) of each, and consistent − printed with its 95% bootstrap CI, per condition run "
        "with both.",
        "",
    ]
    if diffs.empty:
        lines.append("(no condition was run with both objectives)")
        return lines
    n_differ = int(diffs["differ"].sum())
    lines += [
        f"The CI of the difference excludes 0 in {n_differ} of {len(diffs)} conditions.",
        "",
        "| Group | Condition | printed J | consistent J | consistent − printed | Differ? |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for row in diffs.itertuples():
        lines.append(
            f"| {row.group} | {_cell(row.condition)} | {row.printed} | {row.consistent} | "
            f"{row.difference} | {'yes' if row.differ else 'no'} |"
        )
    return lines


def profile_section(profile: str, overrides: Mapping[str, list[str]]) -> list[str]:
    """The run groups (``overrides``' keys) with the overrides ``profile`` adds to their sweeps."""
    lines = [
        f"## Profile `{profile}`",
        "",
        "Each group runs `python -m adapt.train --multirun experiment=<group> <sweep> <overrides>` "
        "for each sweep of its preset `adapt/conf/experiment/<group>.yaml` (`pipeline.sweeps`); "
        "the presets hold the thesis' settings (the full profile adds nothing to them). Overrides "
        "of this profile:",
        "",
        "| Group | Overrides |",
        "| --- | --- |",
    ]
    for group, added in overrides.items():
        shown = " ".join(added) or "(none: the thesis' settings)"
        lines.append(f"| {group} | `{shown}` |")
    return lines


def render(tables: Tables, profile: str, overrides: Mapping[str, list[str]]) -> str:
    """The report: ``profile``'s verdicts from ``tables``; ``overrides``: each run group's
    overrides under ``profile`` (:func:`profile_overrides`)."""
    results = evaluate(tables)
    counts = pd.Series(
        [v for c in CLAIMS for v in c.verdicts(results[c.number]).values()]
    ).value_counts()
    lines = [
        "# Claims report",
        "",
        "Generated by `python -m pipelines.report` (DVC stage `report`) from "
        "`results/*/curves.csv.gz`; "
        "do not edit by hand. The claims, rules and thresholds are code: `pipelines/claims/`.",
        "",
    ]
    if profile != "full":
        lines += [
            f"> **Profile `{profile}`: 2 seeds and reduced budgets.** These verdicts show that the "
            "pipeline runs end to end; they are **not evidence** for or against the thesis. "
            "Set `profile: full` in `params.yaml` and `dvc repro` for the thesis' settings.",
            "",
        ]
    lines += [
        "Verdict counts (one per claim and scope: objective, × protocol for Deep Sea): "
        + ", ".join(f"{k}: {v}" for k, v in counts.items()),
        "",
        "## Summary",
        "",
        *summary_table(results),
        "",
        "## How verdicts are decided",
        "",
        *rules_markdown(RULES),
        "",
        *claim_sections(results),
        "",
        *protocol_section(results),
        "",
        *objectives_section(results, tables),
        "",
        *profile_section(profile, overrides),
        "",
        *beyond_section(tables.root / "bsuite"),
    ]
    return "\n".join(lines)


def beyond_section(folder: Path) -> list[str]:
    """Issue 14's section "beyond the thesis" (:func:`pipelines.beyond.section`) from the bsuite
    deep_sea tables (DVC stage ``bsuite``), a line saying so where they are absent; then the
    section of each other bsuite experiment scored (deep_sea_stochastic's, issue 33)."""
    missing = [f"{folder.name}/{name}.csv" for name in TABLES
               if not (folder / f"{name}.csv").exists()]
    if missing:
        return [
            SECTION,
            "",
            f"Not run: no {', '.join(missing)} (DVC stages run@, episodes@ and bsuite).",
            "",
        ]
    return sections(scored_tables(folder)).splitlines()


def profile_overrides(index: dict) -> dict[str, list[str]]:
    """Each run group of ``index``, with the overrides its preset adds under the index's
    profile."""
    files = load_group_files(index["run_groups"])
    return {g: files[g].profile_overrides(index["for_profile"]) for g in index["run_groups"]}


_VERDICT_ROW = re.compile(r"^\| (\d+) \|.*\| ([^|]*) \|$")
_SCOPED = re.compile(r"(?:(.+?): )?\*\*(.+?)\*\*")


def verdicts_of(markdown: str) -> dict[int, dict[str, str]]:
    """Claim number → {scope: verdict} from a rendered report's first table: "Summary"
    (:func:`summary_table`), or "Verdicts" in reports before it; its last cell holds the
    verdicts (one verdict alone is scope "all")."""
    heading = "## Summary" if "\n## Summary\n" in markdown else "## Verdicts"
    lines = markdown.split(heading, 1)[-1].split("\n## ", 1)[0].splitlines()
    table: dict[int, dict[str, str]] = {}
    for line in lines:
        if match := _VERDICT_ROW.match(line.strip()):
            cells = match[2].split("<br>")
            table[int(match[1])] = {
                (m[1] or "all"): m[2] for m in map(_SCOPED.fullmatch, cells) if m
            }
    return table


def moved(old: str, new: str) -> list[str]:
    """What changed from report ``old`` to report ``new`` (both rendered markdown), claim by
    claim: every verdict whose scope is in both and differs, the scopes only one has (e.g. the
    Deep Sea mapping axis replaced by the protocol axis), and the claims only one has."""
    before, after = verdicts_of(old), verdicts_of(new)
    lines = []
    for number in sorted(before.keys() | after.keys()):
        if number not in after:
            lines.append(f"claim {number}: only in the old report ({_scopes(before[number])})")
            continue
        if number not in before:
            lines.append(f"claim {number}: new ({_scopes(after[number])})")
            continue
        a, b = before[number], after[number]
        common = [s for s in a if s in b]
        changes = [f"{s}: {a[s]} → {b[s]}" for s in common if a[s] != b[s]]
        if set(a) != set(b):
            changes.append(f"scopes were {_scopes(a)}; now {_scopes(b)}")
        lines.append(f"claim {number}: " + ("; ".join(changes) or "unchanged"))
    return lines


def _scopes(verdicts: dict[str, str]) -> str:
    return "; ".join(f"{scope}: {v}" for scope, v in verdicts.items())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m pipelines.report", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--results", type=Path, default=RESULTS)
    parser.add_argument("--out", type=Path, default=REPORT)
    parser.add_argument(
        "--moved-from",
        type=Path,
        metavar="OLD_REPORT",
        help="write nothing: print each verdict that differs between OLD_REPORT and --out",
    )
    args = parser.parse_args(argv)
    if args.moved_from:
        missing = [str(f) for f in (args.moved_from, args.out) if not f.is_file()]
        if missing:
            raise SystemExit(f"no such report: {', '.join(missing)}")
        print("\n".join(moved(args.moved_from.read_text(), args.out.read_text())))
        return 0
    index = load_index()
    text = render(Tables(args.results), index["for_profile"], profile_overrides(index))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
