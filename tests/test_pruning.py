"""Pruners of the sweeper (docs/guide/sweeper.md, "Pruners"): a trial's steps are its seeds."""

from __future__ import annotations

import optuna
import pytest
from hydra.utils import instantiate
from omegaconf import OmegaConf
from optuna.trial import TrialState

from adapt.sweeps.pruning import PRUNER_ATTR, TrialPruning, recorded_pruner
from adapt.sweeps.studies import SweepError
from hydra_plugins.adapt_sweeper._loop import done_text
from hydra_plugins.adapt_sweeper.config import PRUNERS
from tests.test_sweep import TINY, Sweep, by_role, composed

CLASSES = {
    "none": optuna.pruners.NopPruner,
    "median": optuna.pruners.MedianPruner,
    "percentile": optuna.pruners.PercentilePruner,
    "successive_halving": optuna.pruners.SuccessiveHalvingPruner,
    "hyperband": optuna.pruners.HyperbandPruner,
    "threshold": optuna.pruners.ThresholdPruner,
}


def test_the_pruner_group_is_the_one_the_tests_know_and_none_by_default() -> None:
    assert set(PRUNERS) == set(CLASSES)
    cfg = composed("experiment=fig4_15")
    assert cfg.hydra.runtime.choices["hydra/sweeper/pruner"] == "none"
    assert recorded_pruner(cfg.hydra.sweeper.pruner) is None  # nothing recorded, no reports


@pytest.mark.parametrize("name", sorted(set(CLASSES) - {"none"}))
def test_each_pruner_config_composes_and_builds_its_pruner(name: str) -> None:
    bound = ["hydra.sweeper.pruner.lower=0.5"] if name == "threshold" else []
    cfg = composed("experiment=fig4_15", f"hydra/sweeper/pruner={name}", *bound)
    assert cfg.hydra.runtime.choices["hydra/sweeper/pruner"] == name
    recorded = recorded_pruner(cfg.hydra.sweeper.pruner)
    assert type(instantiate(recorded)) is CLASSES[name]


def test_a_threshold_without_bounds_is_one_line() -> None:
    cfg = composed("experiment=fig4_15", "hydra/sweeper/pruner=threshold")
    with pytest.raises(SweepError) as raised:
        recorded_pruner(cfg.hydra.sweeper.pruner)
    assert str(raised.value) == (
        "hydra.sweeper.pruner: optuna.pruners.ThresholdPruner: "
        "Either lower or upper must be specified."
    )


class QuietPruner(optuna.pruners.NopPruner):
    """A pruner that prunes nothing under another name."""


def test_any_pruner_that_prunes_nothing_is_recorded_as_none() -> None:
    """One rule for "no pruning", shared by the sweep (what the study records) and the index
    (what a study's identity hashes): a NopPruner, or any subclass of it."""
    cfg = composed("experiment=fig4_15", "hydra.sweeper.pruner._target_="
                   "tests.test_pruning.QuietPruner")
    assert recorded_pruner(cfg.hydra.sweeper.pruner) is None


def test_a_config_that_builds_no_pruner_is_one_line() -> None:
    cfg = OmegaConf.create({"_target_": "optuna.samplers.RandomSampler"})
    with pytest.raises(SweepError, match="^hydra.sweeper.pruner: optuna.samplers.RandomSampler "):
        recorded_pruner(cfg)


def test_a_trial_is_pruned_below_the_median_of_the_others_at_its_step(tmp_path) -> None:
    """MedianPruner over two finished trials whose seed-0 means are 1.0 and 3.0 (median 2.0):
    a trial reporting 1.5 after its first seed is pruned, one reporting 2.5 is not; both
    reports are stored as the trials' intermediate values."""
    storage = f"sqlite:///{tmp_path / 'optuna.db'}"
    study = optuna.create_study(study_name="s", storage=storage, direction="maximize")
    median = {"_target_": "optuna.pruners.MedianPruner", "n_startup_trials": 2}
    study.set_user_attr(PRUNER_ATTR, median)
    for value in (1.0, 3.0):
        trial = study.ask()
        trial.report(value, 0)
        study.tell(trial, value)
    low, high = study.ask(), study.ask()
    assert TrialPruning(storage, "s", low.number).report(0, 1.5) is True
    assert TrialPruning(storage, "s", high.number).report(0, 2.5) is False
    trials = study.get_trials()
    assert trials[2].intermediate_values == {0: 1.5}
    assert trials[3].intermediate_values == {0: 2.5}


def test_a_study_without_a_pruner_prunes_nothing(tmp_path) -> None:
    storage = f"sqlite:///{tmp_path / 'optuna.db'}"
    study = optuna.create_study(study_name="s", storage=storage)
    trial = study.ask()
    assert TrialPruning(storage, "s", trial.number).report(0, -1e9) is False


def test_the_done_line_names_pruned_trials_only_when_there_are_some(tmp_path) -> None:
    study = optuna.create_study()
    study.tell(study.ask(), 1.0)
    assert done_text(study.get_trials(), 3) == "1/3 trials COMPLETE"
    study.tell(study.ask(), state=TrialState.PRUNED)
    assert done_text(study.get_trials(), 3) == "2/3 trials COMPLETE or PRUNED (1 PRUNED)"


@pytest.mark.slow
def test_a_pruned_trial_runs_no_more_seeds_and_counts_towards_n_trials(
    tmp_path, tracking_uri
) -> None:
    """A threshold no return reaches prunes every trial after its first of two seeds: the
    sweep ends with n_trials PRUNED trials, one seed run each, each trial run tagged
    ``sweep.pruned`` and without an ``objective``; the same study under another pruner is
    refused in one line."""
    sweep = Sweep(tmp_path, tracking_uri)
    prune = ["hydra/sweeper/pruner=threshold", "hydra.sweeper.pruner.lower=1e9"]
    proc = sweep.run(*TINY, *prune, n_trials=3, seeds=2)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "3/3 trials COMPLETE or PRUNED (3 PRUNED)" in proc.stderr + proc.stdout
    study = sweep.study()
    trials = study.get_trials()
    assert [t.state for t in trials] == [TrialState.PRUNED] * 3
    assert all(list(t.intermediate_values) == [0] for t in trials)
    assert all(t.value == t.intermediate_values[0] for t in trials)
    runs = sweep.runs()
    assert len(by_role(runs, "seed")) == 3  # not 6: no trial ran its second seed
    trial_runs = by_role(runs, "trial")
    assert [r.data.tags.get("sweep.pruned") for r in trial_runs] == ["0"] * 3
    assert all("objective" not in r.data.metrics for r in trial_runs)
    assert all(r.info.status == "FINISHED" for r in trial_runs)
    (parent,) = by_role(runs, "parent")
    assert parent.data.metrics["trials/pruned"] == 3
    assert parent.data.metrics["trials/complete"] == 0
    again = sweep.run(*TINY, n_trials=3, seeds=2)
    assert again.returncode == 2
    assert again.stderr.strip().splitlines()[-1].startswith("error: hydra.sweeper.pruner: ")
