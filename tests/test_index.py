"""results/index.yaml (pipelines/index.py): what dvc.yaml reads, derived from the presets."""

from __future__ import annotations

import copy
import subprocess
import sys
from pathlib import Path

import pytest

from adapt import version
from pipelines import index, spec

ROOT = Path(__file__).resolve().parents[1]
RFF = "adapt.core.features.rff.RandomFourierFeatures"
ADAPT = "adapt.core.algorithms.adapt.ADAPT"
COUNTING = "adapt.core.algorithms.counting.Counting"
PPO = "stable_baselines3.PPO"


@pytest.mark.slow
def test_the_committed_index_is_what_the_presets_say() -> None:
    """``python -m pipelines.index --check`` on the checkout (~2.5 min: every group's jobs)."""
    done = subprocess.run(
        [sys.executable, "-m", "pipelines.index", "--check"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert done.returncode == 0, done.stderr[-3000:]


# --- contour panels ------------------------------------------------------------------------


def test_contour_panels_derive_exactly_the_committed_pairs() -> None:
    committed = index.load_index()["contours"]
    files = spec.load_group_files()
    panels = index.contour_panels(files)
    assert panels == {figure: entry["panels"] for figure, entry in committed.items()}
    assert panels["fig4_14"] == panels["fig4_15"] == ["fig4_14", "fig4_15"]
    for figure, pair in panels.items():
        assert figure in pair and files[figure].contour is not None
        assert {(files[p].env_id, files[p].n) for p in pair} == {
            (files[figure].env_id, files[figure].n)
        }
        if len(pair) == 2:  # Counting first, then ADAPT
            assert [files[p].algorithm for p in pair] == ["counting", "adapt"], figure
    assert all(files[g].contour is None for g in files if g not in panels)


def _contour_file(name: str, algorithm: str, n: int) -> spec.GroupFile:
    return spec.GroupFile(name, {"contour": {"title": name}}, "adapt/DeepSea-v0", n, algorithm)


def test_a_new_contour_preset_finds_its_partner_of_the_same_env_and_n() -> None:
    alone = {"b": _contour_file("b", "adapt", 13), "x": _contour_file("x", "adapt", 14)}
    assert index.contour_panels(alone) == {"b": ["b"], "x": ["x"]}
    paired = {**alone, "a": _contour_file("a", "counting", 13)}
    assert index.contour_panels(paired) == {"a": ["a", "b"], "b": ["a", "b"], "x": ["x"]}
    run_group = spec.GroupFile(
        "r", {"sweeps": ["algorithm=adapt"]}, "adapt/DeepSea-v0", 13, "adapt"
    )
    assert index.contour_panels({**paired, "r": run_group}) == index.contour_panels(paired)


# --- stale stages --------------------------------------------------------------------------


def test_stale_stages_lists_only_the_stages_whose_entries_changed() -> None:
    old = index.load_index()
    assert index.stale_stages(old, copy.deepcopy(old)) == []
    new = copy.deepcopy(old)
    new["run"]["fig4_03"]["version"] = "2"
    new["run"]["fig4_37"]["jobs"] = "0" * 16
    new["sweep"]["fig4_14"]["version"] = "2"  # the pair's studies: fig4_15's entry is the same
    new["specs"]["fig4_10"]["title"] = "another title"  # redrawn, but runs nothing
    new["run_groups"] = [*new["run_groups"], "new_group"]
    new["run"]["new_group"] = {"jobs": "1" * 16, "count": 2, "version": "1", "components": []}
    assert index.stale_stages(old, new) == [
        "run@fig4_03",
        "run@fig4_37",
        "run@new_group",
        "sweep@fig4_14",
        "sweep@fig4_15",
    ]
    assert index.stale_stages({}, old) == [
        *(f"run@{g}" for g in old["run_groups"]),
        *(f"sweep@{f}" for f in old["sweep"]),
    ]


# --- a component's version bump ------------------------------------------------------------

#: cheap groups of every kind: ADAPT, Counting and PPO runs; a contour of ADAPT with RFF features
SOME_GROUPS = ("bsuite_deep_sea_adapt", "bsuite_deep_sea_counting", "bsuite_deep_sea_ppo_1000")
SOME_CONTOUR = "fig4_39"


@pytest.fixture(scope="module")
def some_files() -> dict[str, spec.GroupFile]:
    return spec.load_group_files([*SOME_GROUPS, SOME_CONTOUR])


@pytest.fixture
def small_index(some_files, monkeypatch):
    """``build_index`` over :data:`SOME_GROUPS` and :data:`SOME_CONTOUR` only, its Hydra
    composition done once (the results versions are read anew at every build)."""
    specs: dict[str, spec.GroupSpec] = {}

    def load(group: str, profile: str, file: spec.GroupFile) -> spec.GroupSpec:
        if group not in specs:  # its jobs are expanded once
            specs[group] = spec.GroupSpec(
                group, profile, file.sweeps, file.profile_overrides(profile)
            )
        return specs[group]

    monkeypatch.setattr(index, "load_group_files", lambda names=None: some_files)
    monkeypatch.setattr(index.GroupSpec, "load", load)
    monkeypatch.setattr(index, "compose_sweep", _cached(index.compose_sweep))
    monkeypatch.setattr(index, "_panels", _cached(index._panels))
    return lambda: index.build_index("smoke")


def _cached(function):
    cache: dict = {}

    def cached(overrides):
        key = tuple(overrides)
        if key not in cache:
            cache[key] = function(overrides)
        return cache[key]

    return cached


def test_a_component_bump_changes_only_the_entries_of_the_groups_using_it(
    small_index, monkeypatch
) -> None:
    before = small_index()
    assert set(before["run"]) == set(SOME_GROUPS) and set(before["sweep"]) == {SOME_CONTOUR}
    assert small_index() == before
    expected = {
        RFF: [f"sweep@{SOME_CONTOUR}"],
        COUNTING: ["run@bsuite_deep_sea_counting"],
        PPO: ["run@bsuite_deep_sea_ppo_1000"],
        ADAPT: ["run@bsuite_deep_sea_adapt", f"sweep@{SOME_CONTOUR}"],
    }
    for component, stages in expected.items():
        assert index.stages_using(before, component) == stages, component
        with monkeypatch.context() as bumped:
            bumped.setitem(version.RESULTS_VERSION, component, 2)
            after = small_index()
        assert index.stale_stages(before, after) == stages, component
        for stage in stages:
            kind, key = stage.split("@")
            assert f"{component}=2" in after[kind][key]["version"].split("+")[1:]
            moved = {k for k in before[kind][key] if after[kind][key][k] != before[kind][key][k]}
            # the jobs stay (a study's identity holds its version: its hash moves with it)
            assert moved == ({"version"} if kind == "run" else {"version", "studies"}), stage
    with monkeypatch.context() as bumped:
        bumped.setitem(version.RESULTS_VERSION, "*", 2)
        everything = small_index()
    assert index.stale_stages(before, everything) == [
        *(f"run@{g}" for g in sorted(SOME_GROUPS)),
        f"sweep@{SOME_CONTOUR}",
    ]
    entries = [*everything["run"].values(), *everything["sweep"].values()]
    assert {e["version"].split("+")[0] for e in entries} == {"2"}  # the core's; components follow


@pytest.mark.parametrize(
    ("pruner", "prunes"),
    [
        ("hydra.sweeper.pruner._target_=tests.test_pruning.QuietPruner", False),  # a NopPruner
        ("hydra/sweeper/pruner=median", True),
    ],
)
def test_a_study_identity_holds_its_pruner_only_when_it_prunes(
    some_files, monkeypatch, pruner: str, prunes: bool
) -> None:
    """The index hashes a study's pruner as the sweep records it in the study
    (``adapt.sweeps.pruning.recorded_pruner``): one that prunes nothing keeps the identity the
    study had before pruners, one that prunes moves it."""
    panels = index.contour_panels(some_files)[SOME_CONTOUR]
    before = index._study_entries(SOME_CONTOUR, panels, some_files, "smoke")
    compose = index.compose_sweep
    monkeypatch.setattr(index, "compose_sweep", lambda overrides: compose([*overrides, pruner]))
    after = index._study_entries(SOME_CONTOUR, panels, some_files, "smoke")
    assert (after["studies"] != before["studies"]) is prunes
    assert {k: v for k, v in after.items() if k != "studies"} == {
        k: v for k, v in before.items() if k != "studies"}
