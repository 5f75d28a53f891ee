"""``python -m pipelines.report``: write ``reports/claims.md`` from the tables under ``results/``.

Generated, never hand-edited: the claims, their rules and the verdict logic are code
(``pipelines.claims``); this module only evaluates and renders them.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

from pipelines.claims import (
    CLAIMS,
    INCONCLUSIVE,
    MAPPINGS,
    NOT_RUN,
    OBJECTIVES,
    Claim,
    Result,
    Tables,
    objective_differences,
)
from pipelines.claims import __doc__ as RULES
from pipelines.export import RESULTS
from pipelines.spec import load_params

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
    results = {}
    for claim in CLAIMS:
        if claim.evaluate is None:
            results[claim.number] = Result(missing=[claim.blocked])
        else:
            results[claim.number] = claim.evaluate(tables)
    return results


def verdict_text(claim: Claim, result: Result) -> str:
    if claim.evaluate is None:
        return f"**{INCONCLUSIVE}** (blocked: no data)"
    verdicts = result.verdicts(by_mapping=claim.deep_sea)
    if claim.number == 13:
        return f"**{next(iter(verdicts.values()))}**"
    return "<br>".join(f"{scope}: **{v}**" for scope, v in verdicts.items())


def claims_table(results: dict[int, Result]) -> list[str]:
    lines = [
        "| # | Thesis (figure) | Measured (✓ supported, ✗ contradicted, ? undecided) | Seeds | "
        "Rule | Verdict |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for claim in CLAIMS:
        result = results[claim.number]
        measured = [f"{MARK[c.outcome]} {c.text}" for c in result.checks]
        measured += [f"no data: {m}" for m in result.missing]
        thesis = f"{claim.words} *“{claim.quote}”* (Fig. {claim.figures})"
        lines.append(
            "| "
            + " | ".join(
                [
                    str(claim.number),
                    _cell(thesis),
                    "<br>".join(_cell(m) for m in measured) or "—",
                    result.trials or _seeds(result.seeds),
                    _cell(claim.rule),
                    verdict_text(claim, result),
                ]
            )
            + " |"
        )
    return lines


def mapping_section(results: dict[int, Result]) -> list[str]:
    lines = [
        "## Deep Sea: randomised versus fixed action mapping",
        "",
        "Claims 6–8 with bsuite's randomised mapping (`env.randomize_actions=true`, the default) "
        "and with the thesis code's fixed one (`false`: action 1 is 'right' everywhere).",
        "",
        "| Claim | Objective | Randomised mapping | Fixed mapping | Verdict changes? |",
        "| --- | --- | --- | --- | --- |",
    ]
    for claim in CLAIMS:
        if not claim.deep_sea:
            continue
        verdicts = results[claim.number].verdicts(by_mapping=True)
        for objective in OBJECTIVES:
            random = verdicts[f"{MAPPINGS['True']}, {objective} J"]
            fixed = verdicts[f"{MAPPINGS['False']}, {objective} J"]
            changes = "yes" if random != fixed else "no"
            lines.append(
                f"| {claim.number} | {objective} J | {random} | {fixed} | "
                f"{'— (not run with both)' if NOT_RUN in (random, fixed) else changes} |"
            )
    return lines


def objectives_section(results: dict[int, Result], tables: Tables) -> list[str]:
    lines = [
        "## Printed versus consistent J (claim 13)",
        "",
        "Verdicts of claims 1–12 under each ADAPT objective (checks not involving ADAPT count for "
        "both):",
        "",
        "| Claim | printed J | consistent J | Same? |",
        "| --- | --- | --- | --- |",
    ]
    for claim in CLAIMS:
        if claim.number == 13:
            continue
        result = results[claim.number]
        if claim.evaluate is None:
            lines.append(
                f"| {claim.number} | {INCONCLUSIVE} (no data) | {INCONCLUSIVE} (no data) | — |"
            )
            continue
        verdicts = result.verdicts(by_mapping=claim.deep_sea)
        printed = "; ".join(v for k, v in verdicts.items() if k.endswith("printed J"))
        consistent = "; ".join(v for k, v in verdicts.items() if k.endswith("consistent J"))
        lines.append(
            f"| {claim.number} | {printed} | {consistent} | "
            f"{'yes' if printed == consistent else 'no'} |"
        )
    groups = (
        sorted(p.name for p in tables.root.iterdir() if (p / "curves.csv").exists())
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


def profile_section(params: dict) -> list[str]:
    profile = params["profile"]
    lines = [
        f"## Profile `{profile}`",
        "",
        "Each group runs `python -m adapt.train --multirun experiment=<group> <sweep> <overrides>` "
        "for each sweep of `params.yaml`; the presets `conf/experiment/<group>.yaml` hold the "
        "thesis' settings (the full profile adds nothing to them). Overrides of this profile:",
        "",
        "| Group | Overrides |",
        "| --- | --- |",
    ]
    for group in params["sweeps"]:
        overrides = (params.get(profile) or {}).get(group) or "(none: the thesis' settings)"
        lines.append(f"| {group} | `{overrides}` |")
    return lines


def render(tables: Tables, params: dict) -> str:
    profile = params["profile"]
    results = evaluate(tables)
    counts = pd.Series(
        [v for c in CLAIMS for v in results[c.number].verdicts(by_mapping=c.deep_sea).values()]
    ).value_counts()
    lines = [
        "# Claims report",
        "",
        "Generated by `python -m pipelines.report` (DVC stage `report`) from "
        "`results/*/curves.csv`; "
        "do not edit by hand. The claims, rules and thresholds are code: `pipelines/claims.py`.",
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
        "Verdict counts (per claim × objective"
        + (" × mapping" if any(c.deep_sea for c in CLAIMS) else "")
        + "): "
        + ", ".join(f"{k}: {v}" for k, v in counts.items()),
        "",
        "## How verdicts are decided",
        "",
        *[
            line.strip() if not line.startswith("* ") else line
            for line in RULES.strip().splitlines()
        ],
        "",
        "## Verdicts",
        "",
        *claims_table(results),
        "",
        *mapping_section(results),
        "",
        *objectives_section(results, tables),
        "",
        *profile_section(params),
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m pipelines.report", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--results", type=Path, default=RESULTS)
    parser.add_argument("--out", type=Path, default=REPORT)
    args = parser.parse_args(argv)
    text = render(Tables(args.results), load_params())
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
