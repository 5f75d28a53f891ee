"""Golden runs (pipelines/goldens.py): committed runs re-run for their first checkpoints must give
the recorded floats bit for bit and the committed tables' rows. A failure is a change of
behaviour: CONTRIBUTING.md, "The results version"."""

from __future__ import annotations

from pathlib import Path

import pytest

from pipelines.goldens import Golden, bit_differences, bump_message, replay, table_differences

GOLDENS = sorted((Path(__file__).parent / "goldens").glob("*.yaml"))


@pytest.mark.parametrize("path", GOLDENS, ids=[p.stem for p in GOLDENS])
def test_a_golden_run_gives_its_committed_numbers(path: Path) -> None:
    golden = Golden.load(path)
    series = replay(golden.config, golden.checkpoints)
    problems = bit_differences(golden, series) + table_differences(golden, series)
    assert not problems, bump_message(golden, problems)


def _neutral_cases() -> list[tuple[str, str, str]]:
    """(golden, key, neutral value): each neutral key of adapt/version.py with the goldens whose
    config has the key's parent (and names its component) but not the key: recorded before it."""
    from adapt.run.tracking import flatten
    from adapt.version import COMPONENT_NEUTRAL_VALUES, NEUTRAL_VALUES

    entries = [(None, k, v) for k, v in NEUTRAL_VALUES.items()] + [
        (c, k, v) for c, values in COMPONENT_NEUTRAL_VALUES.items() for k, v in values.items()
    ]
    cases = []
    for component, key, value in entries:
        parent = key.rsplit(".", 1)[0]
        for path in GOLDENS:
            flat = flatten(Golden.load(path).config)
            has_parent = any(k.startswith(parent + ".") for k in flat)
            names = component is None or component in flat.values()
            if has_parent and names and key not in flat:
                cases.append((path.stem, key, value))
    return cases


NEUTRAL_CASES = _neutral_cases()


def test_every_neutral_key_has_a_golden_recorded_without_it() -> None:
    from adapt.version import COMPONENT_NEUTRAL_VALUES, NEUTRAL_VALUES

    keys = set(NEUTRAL_VALUES) | {k for v in COMPONENT_NEUTRAL_VALUES.values() for k in v}
    assert {key for _, key, _ in NEUTRAL_CASES} == keys


@pytest.mark.parametrize(
    ("name", "key", "value"), NEUTRAL_CASES, ids=[f"{n}-{k}" for n, k, _ in NEUTRAL_CASES]
)
def test_a_key_added_at_its_neutral_value_keeps_a_goldens_numbers(
    name: str, key: str, value: str
) -> None:
    """adapt/version.py's NEUTRAL_VALUES promise: a golden recorded before the key existed,
    re-run with the key set to its neutral value, gives its committed numbers bit for bit."""
    golden = Golden.load(Path(__file__).parent / "goldens" / f"{name}.yaml")
    config = dict(golden.config)
    *parents, leaf = key.split(".")
    node = config
    for part in parents:
        node[part] = dict(node[part])
        node = node[part]
    node[leaf] = {"True": True, "False": False, "None": None}.get(value, value)
    series = replay(config, golden.checkpoints)
    problems = bit_differences(golden, series) + table_differences(golden, series)
    assert not problems, bump_message(golden, problems)
