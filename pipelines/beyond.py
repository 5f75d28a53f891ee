"""``python -m pipelines.beyond``: the "beyond the thesis" figures and report section (issue 14)
from the bsuite deep_sea tables only (``results/bsuite/solutions.csv``,
``scores.csv`` and ``solutions_unscored.csv``, written by ``pipelines/bsuite.py`` with bsuite's
own analysis); it imports no algorithm.

Writes ``figures/bsuite_deep_sea_episodes.png/.pdf`` (episodes to solve vs N, log scale, every
agent's runs and medians, bsuite's 2^N dithering line), ``figures/bsuite_deep_sea_time.png/.pdf``
(wall seconds per run vs N) and ``reports/beyond.md`` (agent × bsuite score, sizes solved,
median episodes to solve at N = 20, 30, 50, wall time; then per-size medians, and the runs
at sizes beyond bsuite's sweep, such as N = 100).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from pipelines.bsuite import RESULTS, base, censored_at, experiment_folder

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
    "adapt-consistent-bonus-natural": "ADAPT + bonus + natural steps, per episode (ours)",
    "counting": "Counting (thesis)",
    "adapt-consistent": "ADAPT (thesis, consistent J)",
    "ppo": "PPO (SB3 defaults)",
    "rlberry-ucbvi": "UCBVI (rlberry-scool)",
    "rlberry-ucbvi-tuned": "UCBVI tuned (rlberry-scool; real_time_dp, bonus_scale_factor=0)",
    "rlberry-psrl": "PSRL (rlberry-research)",
}


#: the report's section of each bsuite experiment: its heading, what it is and how it scores
#: (the text before its tables) and the threshold of bsuite's criterion (its figures:
#: :func:`figure_prefix`)
EXPERIMENTS = {
    "deep_sea": {
        "heading": SECTION,
        "about": (
            "bsuite's deep_sea experiment: N = 10, 12, ..., 50, mapping_seed 42, at most 10,000 "
            "episodes per run; scored by `bsuite.experiments.deep_sea.analysis.score` (a size "
            "counts when the running fraction of bad episodes falls below 0.9 before episode "
            "2^N + 100) on each seed's sweep; episodes to solve from bsuite's `find_solution`."),
        "threshold": 0.9,
    },
    "deep_sea_stochastic": {
        "heading": "## Beyond the thesis: bsuite's deep_sea_stochastic, scored by bsuite",
        "about": (
            "bsuite's deep_sea_stochastic experiment: the sizes, mapping and budget of deep_sea, "
            "with `env.deterministic=false` (a right move fails with probability 1/N; N(0, 1) "
            "noise on the rewards of the bottom row's two end cells). A bad episode is a left "
            "move on the diagonal, as the env reports it (noisy returns cannot tell). Scored by "
            "`bsuite.experiments.deep_sea_stochastic.analysis.score` (a size counts when the "
            "running fraction of bad episodes is below 0.8 at an episode >= 100, before "
            "episode 2^N + 100) on each seed's sweep; episodes to solve from its "
            "`find_solution` (so never fewer than 100). Our explorers here update after every "
            "episode (batch_size = N; benchmarks/exploration.md, phase 8)."),
        "threshold": 0.8,
    },
}


#: the bsuite stage's tables (results/bsuite/<name>.csv) that :func:`section` reads
TABLES = ("solutions", "scores", "solutions_unscored")
#: our explorers, and the peers "no worse than" is measured against (issue 14's goal)
EXPLORERS = (
    "adapt-consistent-bonus-natural", "counting-bonus-natural", "counting-bonus",
    "adapt-consistent-bonus",
)
PEERS = ("rlberry-ucbvi", "rlberry-ucbvi-tuned", "rlberry-psrl")


def figure_prefix(experiment: str) -> str:
    """``bsuite_<experiment>``: the names of bsuite's ``experiment``'s figures before ``_episodes``
    and ``_time``."""
    return f"bsuite_{experiment}"


def title(agent: str) -> str:
    budget = censored_at(agent)
    name = TITLES.get(base(agent), base(agent))
    return name if budget is None else f"{name}, cut at {budget:,} episodes"


def agent_order(agents) -> list[str]:
    """Agents in :data:`TITLES`' order, each followed by its censored runs, then the others."""
    agents = set(agents)
    known = [b for a in TITLES for b in sorted(agents) if base(b) == a]
    return known + sorted(agents - set(known))


def folded(solutions: pd.DataFrame) -> pd.DataFrame:
    """``solutions`` with a column ``column``: each censored agent's runs joined to its
    whole-budget agent (at sizes that agent has not run), and ``censored`` (the run's cut, or 0)."""
    table = solutions.assign(column=solutions["agent"].map(base),
                             censored=solutions["agent"].map(lambda a: censored_at(a) or 0))
    whole = pd.MultiIndex.from_frame(table.loc[table["censored"] == 0, ["column", "size"]])
    where = pd.MultiIndex.from_frame(table[["column", "size"]])
    return table[~((table["censored"] > 0).to_numpy() & where.isin(whole))]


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
    """Median episodes to solve per agent (columns; a censored agent's runs in its whole-budget
    agent's column, :func:`folded`) and size (rows); a size where some seed did not solve reads
    ``>E (k/5)``, E its median over all seeds, and ``, cut at K`` where the runs were censored."""
    table: dict[str, dict[int, str]] = {}
    runs = folded(solutions)
    for agent in agent_order(runs["column"]):
        sol = runs[runs["column"] == agent]
        cells = {}
        for n, at in sol.groupby("size"):
            median = int(at["episode"].median())
            solved = int(at["solved"].sum())
            cut = int(at["censored"].max())
            cells[n] = (f"{median}" if solved == len(at)
                        else f">{median} ({solved}/{len(at)}{f', cut at {cut:,}' if cut else ''})")
        table[title(agent)] = cells
    return pd.DataFrame(table).sort_index()


def versus(solutions: pd.DataFrame, ours: str, peer: str) -> dict[str, list[int]]:
    """Sizes where ``ours`` is no worse than ``peer`` (every seed of ours solved, and our median
    episodes to solve ≤ the peer's), worse, or undecided (some seed of ours unsolved, or a size
    one of the two has not run). A peer's unsolved run counts its last episode (bsuite's
    ``find_solution``), a lower bound of its episodes to solve, so "no worse" is certain and
    "worse" needs a peer that solved; a censored peer (``peer@K``) stands for the peer at the
    sizes the peer has not run at full budget (:func:`folded`)."""
    runs = folded(solutions)
    verdict: dict[str, list[int]] = {"no worse": [], "worse": [], "undecided": []}
    for n in sorted(runs["size"].unique()):
        a = runs[(runs["column"] == ours) & (runs["size"] == n)]
        b = runs[(runs["column"] == peer) & (runs["size"] == n)]
        if not len(a) or not len(b) or not a["solved"].all():
            verdict["undecided"].append(int(n))
        elif a["episode"].median() <= b["episode"].median():
            verdict["no worse"].append(int(n))
        elif b["solved"].all():
            verdict["worse"].append(int(n))
        else:
            verdict["undecided"].append(int(n))
    return verdict


def _sizes(sizes: list[int]) -> str:
    return ", ".join(map(str, sizes)) if sizes else "none"


def versus_lines(solutions: pd.DataFrame) -> list[str]:
    """One line per explorer × peer present: the sizes of each :func:`versus` verdict."""
    present = set(solutions["agent"].map(base))
    lines = []
    for ours in (a for a in EXPLORERS if a in present):
        for peer in (p for p in PEERS if p in present):
            v = versus(solutions, ours, peer)
            cut = sorted({censored_at(a) for a in solutions["agent"]
                          if base(a) == peer and censored_at(a)})
            note = f" (the peer cut at {', '.join(f'{k:,}' for k in cut)} episodes where it " \
                   "has no whole-budget run)" if cut else ""
            lines.append(
                f"- {title(ours)} vs {title(peer)}{note}: no worse at {len(v['no worse'])} "
                f"sizes ({_sizes(v['no worse'])}); worse at {_sizes(v['worse'])}; "
                f"undecided at {_sizes(v['undecided'])}.")
    return lines or ["No peer has run this experiment (rlberry's: pipelines/rlberry_peers.py)."]


def unscored_lines(unscored: pd.DataFrame) -> list[str]:
    """The runs at sizes outside bsuite's sweep (``solutions_unscored.csv``; e.g. N = 100): per
    agent and size, each seed's episodes to solve (``>E``: unsolved after E), their median over
    the seeds, runs solved and the median wall seconds a run."""
    if unscored.empty:
        return ["No run at a size outside bsuite's sweep is in the tables."]
    rows = []
    for agent in agent_order(unscored["agent"]):
        for n, at in unscored[unscored["agent"] == agent].groupby("size"):
            at = at.sort_values("seed")
            rows.append({
                "agent": title(agent),
                "N": int(n),
                "episodes to solve by seed": ", ".join(
                    f"{e}" if solved else f">{e}"
                    for e, solved in zip(at["episode"], at["solved"], strict=True)),
                "median episodes to solve": int(at["episode"].median()),
                "runs solved": f"{int(at['solved'].sum())}/{len(at)}",
                "median wall s per run": round(float(at["wall_seconds"].median()), 1),
            })
    return [_markdown(pd.DataFrame(rows))]


def _markdown(table: pd.DataFrame) -> str:
    header = "| " + " | ".join(str(c) for c in table.columns) + " |"
    rule = "|" + "---|" * len(table.columns)
    body = ["| " + " | ".join(_cell(v) for v in row) + " |" for row in table.itertuples(False)]
    return "\n".join([header, rule, *body])


def _cell(value) -> str:
    if isinstance(value, float):
        return "–" if np.isnan(value) else f"{value:.3g}" if value < 100 else f"{value:.0f}"
    return str(value)


def section(solutions: pd.DataFrame, scores: pd.DataFrame, unscored: pd.DataFrame,
            experiment: str = "deep_sea") -> str:
    """The report section of bsuite's ``experiment`` (:data:`EXPERIMENTS`; deep_sea's: "Beyond
    the thesis: exploring Deep Sea") as markdown; ``unscored``: the runs at sizes outside
    bsuite's sweep (:func:`unscored_lines`)."""
    about = EXPERIMENTS[experiment]
    figures = figure_prefix(experiment)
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
    folder = experiment_folder(experiment).relative_to(PROJECT_ROOT)
    lines = [
        about["heading"],
        "",
        about["about"] + " Runs stop once "
        "solved (the score depends on no later episode); an unsolved run used the whole budget. "
        f"Tables: {folder}/; figures: figures/{figures}_episodes.png, "
        f"figures/{figures}_time.png. A seed's score is bsuite's over the sizes that seed "
        "has run: 21 for the whole sweep, fewer where the sweep was cut short (stated per row). "
        "An agent \"cut at K episodes\" ran at most K episodes a run, to fit the machine: an "
        "unsolved run of it says only that its episodes to solve exceed K, and its score counts "
        "such a size as unsolved (a lower bound of the agent's).",
        "",
        _markdown(shown),
        "",
        "Median episodes to solve per size (over seeds; `>E (k/5)`: only k seeds solved; "
        "`cut at K`: runs censored at K episodes):",
        "",
        _markdown(per_size(solutions).reset_index().rename(columns={"index": "N"})),
        "",
        "Explorers against the peers, size by size (median episodes to solve; ours must solve "
        "with every seed):",
        "",
        *versus_lines(solutions),
        "",
        "Beyond bsuite's sizes (the same criterion from bsuite's `find_solution`, in no score; "
        "at most 10,000 episodes a run):",
        "",
        *unscored_lines(unscored),
        "",
    ]
    return "\n".join(lines)


def draw(solutions: pd.DataFrame, experiment: str = "deep_sea") -> list[Path]:
    """The episodes-to-solve and wall-time figures of bsuite's ``experiment``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pipelines.plot import save

    runs = folded(solutions)
    agents = agent_order(runs["column"])
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    files = []
    fig, ax = plt.subplots(figsize=(7.5, 6.5), layout="constrained")
    sizes = np.arange(solutions["size"].min(), solutions["size"].max() + 1)
    ax.plot(sizes, 2.0**sizes, "k--", alpha=0.4, lw=1.5, label="$2^N$ (dithering)")
    ax.axhline(10_000, color="grey", lw=0.8, ls=":", label="budget (10,000 episodes)")
    for i, agent in enumerate(agents):
        sol = runs[runs["column"] == agent]
        colour = colours[i % len(colours)]
        jitter = (i - len(agents) / 2) * 0.12
        solved = sol[sol["solved"]]
        unsolved = sol[~sol["solved"] & (sol["censored"] == 0)]
        cut = sol[~sol["solved"] & (sol["censored"] > 0)]
        ax.scatter(solved["size"] + jitter, solved["episode"], s=12, color=colour, alpha=0.5)
        ax.scatter(unsolved["size"] + jitter, unsolved["episode"], s=22, color=colour,
                   marker="x", alpha=0.8)
        ax.scatter(cut["size"] + jitter, cut["episode"], s=26, color=colour, marker="^",
                   alpha=0.8)
        # the median line stops where runs were cut short: a cut run's episode is no median
        medians = sol.groupby("size")["episode"].median()
        medians = medians[~medians.index.isin(cut["size"])]
        ax.plot(medians.index, medians.values, color=colour, lw=1.5, label=title(agent))
    ax.set_yscale("log")
    ax.set_ylim(5, 3e4)
    ax.set_xlabel("Deep Sea size N")
    about = EXPERIMENTS[experiment]
    ax.set_ylabel(f"episodes until < {about['threshold']:.0%} bad episodes (bsuite)")
    ax.set_title(f"bsuite {experiment}: episodes to solve\n"
                 "(x: not solved in 10,000; ^: not solved in a run cut short, a lower bound)",
                 fontsize=10)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2)
    files += save(fig, f"{figure_prefix(experiment)}_episodes", FIGURES)

    fig, ax = plt.subplots(figsize=(7.5, 6.0), layout="constrained")
    for i, agent in enumerate(agents):
        sol = runs[runs["column"] == agent]
        medians = sol.groupby("size")["wall_seconds"].median()
        # runs cut short took less time than the whole budget would: a line of their own
        cut = medians.index.isin(sol.loc[sol["censored"] > 0, "size"])
        colour = colours[i % len(colours)]
        ax.plot(medians.index[~cut], medians.values[~cut], "o-", ms=3, color=colour,
                label=title(agent))
        if cut.any():
            ax.plot(medians.index[cut], medians.values[cut], "^--", ms=4, color=colour)
    ax.set_yscale("log")
    ax.set_xlabel("Deep Sea size N")
    ax.set_ylabel("wall seconds per run (median over seeds)")
    ax.set_title(f"bsuite {experiment}: wall time per run (until solved or 10,000 episodes)\n"
                 "(^ dashed: runs cut short at K episodes, less than the whole budget's time)",
                 fontsize=10)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2)
    files += save(fig, f"{figure_prefix(experiment)}_time", FIGURES)
    return files


def read_tables(folder: Path = RESULTS) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """The bsuite stage's ``solutions.csv``, ``scores.csv`` and ``solutions_unscored.csv``
    (``pipelines/bsuite.py``), as :func:`section` takes them."""
    return tuple(pd.read_csv(folder / f"{name}.csv") for name in TABLES)


def scored_experiments(results: Path = RESULTS) -> dict[str, Path]:
    """Each bsuite experiment of :data:`EXPERIMENTS` -> the folder of its tables, with
    ``results`` as deep_sea's (``pipelines.bsuite.experiment_folder``); an experiment other
    than deep_sea only where the bsuite stage has scored a group of it."""
    folders = {e: results / experiment_folder(e).relative_to(RESULTS) for e in EXPERIMENTS}
    return {e: f for e, f in folders.items() if e == "deep_sea" or (f / "scores.csv").is_file()}


def scored_tables(results: Path = RESULTS) -> dict[str, tuple[pd.DataFrame, ...]]:
    """Each experiment of :func:`scored_experiments` -> its tables (:func:`read_tables`)."""
    return {e: read_tables(folder) for e, folder in scored_experiments(results).items()}


def sections(tables: dict[str, tuple[pd.DataFrame, ...]]) -> str:
    """The report sections of :func:`scored_tables`' experiments, deep_sea's first: what
    reports/beyond.md holds and reports/claims.md ends with."""
    return "\n".join(section(*frames, experiment) for experiment, frames in tables.items())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--results", type=Path, default=RESULTS,
                        help="folder of deep_sea's tables (default results/bsuite); each other "
                             "experiment's are in its folder below it")
    args = parser.parse_args(argv)
    tables = scored_tables(args.results)
    for experiment, (solutions, _, _) in tables.items():
        draw(solutions, experiment)
    REPORT.parent.mkdir(parents=True, exist_ok=True)
    REPORT.write_text(sections(tables))
    print(REPORT.read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
