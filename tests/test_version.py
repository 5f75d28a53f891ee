"""The results version (adapt/version.py) and what guards it: a change of a number inside a core
computation fails a golden run (pipelines/goldens.py) with the message that says which version to
bump and which stages that makes stale (CONTRIBUTING.md, "The results version")."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import pytest

from adapt import version
from adapt.run.tracking import flatten
from adapt.version import job_version
from pipelines.goldens import Golden, bit_differences, bump_message, replay, table_differences
from pipelines.index import components, load_index

GOLDENS = Path(__file__).parent / "goldens"
RFF = "adapt.core.features.rff.RandomFourierFeatures"
COUNTING = "adapt.core.algorithms.counting.Counting"
#: a change of a number far below what any table shows (10 significant digits)
RELATIVE = 1e-12


# --- job_version ---------------------------------------------------------------------------


def test_job_version_is_the_cores_unless_a_component_the_job_names_has_its_own() -> None:
    rff = {"features._target_": RFF, "algorithm._target_": "adapt.core.algorithms.adapt.ADAPT"}
    onehot = {"features._target_": "adapt.core.features.onehot.OneHotFeatures", "seed": "0"}
    assert job_version(rff) == job_version(onehot) == "1"  # the committed version
    versions = {"*": 1, RFF: 2}
    assert job_version(rff, versions) == f"1+{RFF}=2"
    assert job_version(onehot, versions) == "1"  # a component it does not name: unchanged
    assert job_version({"features._target_": RFF + "Sine"}, versions) == "1"  # names, not prefixes
    assert job_version({"note": f"like {RFF}"}, versions) == "1"
    both = {"*": 3, COUNTING: 2, RFF: 4}
    assert job_version({**rff, "x": COUNTING}, both) == f"3+{COUNTING}=2+{RFF}=4"  # sorted
    assert job_version(onehot, both) == "3"  # the core's version reaches every job


def test_every_golden_was_recorded_under_the_current_results_version() -> None:
    """A bump without re-recording the goldens (or a recording without the bump) shows here."""
    for path in sorted(GOLDENS.glob("*.yaml")):
        golden = Golden.load(path)
        assert golden.results_version == job_version(flatten(golden.config)), golden.name


def test_the_cli_tags_every_run_with_its_jobs_version(monkeypatch) -> None:
    from adapt.run.cli import describe
    from tests.helpers import compose_train

    cfg = compose_train("env=temperature", "features=rff", "experiment_name=tags")
    assert describe(cfg)[1]["results.version"] == "1"
    monkeypatch.setitem(version.RESULTS_VERSION, RFF, 2)
    assert describe(cfg)[1]["results.version"] == f"1+{RFF}=2"
    assert describe(compose_train("experiment_name=tags"))[1]["results.version"] == "1"


# --- a changed number fails its golden -----------------------------------------------------


def _scaled(function: Callable, calls: list[int], factor: float = 1 + RELATIVE) -> Callable:
    def changed(*args, **kwargs):
        calls.append(1)
        return function(*args, **kwargs) * factor

    return changed


def _adapt_consistent(monkeypatch, calls) -> None:  # ADAPT, one-hot: the tabular consistent J
    from adapt.core import objectives

    monkeypatch.setattr(objectives, "tabular_return", _scaled(objectives.tabular_return, calls))


def _adapt_printed(monkeypatch, calls) -> None:  # ADAPT, one-hot: the tabular printed J
    from adapt.core import objectives

    printed = objectives.tabular_printed_objective
    monkeypatch.setattr(objectives, "tabular_printed_objective", _scaled(printed, calls))


def _counting(monkeypatch, calls) -> None:  # Counting: the estimated rewards R̂ of its model
    from adapt.core.tabular import TabularModel

    original = TabularModel.from_counts.__func__

    def from_counts(cls, *args, **kwargs):
        calls.append(1)
        model = original(cls, *args, **kwargs)
        return dataclasses.replace(model, reward=model.reward * (1 + RELATIVE))

    monkeypatch.setattr(TabularModel, "from_counts", classmethod(from_counts))


def _rff_consistent(monkeypatch, calls) -> None:  # ADAPT, RFF: the dense consistent J
    from adapt.core import objectives

    dense = objectives.consistent_objective
    monkeypatch.setattr(objectives, "consistent_objective", _scaled(dense, calls))


def _rff_printed(monkeypatch, calls) -> None:  # ADAPT, RFF: the dense printed J
    from adapt.core import objectives

    monkeypatch.setattr(
        objectives, "printed_objective", _scaled(objectives.printed_objective, calls)
    )


def _reinforce(monkeypatch, calls) -> None:  # REINFORCE: the discounted returns G_t
    from adapt.core.algorithms import reinforce

    returns = reinforce.discounted_returns
    monkeypatch.setattr(reinforce, "discounted_returns", _scaled(returns, calls))


#: SB3 learns in float32 (resolution 2⁻²³ ≈ 1.2e-7) and its Monitor reports episode returns
#: rounded to 6 decimals: a relative 1e-12 of the rewards is below both, SB3 computes and reports
#: the very same numbers. Its kinds' rewards change by 1e-6, the least change SB3 reports.
SB3_RELATIVE = 1e-6


def _sb3_rewards(monkeypatch, calls) -> None:  # PPO, A2C: the rewards of the env SB3 learns on
    from adapt.core.algorithms import sb3

    monitor = sb3.Monitor

    def scale(reward: float) -> float:
        calls.append(1)
        return reward * (1 + SB3_RELATIVE)

    monkeypatch.setattr(
        sb3, "Monitor", lambda env: monitor(gym.wrappers.TransformReward(env, scale))
    )


CHANGES = {
    "adapt_consistent_deepsea_text": _adapt_consistent,
    "adapt_printed_deepsea_thesis_code": _adapt_printed,
    "counting_frozenlake": _counting,
    "rff_offline_consistent": _rff_consistent,
    "rff_online_printed": _rff_printed,
    "reinforce_frozenlake": _reinforce,
    "ppo_frozenlake": _sb3_rewards,
    "a2c_frozenlake": _sb3_rewards,
}


@pytest.mark.parametrize("name", CHANGES)
def test_a_changed_number_inside_a_core_computation_fails_its_golden(name, monkeypatch) -> None:
    golden = Golden.load(GOLDENS / f"{name}.yaml")
    calls: list[int] = []
    CHANGES[name](monkeypatch, calls)
    series = replay(golden.config, golden.checkpoints)
    assert calls, "the changed computation was not used by the run"
    bits = bit_differences(golden, series)
    problems = bits + table_differences(golden, series)
    assert bits, f"{name}: a changed number went unnoticed"
    message = bump_message(golden, problems)
    assert message.startswith(f"golden run {golden.name} ({golden.group}, ")
    assert bits[0] in message
    assert "bump RESULTS_VERSION in adapt/version.py" in message
    assert "python -m pipelines.goldens record tests/goldens/*.yaml" in message
    index = load_index()
    every = len(index["run"]) + len(index["sweep"])
    assert f"Bumping '*' makes all {every} experiment stages stale." in message
    used = sorted(components(flatten(golden.config)))
    algorithm = str(golden.config["algorithm"]["_target_"])
    assert algorithm in used
    lines = {line.split("'")[1]: line for line in message.splitlines() if line.startswith("Bump")}
    assert set(lines) == {"*", *used}
    stale = lines[algorithm].split(": ", 1)[1].split()
    assert f"run@{golden.group}" in stale  # the golden's own group, among the others using it
    for stage in stale:
        kind, key = stage.split("@")
        assert algorithm in index[kind][key]["components"], stage


# --- identity: keys added later at a value that reproduces the results ----------------------


def test_a_key_at_its_neutral_value_is_left_out_of_a_jobs_identity() -> None:
    from adapt.version import job_key

    params = {"env.id": "adapt/DeepSea-v0", "seed": "0"}
    neutral = {"env.deterministic": "True"}
    assert version.identity({**params, "env.deterministic": "True"}, neutral) == params
    assert version.identity({**params, "env.deterministic": "False"}, neutral) == {
        **params, "env.deterministic": "False"}
    assert version.identity(params, neutral) == params
    committed = [({}, k, v) for k, v in version.NEUTRAL_VALUES.items()] + [
        ({"component": c}, k, v)
        for c, values in version.COMPONENT_NEUTRAL_VALUES.items()
        for k, v in values.items()
    ]
    assert committed
    for named, key, value in committed:  # the committed entries
        base = {**params, **named}
        assert job_key({**base, key: value}) == job_key(base)
        assert job_key({**base, key: value + "x"}) != job_key(base)


def test_a_components_key_at_its_neutral_value_is_left_out_of_that_components_jobs_only() -> None:
    """ADAPT's ``algorithm.natural_step`` (issue 33) is left out at ``None`` of ADAPT's jobs,
    which never had it, and kept in Counting's, whose results were identified with it."""
    from adapt.version import job_key

    adapt = {"algorithm._target_": "adapt.core.algorithms.adapt.ADAPT", "seed": "0"}
    counting = {"algorithm._target_": "adapt.core.algorithms.counting.Counting", "seed": "0"}
    scoped = {"adapt.core.algorithms.adapt.ADAPT": {"algorithm.natural_step": "None"}}
    assert version.identity({**adapt, "algorithm.natural_step": "None"}, {}, scoped) == adapt
    assert version.identity({**adapt, "algorithm.natural_step": "10"}, {}, scoped) == {
        **adapt, "algorithm.natural_step": "10"}
    assert version.identity({**counting, "algorithm.natural_step": "None"}, {}, scoped) == {
        **counting, "algorithm.natural_step": "None"}
    for component, values in version.COMPONENT_NEUTRAL_VALUES.items():  # the committed entries
        params = {"algorithm._target_": component, "seed": "0"}
        for key, value in values.items():
            assert job_key({**params, key: value}) == job_key(params)
            assert job_key({**params, key: value + "x"}) != job_key(params)
            if component not in counting.values():
                assert job_key({**counting, key: value}) != job_key(counting)
