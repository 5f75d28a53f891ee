"""The sweeper's own sampler configs (``hydra/sweeper/sampler=...``, issue 36): each composes,
builds its Optuna sampler with a trial's seed and proposes inside the search space; a config in
hydra-optuna-sweeper's keys composes unchanged; a real sweep runs on a model-based sampler."""

from __future__ import annotations

import optuna
import pytest
from optuna.trial import TrialState

from hydra_plugins.adapt_sweeper import _space
from hydra_plugins.adapt_sweeper._loop import sampler_factory
from hydra_plugins.adapt_sweeper._sampler import TrialSeededSampler
from hydra_plugins.adapt_sweeper.config import SAMPLERS
from tests.test_sweep import TINY, Sweep, composed

CLASSES = {
    "tpe": optuna.samplers.TPESampler,
    "random": optuna.samplers.RandomSampler,
    "cmaes": optuna.samplers.CmaEsSampler,
    "gp": optuna.samplers.GPSampler,
    "qmc": optuna.samplers.QMCSampler,
    "nsgaii": optuna.samplers.NSGAIISampler,
}


def test_the_sampler_group_is_the_one_the_tests_know() -> None:
    assert set(SAMPLERS) == set(CLASSES)


@pytest.mark.parametrize("name", sorted(CLASSES))
def test_each_sampler_config_builds_its_sampler_and_proposes_in_the_space(name: str) -> None:
    cfg = composed("experiment=fig4_15", f"hydra/sweeper/sampler={name}")
    assert cfg.hydra.runtime.choices["hydra/sweeper/sampler"] == name
    build = sampler_factory(cfg.hydra.sweeper.sampler)
    assert type(build(7)) is CLASSES[name]
    space, _ = _space.parse([f"{k}={v}" for k, v in cfg.hydra.sweeper.params.items()])
    sampler = TrialSeededSampler(build, list(space), int(cfg.hydra.sweeper.sampler.seed))
    study = optuna.create_study(direction="maximize", sampler=sampler)
    for _ in range(4):
        trial = study.ask()
        values = {k: _space.suggest(trial, k, d) for k, d in space.items()}
        for key, dist in space.items():
            assert dist.low <= values[key] <= dist.high
        study.tell(trial, float(sum(values.values())))
    assert len({tuple(t.params.values()) for t in study.trials}) == 4  # no repeats


def test_a_config_in_hydra_optuna_sweepers_keys_composes_unchanged() -> None:
    """The keys hydra-optuna-sweeper 1.3 documents, as its users write them."""
    cfg = composed(
        "experiment=fig4_15",
        "hydra/sweeper/sampler=tpe",
        "hydra.sweeper.sampler.seed=123",
        "hydra.sweeper.sampler.consider_prior=true",
        "hydra.sweeper.sampler.prior_weight=1.0",
        "hydra.sweeper.sampler.consider_magic_clip=true",
        "hydra.sweeper.sampler.consider_endpoints=false",
        "hydra.sweeper.sampler.n_startup_trials=5",
        "hydra.sweeper.sampler.n_ei_candidates=24",
        "hydra.sweeper.sampler.multivariate=true",
        "hydra.sweeper.sampler.warn_independent_sampling=true",
        "hydra.sweeper.direction=maximize",
        "hydra.sweeper.study_name=mine",
        "hydra.sweeper.storage=sqlite:///x.db",
        "hydra.sweeper.n_trials=7",
        "hydra.sweeper.n_jobs=2",
    )
    sweeper = cfg.hydra.sweeper
    assert (sweeper.study_name, sweeper.n_trials, sweeper.n_jobs) == ("mine", 7, 2)
    sampler = sampler_factory(sweeper.sampler)(int(sweeper.sampler.seed))
    assert isinstance(sampler, optuna.samplers.TPESampler)


@pytest.mark.slow
def test_a_real_sweep_on_the_gaussian_process_sampler(tmp_path, tracking_uri) -> None:
    """4 trials, the last 2 proposed by Optuna's GP sampler (start-up of 2)."""
    sweep = Sweep(tmp_path, tracking_uri)
    done = sweep.run(
        *TINY,
        "hydra/sweeper/sampler=gp",
        "hydra.sweeper.sampler.n_startup_trials=2",
        n_trials=4,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    trials = sweep.study().get_trials(states=(TrialState.COMPLETE,))
    assert len(trials) == 4 and len({tuple(t.params.values()) for t in trials}) == 4
    parent = [r for r in sweep.runs() if r.data.tags.get("sweep.role") == "parent"]
    assert [r.data.tags["optuna.sampler"] for r in parent] == ["GPSampler"]
