"""Faulty configs end in one line before any compute (issue 35): a preset's unknown keys, a seed
out of numpy's and torch's range, a malformed ``params.yaml``."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from adapt.run.config import (
    CONF_DIR,
    MAX_SEED,
    ConfigError,
    check_command,
    check_file_keys,
    compose_overrides,
    composition_files,
    validate,
)
from tests.helpers import ROOT

#: a user's presets on ``hydra.searchpath``: each with one key that nothing takes
PRESETS = {
    "bogus_root": """
        # @package _global_
        defaults:
          - override /algorithm: adapt
        bogus_key: 1
        total_timesteps: 50
    """,
    "bogus_nested": """
        # @package _global_
        defaults:
          - override /algorithm: adapt
        algorithm:
          epochz: 3
    """,
    # a sweep preset over the packaged Optuna sweeper: refused before its study or any trial
    "bogus_sweep": """
        # @package _global_
        defaults:
          - _deepsea_contour
          - override /algorithm: adapt
        n: 3
        sweep:
          seeds: 1
          seedz: 2
        hydra:
          sweeper:
            n_trials: 2
    """,
    # a root key of the user's own that an interpolation reads: a Hydra variable, accepted
    "own_variable": """
        # @package _global_
        my_lr: 0.05
        optimizer:
          lr: ${my_lr}
    """,
    "not_global": """
        bogus_key: 1
    """,
}


@pytest.fixture
def search(tmp_path: Path) -> str:
    """The ``hydra.searchpath`` override of a folder holding :data:`PRESETS`."""
    folder = tmp_path / "conf" / "experiment"
    folder.mkdir(parents=True)
    for name, text in PRESETS.items():
        (folder / f"{name}.yaml").write_text(textwrap.dedent(text).lstrip())
    return f"hydra.searchpath=[file://{tmp_path / 'conf'}]"


def refused(argv: list[str], home: Path) -> tuple[int, list[str]]:
    """``python -m adapt.train <argv>`` with its own ``$ADAPT_HOME`` (and so its own default MLflow
    store and Optuna storage): its exit code and stderr lines; nothing may be tracked."""
    env = {k: v for k, v in os.environ.items() if k not in ("MLFLOW_TRACKING_URI",)}
    env |= {"ADAPT_HOME": str(home), "ADAPT_SWEEP_STORAGE": f"sqlite:///{home / 'optuna.db'}"}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    home.mkdir(parents=True, exist_ok=True)
    done = subprocess.run(
        [sys.executable, "-m", "adapt.train", *argv],
        cwd=home,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert sorted(p.name for p in home.iterdir()) == [], (done.stdout, done.stderr)  # no store
    return done.returncode, [line for line in done.stderr.splitlines() if line.strip()]


def test_an_unknown_root_key_of_a_preset_is_refused_naming_its_file(search, tmp_path) -> None:
    preset = tmp_path / "conf" / "experiment" / "bogus_root.yaml"
    code, lines = refused([search, "experiment=bogus_root", "n=3"], tmp_path / "home")
    assert code == 2
    assert lines == [
        f"error: {preset}: bogus_key: no such key (root keys: seed, n, env_sized, names, "
        "total_timesteps, experiment_name, threads, progress, eval, env, algorithm, features, "
        "optimizer, protocol, hydra, sweep, pipeline)"
    ]


def test_an_unknown_nested_key_of_a_preset_names_the_nearest_and_its_file(search, tmp_path) -> None:
    preset = tmp_path / "conf" / "experiment" / "bogus_nested.yaml"
    code, lines = refused([search, "experiment=bogus_nested", "n=3"], tmp_path / "home")
    assert code == 2 and len(lines) == 1, lines
    assert lines[0].startswith(
        f"error: {preset}: algorithm.epochz: no such key; did you mean algorithm.epochs? "
        "(algorithm's keys: exploration, batch_size, epochs, gamma,"
    )


def test_a_sweep_of_a_bad_preset_starts_no_study_and_no_trial(search, tmp_path) -> None:
    preset = tmp_path / "conf" / "experiment" / "bogus_sweep.yaml"
    code, lines = refused(["--multirun", search, "experiment=bogus_sweep"], tmp_path / "home")
    assert code == 2
    assert lines == [
        f"error: {preset}: sweep.seedz: no such key; did you mean sweep.seeds? "
        "(sweep's keys: seeds, panels)"
    ]


def test_a_seed_beyond_what_numpy_seeds_is_refused_with_the_range(tmp_path) -> None:
    code, lines = refused(["seed=1180591620717411303424", "n=3"], tmp_path / "home")  # 2**70
    assert code == 2
    assert lines == [
        "error: seed=1180591620717411303424: must be an integer in [0, 4294967295] "
        "(np.random.seed takes seeds below 2**32)"
    ]


def test_the_seed_bounds_are_what_the_run_seeds_with() -> None:
    import numpy as np
    import torch

    assert MAX_SEED == 2**32 - 1
    np.random.seed(MAX_SEED)  # the build seeds numpy's global generator and torch's: both take it
    torch.manual_seed(MAX_SEED)
    with pytest.raises(ValueError):
        np.random.seed(MAX_SEED + 1)
    assert check_command([f"seed={MAX_SEED}", "n=3"]).seed == MAX_SEED
    for bad in (MAX_SEED + 1, -1):
        with pytest.raises(ConfigError) as error:
            check_command([f"seed={bad}", "n=3"])
        assert str(error.value).startswith(f"seed={bad}: must be an integer in [0, {MAX_SEED}]")
    # a sweep's trial runs seed .. seed + sweep.seeds - 1: its last seed too
    cfg = compose_overrides(["experiment=fig4_15", f"seed={MAX_SEED - 2}"])
    validate(cfg)  # sweep.seeds=3: the last is MAX_SEED
    cfg.seed = MAX_SEED - 1
    with pytest.raises(ConfigError) as error:
        validate(cfg)
    assert str(error.value) == (
        "seed=4294967294: with sweep.seeds=3 a trial runs seeds up to 4294967296; must be at most "
        "4294967293 (np.random.seed takes seeds below 2**32)"
    )
    # a multirun's seed is checked before its sweeper starts, the sweep's last seed too
    with pytest.raises(ConfigError, match=r"^seed=4294967294: with sweep.seeds=3 a trial runs"):
        check_command(["--multirun", "experiment=fig4_15", f"seed={MAX_SEED - 1}"])
    with pytest.raises(ConfigError, match=r"^seed=4294967296: must be an integer in \[0, "):
        check_command(["--multirun", "algorithm=adapt,counting", f"seed={MAX_SEED + 1},0"])


def test_a_packaged_preset_is_named_by_its_place_in_adapt_conf() -> None:
    overrides = ["experiment=fig4_15"]
    cfg, files = compose_overrides(overrides), composition_files(overrides)
    names = [f.name for f in files]
    assert names[0] == "train" and names[-3:] == [
        "experiment/_sweep",
        "experiment/_deepsea_contour",
        "experiment/fig4_15",
    ]
    check_file_keys(cfg, files)  # as it is: accepted
    bad = [
        dataclasses.replace(f, keys=(*f.keys, "bogus_key", "eval.everyy")) if f.is_preset else f
        for f in files
    ]
    with pytest.raises(ConfigError, match=r"^adapt/conf/experiment/_sweep\.yaml: bogus_key: no "):
        check_file_keys(cfg, bad)


def test_a_variable_of_the_users_own_is_accepted_and_a_preset_must_be_global(search) -> None:
    cfg = check_command([search, "experiment=own_variable", "n=3"])
    assert cfg.optimizer.lr == 0.05
    with pytest.raises(ConfigError, match=r"not_global\.yaml: a preset's keys are the run's root"):
        check_command([search, "experiment=not_global"])


@pytest.mark.slow
def test_no_packaged_preset_is_refused() -> None:
    """Every preset as the pipeline runs it (``--multirun``) passes the key check."""
    presets = sorted(p.stem for p in (CONF_DIR / "experiment").glob("*.yaml"))
    for preset in [p for p in presets if not p.startswith("_")]:
        assert check_command(["--multirun", f"experiment={preset}"]) is None


def test_a_malformed_params_yaml_is_one_line(tmp_path, monkeypatch, capsys) -> None:
    from pipelines import run, spec

    broken = tmp_path / "params.yaml"
    broken.write_text("profile: full\nsmoke:\n  seeds: [0, 1\n  bar: x\n")
    monkeypatch.setattr(spec, "PARAMS_FILE", broken)
    assert run.main(["fig4_01", "--dry-run"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.splitlines() == [
        "error: params.yaml: while parsing a flow sequence (line 3, column 10): expected ',' or "
        "']', but got ':' (line 4, column 6) — fix params.yaml (`git diff params.yaml` shows "
        "what changed; it holds profile: smoke | full)"
    ]
    broken.write_text("profile: huge\n")
    assert run.main(["fig4_01", "--dry-run"]) == 2
    assert capsys.readouterr().err.startswith("error: params.yaml: profile=huge: must be one of")
