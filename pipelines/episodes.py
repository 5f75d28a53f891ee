"""``python -m pipelines.episodes <group>``: a bsuite run group's training episodes, as a table
committed to the repository (issue 14; issue 15: redrawable from a fresh clone).

Every run of a bsuite group logs its training episodes' returns (MLflow artifact
``episodes.csv``, :data:`adapt.core.evaluation.EPISODES_ARTIFACT`). This stage of dvc.yaml
(``episodes@<group>`` for each preset with ``pipeline.episodes: true``, right after
``run@<group>``, while the runs are in the store) writes them to
``results/episodes/<group>.csv.gz``; ``pipelines/bsuite.py`` scores those tables only, so the
scores, figures and report are redrawn on a clone that has no MLflow store.

The table is the episode table (:data:`EPISODE_COLUMNS`) run-length encoded: one row per
stretch of consecutive episodes of a run with the same return (``episode``: its first,
``episodes``: how many). Runs on an env that reports bsuite's bad episodes (the stochastic Deep
Sea, ``info["bad_episode"]``: their returns cannot tell) have a column ``bad`` (0/1) too, and a
stretch also ends where it changes; other tables have none. An agent that has settled on a path
repeats its return exactly, so 10,000 episodes take a few dozen rows; :func:`expand` gives back
every episode, bit for bit.

    python -m pipelines.episodes <group>                  # results/episodes/<group>.csv.gz
    python -m pipelines.episodes <group> --out t.csv.gz   # elsewhere
"""

from __future__ import annotations

import argparse
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from pipelines.export import GZIP

RESULTS = Path(__file__).resolve().parents[1] / "results"
#: one run of a bsuite sweep: its agent (the run's label), seed and Deep Sea size
RUN = ["agent", "seed", "size"]
#: the episode table of any agent (ours from MLflow, rlberry's from pipelines/rlberry_peers.py)
EPISODE_COLUMNS = [*RUN, "episode", "return", "wall_seconds"]
#: its run-length encoding: ``episodes`` consecutive episodes from ``episode`` on, one return
COMPACT_COLUMNS = [*RUN, "episode", "episodes", "return", "wall_seconds"]
#: the optional column of an episode table: bsuite's bad-episode flag, where the env reported it
BAD = "bad"


def _with_bad(columns: list[str], table: pd.DataFrame) -> list[str]:
    """``columns``, and :data:`BAD` after ``return`` where ``table`` has it."""
    if BAD not in table.columns:
        return columns
    at = columns.index("return") + 1
    return [*columns[:at], BAD, *columns[at:]]


def mlflow_episodes(runs: Iterable[Mapping], download) -> pd.DataFrame:
    """The episode table (:data:`EPISODE_COLUMNS`) of finished MLflow runs
    (``adapt.run.tracking.experiment_runs`` dicts, oldest first: of two runs of one agent, seed and
    size the newest counts); ``download(run_id) -> Path`` fetches a run's ``episodes.csv``."""
    latest = {}
    for run in runs:
        if run["status"] == "FINISHED" and "sweep.role" not in run["tags"]:
            key = (run["tags"]["label"], run["params"]["seed"], run["params"]["n"])
            latest[key] = run
    tables = []
    for run in latest.values():
        episodes = pd.read_csv(download(run["run_id"]))
        table = pd.DataFrame({
            "agent": run["tags"]["label"],
            "seed": int(run["params"]["seed"]),
            "size": int(run["params"]["n"]),
            "episode": np.arange(1, len(episodes) + 1),
            "return": episodes["return"].to_numpy(),
            "wall_seconds": (run["end_time"] - run["start_time"]) / 1000.0,
        })
        if BAD in episodes.columns:
            table.insert(5, BAD, episodes[BAD].to_numpy(dtype=np.int64))
        tables.append(table)
    if not tables:
        return pd.DataFrame(columns=EPISODE_COLUMNS)
    flagged = {BAD in table.columns for table in tables}
    if len(flagged) > 1:
        raise ValueError("some runs report bad episodes and some do not: one env per run group")
    return pd.concat(tables, ignore_index=True)


def tracked_episodes(experiment: str, cache: Path) -> pd.DataFrame:
    """The episode table of an MLflow experiment of the tracking store (artifacts downloaded
    under ``cache``)."""
    from adapt.core.evaluation import EPISODES_ARTIFACT
    from adapt.run.tracking import client, experiment_runs

    mlflow_client = client()

    def download(run_id: str) -> Path:
        target = cache / run_id
        target.mkdir(parents=True, exist_ok=True)
        return Path(mlflow_client.download_artifacts(run_id, EPISODES_ARTIFACT, str(target)))

    return mlflow_episodes(experiment_runs(experiment, mlflow_client), download)


def compact(table: pd.DataFrame) -> pd.DataFrame:
    """Run-length encoding (:data:`COMPACT_COLUMNS`) of an episode table: a new row wherever the
    run or the return changes."""
    table = table.sort_values([*RUN, "episode"]).reset_index(drop=True)
    if table.empty:
        return pd.DataFrame(columns=_with_bad(COMPACT_COLUMNS, table))
    keys = table[RUN]
    new_run = (keys != keys.shift()).any(axis=1).to_numpy()
    returns = table["return"].to_numpy(dtype=np.float64)
    starts = new_run | np.r_[True, returns[1:] != returns[:-1]]
    if BAD in table.columns:
        bad = table[BAD].to_numpy()
        starts |= np.r_[True, bad[1:] != bad[:-1]]
    first = np.flatnonzero(starts)
    kept = _with_bad([*RUN, "episode", "return", "wall_seconds"], table)
    rows = table.iloc[first][kept].reset_index(drop=True)
    rows.insert(4, "episodes", np.diff(np.r_[first, len(table)]))
    return rows[_with_bad(COMPACT_COLUMNS, table)]


def expand(rows: pd.DataFrame) -> pd.DataFrame:
    """The episode table a run-length encoded one (:func:`compact`) stands for."""
    counts = rows["episodes"].to_numpy(dtype=np.int64)
    table = rows.loc[rows.index.repeat(counts), _with_bad([*RUN, "return", "wall_seconds"], rows)]
    offsets = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    table.insert(3, "episode", np.repeat(rows["episode"].to_numpy(np.int64), counts) + offsets)
    return table.reset_index(drop=True)[_with_bad(EPISODE_COLUMNS, rows)]


def read_episodes(path: Path) -> pd.DataFrame:
    """An episode table from a file: run-length encoded (``episodes`` column) or one row per
    episode (rlberry's, :data:`EPISODE_COLUMNS`); with its ``bad`` column where it has one."""
    table = pd.read_csv(path)
    if "episodes" in table.columns:
        return expand(table)
    return table[_with_bad(EPISODE_COLUMNS, table)]


def write_episodes(experiment: str, out: Path) -> pd.DataFrame:
    """Write the compact episode table of ``experiment``'s runs to ``out`` (gzip'd without a time
    stamp, :data:`pipelines.export.GZIP`: the same table is the same bytes)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    # the downloads go to a folder of their own, never beside the table: results/episodes/ is a
    # dependency of the bsuite stage, and a leftover there would change its hash on this machine
    with tempfile.TemporaryDirectory(prefix="adapt-episodes-") as cache:
        table = tracked_episodes(experiment, Path(cache))
    if table.empty:
        raise ValueError(f"{experiment}: no finished runs in the tracking store")
    rows = compact(table)
    rows.to_csv(out, index=False, compression=GZIP)
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("group", help="the run group (MLflow experiment)")
    parser.add_argument("--out", type=Path, help="default: results/episodes/<group>.csv.gz")
    args = parser.parse_args(argv)
    out = args.out or RESULTS / "episodes" / f"{args.group}.csv.gz"
    try:
        rows = write_episodes(args.group, out)
    except ValueError as error:
        raise SystemExit(str(error)) from None
    episodes = int(rows["episodes"].sum())
    print(f"{out}: {rows.groupby(RUN).ngroups} runs, {episodes:,} episodes in {len(rows):,} rows")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
