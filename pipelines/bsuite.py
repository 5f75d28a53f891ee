"""bsuite's scoring of the bsuite run groups (their presets: ``episodes: true``), with bsuite's
own code (issue 14), from their committed episode tables only (no MLflow store needed): each
group by the analysis of its bsuite experiment (``pipeline.bsuite``: deep_sea by default,
deep_sea_stochastic for the stochastic Deep Sea; issue 33).

Each group's training episodes are in ``results/episodes/<group>.csv.gz``
(``pipelines.episodes``, written from the runs' MLflow artifacts by dvc.yaml's
``episodes@<group>``); rlberry's agents write the same columns (``pipelines/rlberry_peers.py``).
:func:`bsuite_log` turns them into bsuite's log (``episode``, ``total_bad_episodes``,
``size``: the columns ``analysis._check_data`` requires) with the bad-episode flags the env
reported (the tables' ``bad`` column: the stochastic Deep Sea) or, without them, bsuite's
bad-episode rule on the returns (:func:`adapt.core.envs.deepsea.bsuite_bad_episodes`, the
deterministic one), and :func:`solutions` / :func:`scores` call the analysis module's
``find_solution`` and ``score`` (``bsuite.experiments.deep_sea.analysis``, or
``deep_sea_stochastic.analysis``: threshold 0.8 from episode 100 on): the criterion is bsuite's,
not re-implemented.

A run group cut short (fewer episodes a run than bsuite's 10,000, to fit the machine) is
censored: bsuite's ``find_solution`` marks its unsolved runs not ``finished``, and
:func:`export` names that table's agent ``<agent>@K`` (K: the episodes those runs got), as
``pipelines/rlberry_peers.py --budget K`` names rlberry's; ``pipelines.beyond`` reports such
runs as lower bounds.

We log every episode; bsuite's own logger (``bsuite.utils.wrappers.Logging``) writes rows at
logarithmically spaced episodes only (1, ..., 10, 12, 14, 17, 20, 25, ...), so bsuite's
episode-to-solve is the first logged episode at or after ours (at most ~20% later); sizes solved
and the score are the same unless the crossing falls within the last 20% before 2^N + 100.

    # each bsuite experiment of the index (its groups' results/episodes/<group>.csv.gz and
    # rlberry's tables): deep_sea -> results/bsuite/solutions.csv and scores.csv,
    # deep_sea_stochastic -> results/bsuite/deep_sea_stochastic/ (presets' pipeline.bsuite)
    python -m pipelines.bsuite
    # one table, scored by deep_sea_stochastic's analysis, into a folder of its own
    python -m pipelines.bsuite results/episodes/<group>.csv.gz \
        --analysis bsuite.experiments.deep_sea_stochastic.analysis --out <folder>
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from adapt.core.envs.deepsea import bsuite_bad_episodes
from pipelines.episodes import BAD, RUN, read_episodes

RESULTS = Path(__file__).resolve().parents[1] / "results" / "bsuite"
#: every episode table: our run groups' (dvc.yaml episodes@) and rlberry's peers'
EPISODES = RESULTS.parent / "episodes"
#: the index (``pipelines.index``): which run groups each bsuite experiment scores
INDEX = RESULTS.parent / "index.yaml"
#: what identifies one run of bsuite's sweep besides its size
RUN_KEYS = ["agent", "seed"]


def analysis_module(experiment: str) -> str:
    """bsuite's analysis module of its experiment ``experiment`` (a preset's ``pipeline.bsuite``:
    ``deep_sea``, ``deep_sea_stochastic``)."""
    return f"bsuite.experiments.{experiment}.analysis"


#: bsuite's analysis of its deep_sea experiment (the default of :func:`solutions`, :func:`scores`)
DEEP_SEA = analysis_module("deep_sea")


def experiment_folder(experiment: str) -> Path:
    """Where the tables of bsuite's ``experiment`` are: ``results/bsuite/`` for deep_sea (its
    scores, and rlberry's episode tables ``rlberry_*.csv.gz``), ``results/bsuite/<experiment>/``
    for the others."""
    return RESULTS if experiment == "deep_sea" else RESULTS / experiment


def experiment_tables(experiment: str, groups: Iterable[str]) -> list[Path]:
    """The episode tables bsuite's ``experiment`` scores: its run groups' (``results/episodes/``,
    the index's ``bsuite_experiments``), then rlberry's in its folder."""
    return [*(EPISODES / f"{group}.csv.gz" for group in sorted(groups)),
            *sorted(experiment_folder(experiment).glob("rlberry_*.csv.gz"))]


def bsuite_log(
    returns: Iterable[float], size: int, bad: Iterable[bool] | None = None, **ids
) -> pd.DataFrame:
    """bsuite's deep_sea log of one run: one row per episode (1, 2, ...) with the running
    ``total_bad_episodes`` (bsuite's ``DeepSea.bsuite_info``), ``size`` and the ``ids`` columns.
    The episodes' bad flags are ``bad`` where the env reported them, else read from the returns
    (deterministic Deep Sea only, :func:`bsuite_bad_episodes`)."""
    returns = np.fromiter(returns, dtype=np.float64)
    if bad is None:
        bad = bsuite_bad_episodes(returns)
    else:
        bad = np.fromiter(bad, dtype=bool)
        if len(bad) != len(returns):
            raise ValueError(f"{len(bad)} bad-episode flags for {len(returns)} episodes")
    log = pd.DataFrame(
        {
            "episode": np.arange(1, len(bad) + 1),
            "total_bad_episodes": np.cumsum(bad),
            "size": int(size),
        }
    )
    for key, value in ids.items():
        log[key] = value
    return log


@contextmanager
def _pandas_compat() -> Iterator[None]:
    """bsuite 0.3.6's ``find_solution`` calls ``Series.append``, which pandas 2 removed; for the
    call only, it is given back as ``pd.concat([self, other])`` (what pandas 1's did)."""
    had = hasattr(pd.Series, "append")
    if not had:
        pd.Series.append = lambda self, other: pd.concat([self, other])
    try:
        yield
    finally:
        if not had:
            del pd.Series.append


def _analysis(module: str = DEEP_SEA):
    """bsuite's analysis module ``module`` (deep_sea's or deep_sea_stochastic's). Importing it
    sets matplotlib's global style (plotnine's ggplot rcParams: grey axes, 16-pt ticks,
    12.8 x 8.8 in figures), which would change every later figure of the process; the import
    runs inside ``rc_context``, which restores them."""
    import matplotlib

    with matplotlib.rc_context():
        return importlib.import_module(module)


def solutions(
    logs: pd.DataFrame, sweep_vars: list[str] = RUN_KEYS, analysis: str = DEEP_SEA
) -> pd.DataFrame:
    """bsuite's ``find_solution`` of ``analysis``: per run and size, the first ``episode`` whose
    running bad fraction is below its threshold (deep_sea: 0.9; deep_sea_stochastic: 0.8, from
    episode 100 on) (``solved``), or the last episode logged (unsolved)."""
    module = _analysis(analysis)
    with _pandas_compat():
        # deep_sea_stochastic's find_solution merges its rows with the log's columns (deep_sea's
        # does with its default merge=True): only find_solution's own columns are kept
        found = module.find_solution(logs, sweep_vars=sweep_vars)
    keys = [*sweep_vars, "size"] if "size" not in sweep_vars else list(sweep_vars)
    found = found[[*keys, "episode", "solved", "finished"]]
    return found.sort_values([*sweep_vars, "size"]).reset_index(drop=True)


def scores(logs: pd.DataFrame, analysis: str = DEEP_SEA) -> pd.DataFrame:
    """bsuite's ``score`` (of ``analysis``) of each (agent, seed): the fraction of its sizes
    solved before episode 2^N + 100. bsuite scores one run per size, so each seed's sweep is
    scored on its own."""
    analysis = _analysis(analysis)
    rows = []
    with _pandas_compat():
        for (agent, seed), log in logs.groupby(RUN_KEYS):
            rows.append({"agent": agent, "seed": seed, "score": float(analysis.score(log)),
                         "sizes": int(log["size"].nunique())})
    return pd.DataFrame(rows)


def bsuite_logs(episodes: pd.DataFrame) -> pd.DataFrame:
    """bsuite's logs (:func:`bsuite_log`) of every run of an episode table, with its
    ``wall_seconds`` (and its ``table``, where ``episodes`` has that column: :func:`export`)."""
    keys = [key for key in ("table", *RUN) if key in episodes]
    logs = []
    for values, run in episodes.groupby(keys):
        ids = dict(zip(keys, values, strict=True))
        run = run.sort_values("episode")
        bad = run[BAD].astype(bool) if BAD in run and run[BAD].notna().all() else None
        logs.append(bsuite_log(run["return"], ids.pop("size"), bad, **ids,
                               wall_seconds=float(run["wall_seconds"].iloc[0])))
    return pd.concat(logs, ignore_index=True)


def censored_name(agent: str, budget: int) -> str:
    """``<agent>@K``: the agent of runs cut at K episodes instead of bsuite's 10,000 (also
    written by ``pipelines/rlberry_peers.py --budget``, which runs in a venv of its own)."""
    return f"{agent}@{budget}"


def censored_at(agent: str) -> int | None:
    """K of an agent ``<name>@K`` (:func:`censored_name`); ``None`` for a whole-budget agent."""
    _, _, budget = agent.partition("@")
    return int(budget) if budget else None


def base(agent: str) -> str:
    """The agent a censored ``<name>@K`` is a cut-short run of (itself otherwise)."""
    return agent.partition("@")[0]


def censored(logs: pd.DataFrame, found: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``logs`` and ``found`` (:func:`solutions` of ``logs``, with a column ``table``) with each
    table's agent renamed ``<agent>@K`` where bsuite found runs of it neither solved nor
    ``finished`` (cut before 10,000 episodes; K: the most episodes such a run got). An agent
    already named ``…@K`` (rlberry's ``--budget``) keeps its name."""
    cut = found[~found["finished"].astype(bool) & found["agent"].map(censored_at).isna()]
    budgets = cut.groupby(["table", "agent"])["episode"].max()
    names = pd.Series({key: censored_name(key[1], int(k)) for key, k in budgets.items()},
                      dtype=object)
    if names.empty:
        return logs, found

    def rename(frame: pd.DataFrame) -> pd.Series:
        cut_name = names.reindex(pd.MultiIndex.from_frame(frame[["table", "agent"]])).to_numpy()
        return frame["agent"].where(pd.isna(cut_name), pd.Series(cut_name, index=frame.index))

    return logs.assign(agent=rename(logs)), found.assign(agent=rename(found))


def sweep_sizes(analysis: str = DEEP_SEA) -> set[int]:
    """The sizes of the bsuite experiment of ``analysis`` (its ``sweep`` module; deep_sea's and
    deep_sea_stochastic's: N = 10, 12, ..., 50), the only ones its score counts."""
    sweep = importlib.import_module(analysis.rpartition(".")[0] + ".sweep")
    return {int(setting["size"]) for setting in sweep.SETTINGS}


def export(
    tables: Iterable[Path], folder: Path = RESULTS, analysis: str = DEEP_SEA
) -> dict[str, pd.DataFrame]:
    """Write ``solutions.csv`` (per agent, seed, size: bsuite's episode and solved flag, wall
    seconds) and ``scores.csv`` (bsuite's score per agent and seed) to ``folder`` from episode
    tables (``pipelines.episodes``: our run groups' and rlberry's peers'); a table cut short is
    a censored agent of its own (:func:`censored`). Runs at sizes outside bsuite's sweep
    (:func:`sweep_sizes`, e.g. N = 100) are found the same way but go to
    ``solutions_unscored.csv`` and into no score. ``analysis``: bsuite's analysis module."""
    parts = [read_episodes(path).assign(table=i) for i, path in enumerate(tables)]
    logs = bsuite_logs(pd.concat([p for p in parts if len(p)], ignore_index=True))
    walls = logs.groupby(["table", *RUN])["wall_seconds"].first().reset_index()
    found = solutions(logs.drop(columns="wall_seconds"), ["table", *RUN_KEYS], analysis)
    logs, found = censored(logs, found.merge(walls, on=["table", *RUN]))
    found = found.drop(columns="table").sort_values(RUN).reset_index(drop=True)
    scored_sizes = sweep_sizes(analysis)
    scored = scores(logs[logs["size"].isin(scored_sizes)].drop(columns=["wall_seconds", "table"]),
                    analysis)
    in_sweep = found["size"].isin(scored_sizes)
    tables = {"solutions": found[in_sweep], "unscored": found[~in_sweep], "scores": scored}
    folder.mkdir(parents=True, exist_ok=True)
    tables["solutions"].to_csv(folder / "solutions.csv", index=False)
    tables["unscored"].to_csv(folder / "solutions_unscored.csv", index=False)
    scored.to_csv(folder / "scores.csv", index=False)
    return tables


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("tables", type=Path, nargs="*",
                        help="episode tables (pipelines.episodes); default: each bsuite "
                             "experiment of results/index.yaml (bsuite_experiments) scores its "
                             "groups' results/episodes/<group>.csv.gz, then rlberry's tables")
    parser.add_argument("--analysis", default=DEEP_SEA,
                        help=f"with tables: bsuite's analysis module (default {DEEP_SEA}; the "
                             "stochastic experiment's: "
                             "bsuite.experiments.deep_sea_stochastic.analysis)")
    parser.add_argument("--out", type=Path, default=RESULTS,
                        help="with tables: folder of solutions.csv, scores.csv "
                             "(default results/bsuite)")
    args = parser.parse_args(argv)
    if args.tables:
        jobs = [(args.tables, args.out, args.analysis)]
    else:
        experiments = yaml.safe_load(INDEX.read_text())["bsuite_experiments"]
        jobs = [(experiment_tables(experiment, groups), experiment_folder(experiment),
                 analysis_module(experiment)) for experiment, groups in experiments.items()]
    missing = [str(path) for tables, _, _ in jobs for path in tables if not path.is_file()]
    if missing:
        raise SystemExit(f"no such episode table: {', '.join(missing)}")
    for tables, out, analysis in jobs:
        scored = export(tables, out, analysis)
        print(f"{analysis} -> {out}")
        print(scored["scores"].groupby("agent")["score"].agg(["mean", "min", "max", "count"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
