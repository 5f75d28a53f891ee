"""bsuite's deep_sea scoring of the ``bsuite_deep_sea`` runs, with bsuite's own code (issue 14).

Every run of ``experiment=bsuite_deep_sea`` logs its training episodes' returns (MLflow artifact
``episodes.csv``, :data:`adapt.evaluation.EPISODES_ARTIFACT`); rlberry's agents write the same
columns (``pipelines/rlberry_peers.py``). :func:`bsuite_log` turns them into bsuite's log
(``episode``, ``total_bad_episodes``, ``size``: the columns ``analysis._check_data`` requires)
with bsuite's bad-episode rule (:func:`adapt.envs.deepsea.bsuite_bad_episodes`), and
:func:`solutions` / :func:`scores` call ``bsuite.experiments.deep_sea.analysis.find_solution``
and ``.score``: the criterion is bsuite's, not re-implemented.

We log every episode; bsuite's own logger (``bsuite.utils.wrappers.Logging``) writes rows at
logarithmically spaced episodes only (1, ..., 10, 12, 14, 17, 20, 25, ...), so bsuite's
episode-to-solve is the first logged episode at or after ours (at most ~20% later); sizes solved
and the score are the same unless the crossing falls within the last 20% before 2^N + 100.

    python -m pipelines.bsuite --extra results/bsuite_deep_sea/rlberry_psrl.csv.gz  # the tables
    python -m pipelines.bsuite --episodes ppo.csv.gz   # this store's runs, as an --extra table
"""

from __future__ import annotations

import argparse
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd

from adapt.envs.deepsea import bsuite_bad_episodes

RESULTS = Path(__file__).resolve().parents[1] / "results" / "bsuite_deep_sea"
EXPERIMENT = "bsuite_deep_sea"
#: what identifies one run of bsuite's sweep besides its size
RUN_KEYS = ["agent", "seed"]
#: one run: its keys and its size
RUN = [*RUN_KEYS, "size"]


def bsuite_log(returns: Iterable[float], size: int, **ids) -> pd.DataFrame:
    """bsuite's deep_sea log of one run: one row per episode (1, 2, ...) with the running
    ``total_bad_episodes`` (bsuite's ``DeepSea.bsuite_info``), ``size`` and the ``ids`` columns."""
    bad = bsuite_bad_episodes(np.fromiter(returns, dtype=np.float64))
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


def _analysis():
    """bsuite's deep_sea analysis module. Importing it sets matplotlib's global style (plotnine's
    ggplot rcParams: grey axes, 16-pt ticks, 12.8 x 8.8 in figures), which would change every
    later figure of the process; the import runs inside ``rc_context``, which restores them."""
    import matplotlib

    with matplotlib.rc_context():
        from bsuite.experiments.deep_sea import analysis
    return analysis


def solutions(logs: pd.DataFrame, sweep_vars: list[str] = RUN_KEYS) -> pd.DataFrame:
    """bsuite's ``find_solution``: per run and size, the first ``episode`` whose running bad
    fraction is below 0.9 (``solved``) or the last episode logged (unsolved)."""
    analysis = _analysis()
    with _pandas_compat():
        found = analysis.find_solution(logs, sweep_vars=sweep_vars, merge=False)
    return found.sort_values([*sweep_vars, "size"]).reset_index(drop=True)


def scores(logs: pd.DataFrame) -> pd.DataFrame:
    """bsuite's ``score`` of each (agent, seed): the fraction of its sizes solved before episode
    2^N + 100. bsuite scores one run per size, so each seed's sweep is scored on its own."""
    analysis = _analysis()
    rows = []
    with _pandas_compat():
        for (agent, seed), log in logs.groupby(RUN_KEYS):
            rows.append({"agent": agent, "seed": seed, "score": float(analysis.score(log)),
                         "sizes": int(log["size"].nunique())})
    return pd.DataFrame(rows)


#: the episode table of any agent (ours from MLflow, rlberry's from pipelines/rlberry_peers.py)
EPISODE_COLUMNS = ["agent", "seed", "size", "episode", "return", "wall_seconds"]


def mlflow_episodes(runs: Iterable[Mapping], download) -> pd.DataFrame:
    """The episode table (:data:`EPISODE_COLUMNS`) of finished MLflow runs
    (``adapt.tracking.experiment_runs`` dicts, oldest first: of two runs of one agent, seed and
    size the newest counts); ``download(run_id) -> Path`` fetches a run's ``episodes.csv``."""
    latest = {}
    for run in runs:
        if run["status"] == "FINISHED" and "sweep.role" not in run["tags"]:
            key = (run["tags"]["label"], run["params"]["seed"], run["params"]["n"])
            latest[key] = run
    tables = []
    for run in latest.values():
        episodes = pd.read_csv(download(run["run_id"]))
        tables.append(pd.DataFrame({
            "agent": run["tags"]["label"],
            "seed": int(run["params"]["seed"]),
            "size": int(run["params"]["n"]),
            "episode": np.arange(1, len(episodes) + 1),
            "return": episodes["return"].to_numpy(),
            "wall_seconds": (run["end_time"] - run["start_time"]) / 1000.0,
        }))
    return pd.concat(tables, ignore_index=True) if tables else pd.DataFrame(columns=EPISODE_COLUMNS)


def bsuite_logs(episodes: pd.DataFrame) -> pd.DataFrame:
    """bsuite's logs (:func:`bsuite_log`) of every run of an episode table, with its
    ``wall_seconds``."""
    logs = [
        bsuite_log(run.sort_values("episode")["return"], size, agent=agent, seed=seed,
                   wall_seconds=float(run["wall_seconds"].iloc[0]))
        for (agent, seed, size), run in episodes.groupby(RUN)
    ]
    return pd.concat(logs, ignore_index=True)


def tracked_episodes(cache: Path) -> pd.DataFrame:
    """The episode table of experiment ``bsuite_deep_sea`` in the tracking store."""
    from adapt.evaluation import EPISODES_ARTIFACT
    from adapt.tracking import client, experiment_runs

    mlflow_client = client()

    def download(run_id: str) -> Path:
        target = str(_mkdir(cache / run_id))
        return Path(mlflow_client.download_artifacts(run_id, EPISODES_ARTIFACT, target))

    return mlflow_episodes(experiment_runs(EXPERIMENT, mlflow_client), download)


def export(folder: Path = RESULTS, extra: Iterable[Path] = ()) -> dict[str, pd.DataFrame]:
    """Write ``solutions.csv`` (per agent, seed, size: bsuite's episode and solved flag, wall
    seconds) and ``scores.csv`` (bsuite's score per agent and seed) from the MLflow runs of
    experiment ``bsuite_deep_sea`` and the ``extra`` episode tables (rlberry's peers)."""
    folder.mkdir(parents=True, exist_ok=True)
    parts = [tracked_episodes(folder / "artifacts"), *(pd.read_csv(path) for path in extra)]
    logs = bsuite_logs(pd.concat([p for p in parts if len(p)], ignore_index=True))
    walls = logs.groupby(RUN)["wall_seconds"].first().reset_index()
    found = solutions(logs.drop(columns="wall_seconds")).merge(walls, on=RUN)
    scored = scores(logs.drop(columns="wall_seconds"))
    found.to_csv(folder / "solutions.csv", index=False)
    scored.to_csv(folder / "scores.csv", index=False)
    return {"solutions": found, "scores": scored}


def _mkdir(path: Path) -> Path:
    path.mkdir(parents=True, exist_ok=True)
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--extra", type=Path, nargs="*", default=[],
                        help="episode tables of other agents (agent, seed, size, episode, return, "
                             "wall_seconds), e.g. rlberry's")
    parser.add_argument("--episodes", type=Path, metavar="TABLE",
                        help="write the tracking store's runs as such a table (e.g. PPO's, run by "
                             "hand: experiment=bsuite_deep_sea_ppo) and score nothing")
    args = parser.parse_args(argv)
    if args.episodes:
        table = tracked_episodes(_mkdir(args.episodes.parent) / "artifacts")
        table.to_csv(args.episodes, index=False)
        print(f"{args.episodes}: {table.groupby(RUN).ngroups} runs")
        return 0
    tables = export(RESULTS, args.extra)
    print(tables["scores"].groupby("agent")["score"].agg(["mean", "min", "max", "count"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
