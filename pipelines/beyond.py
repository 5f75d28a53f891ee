"""``python -m pipelines.beyond``: the "beyond the thesis" figures and report section (issue 14)
from the bsuite deep_sea tables only (``results/bsuite_deep_sea/solutions.csv`` and
``scores.csv``, written by ``pipelines/bsuite.py`` with bsuite's own analysis); it imports no
algorithm.

Writes ``figures/bsuite_deep_sea_episodes.png/.pdf`` (episodes to solve vs N, log scale, every
agent's runs and medians, bsuite's 2^N dithering line), ``figures/bsuite_deep_sea_time.png/.pdf``
(wall seconds per run vs N) and ``reports/beyond.md`` (agent × bsuite score, sizes solved,
median episodes to solve at N = 20, 30, 50, wall time; then per-size medians).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from pipelines.bsuite import RESULTS

PROJECT_ROOT = Path(__file__).resolve().parents[1]
FIGURES = PROJECT_ROOT / "figures"
REPORT = PROJECT_ROOT / "reports" / "beyond.md"
KEY_SIZES = (20, 30, 50)
SECTION = "## Beyond the thesis: exploring Deep Sea (bsuite's deep_sea, scored by bsuite)"
#: how each agent label reads (labels not listed read as themselves)
TITLES = {
    "counting-bonus-natural": "Counting + bonus, natural steps (ours)",
    "counting-bonus": "Counting + bonus, Adam (ours)",
    "adapt-consistent-bonus": "ADAPT + bonus (ours)",
    "counting": "Counting (thesis)",
    "adapt-consistent": "ADAPT (thesis, consistent J)",
    "ppo": "PPO (SB3 defaults)",
    "rlberry-ucbvi": "UCBVI (rlberry-scool)",
    "rlberry-psrl": "PSRL (rlberry-research)",
}


def title(agent: str) -> str:
    return TITLES.get(agent, agent)


def agent_order(agents) -> list[str]:
    known = [a for a in TITLES if a in set(agents)]
    return known + sorted(set(agents) - set(known))


def summary(solutions: pd.DataFrame, scores: pd.DataFrame) -> pd.DataFrame:
    """One row per agent: bsuite score (mean, min, max over seeds), runs and sizes solved,
    median episodes to solve at :data:`KEY_SIZES` (over the seeds that solved; with how many
    did), median and total wall seconds."""
    rows = []
    for agent in agent_order(solutions["agent"]):
        sol = solutions[solutions["agent"] == agent]
        sc = scores[scores["agent"] == agent]["score"]
        row = {
            "agent": agent,
            "score_mean": sc.mean(),
            "score_min": sc.min(),
            "score_max": sc.max(),
            "sizes_per_seed": _span(scores[scores["agent"] == agent]["sizes"]),
            "seeds": int(sol["seed"].nunique()),
            "runs_solved": f"{int(sol['solved'].sum())}/{len(sol)}",
            "sizes_solved_all_seeds": int(sol.groupby("size")["solved"].all().sum()),
            "sizes": int(sol["size"].nunique()),
        }
        for n in KEY_SIZES:
            at = sol[sol["size"] == n]
            solved = at[at["solved"]]
            row[f"median_episodes_n{n}"] = solved["episode"].median() if len(solved) else np.nan
            row[f"solved_n{n}"] = f"{len(solved)}/{len(at)}"
        row["median_wall_seconds"] = sol["wall_seconds"].median()
        row["total_wall_seconds"] = sol["wall_seconds"].sum()
        rows.append(row)
    return pd.DataFrame(rows)


def _span(values: pd.Series) -> str:
    """``21`` or ``7-21``: the range of a column's values."""
    low, high = int(values.min()), int(values.max())
    return str(low) if low == high else f"{low}-{high}"


def per_size(solutions: pd.DataFrame) -> pd.DataFrame:
    """Median episodes to solve per agent (columns) and size (rows); a size where some seed did
    not solve reads ``>E (k/5)``, E its median over all seeds."""
    table = {}
    for agent in agent_order(solutions["agent"]):
        sol = solutions[solutions["agent"] == agent]
        cells = {}
        for n, at in sol.groupby("size"):
            median = int(at["episode"].median())
            solved = int(at["solved"].sum())
            cells[n] = f"{median}" if solved == len(at) else f">{median} ({solved}/{len(at)})"
        table[title(agent)] = cells
    return pd.DataFrame(table).sort_index()


def _markdown(table: pd.DataFrame) -> str:
    header = "| " + " | ".join(str(c) for c in table.columns) + " |"
    rule = "|" + "---|" * len(table.columns)
    body = ["| " + " | ".join(_cell(v) for v in row) + " |" for row in table.itertuples(False)]
    return "\n".join([header, rule, *body])


def _cell(value) -> str:
    if isinstance(value, float):
        return "–" if np.isnan(value) else f"{value:.3g}" if value < 100 else f"{value:.0f}"
    return str(value)


def section(solutions: pd.DataFrame, scores: pd.DataFrame) -> str:
    """The report section "Beyond the thesis: exploring Deep Sea" as markdown."""
    head = summary(solutions, scores)
    shown = pd.DataFrame(
        {
            "agent": [title(a) for a in head["agent"]],
            "bsuite score (mean [min, max] over seeds; sizes run per seed, of 21)": [
                f"{m:.3f} [{lo:.2f}, {hi:.2f}]; {k}"
                for m, lo, hi, k in zip(head["score_mean"], head["score_min"], head["score_max"],
                                        head["sizes_per_seed"], strict=True)
            ],
            "runs solved": head["runs_solved"],
            "sizes solved by every seed": [
                f"{s}/{n}"
                for s, n in zip(head["sizes_solved_all_seeds"], head["sizes"], strict=True)
            ],
            **{
                f"median episodes to solve, N={n} (solved)": [
                    f"{_cell(e)} ({k})" for e, k in zip(head[f"median_episodes_n{n}"],
                                                        head[f"solved_n{n}"], strict=True)
                ]
                for n in KEY_SIZES
            },
            "median wall s per run": head["median_wall_seconds"].round(1),
            "total wall s": head["total_wall_seconds"].round(0),
        }
    )
    lines = [
        SECTION,
        "",
        "bsuite's deep_sea experiment: N = 10, 12, ..., 50, mapping_seed 42, at most 10,000 "
        "episodes per run; scored by `bsuite.experiments.deep_sea.analysis.score` (a size counts "
        "when the running fraction of bad episodes falls below 0.9 before episode 2^N + 100) on "
        "each seed's sweep; episodes to solve from bsuite's `find_solution`. Runs stop once "
        "solved (the score depends on no later episode); an unsolved run used the whole budget. "
        "Tables: results/bsuite_deep_sea/; figures: figures/bsuite_deep_sea_episodes.png, "
        "figures/bsuite_deep_sea_time.png. A seed's score is bsuite's over the sizes that seed "
        "has run: 21 for the whole sweep, fewer where the sweep was cut short (stated per row).",
        "",
        _markdown(shown),
        "",
        "Median episodes to solve per size (over seeds; `>E (k/5)`: only k seeds solved):",
        "",
        _markdown(per_size(solutions).reset_index().rename(columns={"index": "N"})),
        "",
    ]
    return "\n".join(lines)


def draw(solutions: pd.DataFrame) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pipelines.plot import save

    agents = agent_order(solutions["agent"])
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    files = []
    fig, ax = plt.subplots(figsize=(7.5, 5))
    sizes = np.arange(solutions["size"].min(), solutions["size"].max() + 1)
    ax.plot(sizes, 2.0**sizes, "k--", alpha=0.4, lw=1.5, label="$2^N$ (dithering)")
    ax.axhline(10_000, color="grey", lw=0.8, ls=":", label="budget (10,000 episodes)")
    for i, agent in enumerate(agents):
        sol = solutions[solutions["agent"] == agent]
        colour = colours[i % len(colours)]
        jitter = (i - len(agents) / 2) * 0.12
        solved, unsolved = sol[sol["solved"]], sol[~sol["solved"]]
        ax.scatter(solved["size"] + jitter, solved["episode"], s=12, color=colour, alpha=0.5)
        ax.scatter(unsolved["size"] + jitter, unsolved["episode"], s=22, color=colour,
                   marker="x", alpha=0.8)
        medians = sol.groupby("size")["episode"].median()
        ax.plot(medians.index, medians.values, color=colour, lw=1.5, label=title(agent))
    ax.set_yscale("log")
    ax.set_ylim(5, 3e4)
    ax.set_xlabel("Deep Sea size N")
    ax.set_ylabel("episodes until < 90% bad episodes (bsuite)")
    ax.set_title("bsuite deep_sea: episodes to solve (x: not solved in 10,000)")
    ax.legend(fontsize=8, loc="upper left")
    files += save(fig, "bsuite_deep_sea_episodes", FIGURES)

    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for i, agent in enumerate(agents):
        sol = solutions[solutions["agent"] == agent]
        medians = sol.groupby("size")["wall_seconds"].median()
        ax.plot(medians.index, medians.values, "o-", ms=3, color=colours[i % len(colours)],
                label=title(agent))
    ax.set_yscale("log")
    ax.set_xlabel("Deep Sea size N")
    ax.set_ylabel("wall seconds per run (median over seeds)")
    ax.set_title("bsuite deep_sea: wall time per run (until solved or 10,000 episodes)")
    ax.legend(fontsize=8)
    files += save(fig, "bsuite_deep_sea_time", FIGURES)
    return files


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--results", type=Path, default=RESULTS)
    args = parser.parse_args(argv)
    solutions = pd.read_csv(args.results / "solutions.csv")
    scores = pd.read_csv(args.results / "scores.csv")
    draw(solutions)
    REPORT.parent.mkdir(parents=True, exist_ok=True)
    REPORT.write_text(section(solutions, scores))
    print(REPORT.read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
