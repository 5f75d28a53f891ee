"""The committed studies replay: the sweeper's sampler, given a committed study's trials 0..k-1
with their committed values, proposes its trial k (CONTRIBUTING.md, "The results version": every
trial a sweep proposes is behaviour).

A study of the pipeline runs one trial at a time (``pipelines.contour`` runs studies side by side,
each with one job), so trial k was proposed from exactly the trials before it. Only the tables
whose ``sweep@`` stage is current (its ``dvc.lock`` entry equal to its index entry) are replayed:
a stale table was proposed under an older results version. An upgrade of Optuna that changes a
proposal fails here until the version is bumped and the stale stages re-run.
"""

from __future__ import annotations

import csv
from pathlib import Path

import optuna
import yaml
from optuna.trial import TrialState, create_trial

from hydra_plugins.adapt_sweeper import _space
from hydra_plugins.adapt_sweeper._sampler import TrialSeededSampler

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = ROOT / "adapt" / "conf" / "experiment"
#: start-up (random) trials and a few of TPE's proposals
REPLAYED = 15


def current_tables() -> list[str]:
    """The contour figures whose committed trials.csv is current (dvc.lock == index)."""
    index = yaml.safe_load((ROOT / "results" / "index.yaml").read_text())
    lock = yaml.safe_load((ROOT / "dvc.lock").read_text())["stages"]
    current = []
    for figure, entry in index["sweep"].items():
        locked = lock.get(f"sweep@{figure}", {}).get("params", {})
        if locked.get("results/index.yaml", {}).get(f"sweep.{figure}") == entry:
            current.append(figure)
    return current


def sweeper_settings(preset: str) -> tuple[dict, int]:
    """A preset's search space and sampler seed (its own, else ``_sweep.yaml``'s)."""
    base = yaml.safe_load((EXPERIMENTS / "_sweep.yaml").read_text())["hydra"]["sweeper"]
    own = yaml.safe_load((EXPERIMENTS / f"{preset}.yaml").read_text())
    sweeper = {**base, **((own.get("hydra") or {}).get("sweeper") or {})}
    space, _ = _space.parse([f"{k}={v}" for k, v in sweeper["params"].items()])
    return space, int((sweeper.get("sampler") or base["sampler"])["seed"])


def replay(rows: list[dict], space: dict, seed: int) -> list[tuple[int, list, list]]:
    """(number, proposed, committed) of the first :data:`REPLAYED` trials that differ."""
    names = list(space)
    differ = []
    rows = sorted(rows, key=lambda r: int(r["number"]))
    for k, row in enumerate(rows[:REPLAYED]):
        sampler = TrialSeededSampler(lambda s: optuna.samplers.TPESampler(seed=s), names, seed)
        study = optuna.create_study(direction="maximize", sampler=sampler)
        for before in rows[:k]:
            params = {n: int(before[n]) for n in names}
            if before["state"] == "COMPLETE":
                study.add_trial(
                    create_trial(params=params, distributions=space, value=float(before["value"]))
                )
            else:
                study.add_trial(
                    create_trial(params=params, distributions=space, state=TrialState.FAIL)
                )
        trial = study.ask()
        assert trial.number == int(row["number"])
        proposed = [_space.suggest(trial, n, d) for n, d in space.items()]
        committed = [int(row[n]) for n in names]
        if proposed != committed:
            differ.append((k, proposed, committed))
    return differ


def test_every_current_committed_study_replays_its_first_trials() -> None:
    optuna.logging.set_verbosity(optuna.logging.ERROR)
    figures = current_tables()
    assert figures, "no sweep@ stage is current: dvc repro the stale ones (pipelines.index --stale)"
    studies = 0
    for figure in figures:
        with open(ROOT / "results" / figure / "trials.csv", newline="") as table:
            rows = list(csv.DictReader(table))
        for name in sorted({r["study"] for r in rows}):
            space, seed = sweeper_settings(name.split("/")[0])
            differ = replay([r for r in rows if r["study"] == name], space, seed)
            assert not differ, f"{figure}: study {name}: trials (k, proposed, committed) {differ}"
            studies += 1
    assert studies >= len(figures)


def test_the_replay_fails_on_a_changed_value() -> None:
    """The replay is sensitive: the study's own trials with one start-up value changed make
    TPE propose another trial 10 (so the test above can fail)."""
    optuna.logging.set_verbosity(optuna.logging.ERROR)
    space, seed = sweeper_settings("fig4_14")
    sampler = TrialSeededSampler(lambda s: optuna.samplers.TPESampler(seed=s), list(space), seed)
    study = optuna.create_study(direction="maximize", sampler=sampler)
    rows = []
    for number in range(11):
        trial = study.ask()
        params = [_space.suggest(trial, n, d) for n, d in space.items()]
        value = float(params[0] % 7 + params[1] % 5)
        study.tell(trial, value)
        rows.append(
            {
                "number": str(number),
                "state": "COMPLETE",
                "value": str(value),
                **{n: str(p) for n, p in zip(space, params, strict=True)},
            }
        )
    assert replay(rows, space, seed) == []
    rows[3]["value"] = str(100.0)
    assert [k for k, _, _ in replay(rows, space, seed)] == [10]
