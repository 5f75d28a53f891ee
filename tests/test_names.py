"""One source of names: run names, study names, labels and titles all come from the configs'
``names:`` nodes, the same through the CLI, ``hydra.compose`` and Python."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from mlflow.tracking import MlflowClient
from omegaconf import OmegaConf

from adapt.run import cli as train
from adapt.run import names
from adapt.run.config import CONF_DIR
from adapt.sweeps.studies import study_name_for
from pipelines import export, plot
from tests.helpers import compose_train

SB3 = ["env=frozenlake", "total_timesteps=64", "eval.every=32", "+algorithm.n_steps=32"]


@pytest.mark.parametrize(
    ("overrides", "run_name"),
    [
        (["algorithm=adapt"], "adapt-consistent/deepsea-n10/seed0"),
        (["algorithm=adapt", "algorithm.objective=printed"], "adapt-printed/deepsea-n10/seed0"),
        (
            ["algorithm=counting", "protocol=thesis_code", "n=9"],
            "counting/deepsea-n9/thesis_code/seed0",
        ),
        (
            ["algorithm=counting", "algorithm.perfect_model=true"],
            "counting-truemodel/deepsea-n10/seed0",
        ),
        (
            ["algorithm=adapt", "algorithm.offline=true", "seed=3"],
            "adapt-consistent-offline/deepsea-n10/seed3",
        ),
        (["algorithm=ppo", "env=taxi"], "ppo/taxi/seed0"),
        (["algorithm=a2c", "env=taxi"], "a2c/taxi/seed0"),
        (
            ["algorithm=reinforce", "env=gym", "env.id=CliffWalking-v1"],
            "reinforce/CliffWalking-v1/seed0",
        ),
    ],
)
def test_compose_api_names_runs_from_the_config(overrides: list[str], run_name: str) -> None:
    name, tags = train.describe(compose_train(*overrides))  # no Hydra job: no choices
    assert name == run_name
    assert tags["label"] == run_name.split("/")[0].removesuffix("-offline")
    assert tags["features"] == "onehot" and tags["optimizer"] == "adam"


def test_ppo_and_a2c_stay_distinct_from_the_compose_api_to_the_tables() -> None:
    records = []
    for algorithm in ("ppo", "a2c"):
        cfg = compose_train(f"algorithm={algorithm}", *SB3)
        _, tags = train.describe(cfg)
        params = {k: str(v) for k, v in _flat(cfg).items()}
        records.append({"run_id": algorithm, "status": "FINISHED", "params": params, "tags": tags})
    history = {"eval/exact_return": [(0, 0.0), (64, 0.5)], "eval/optimal_return": [(0, 1.0)]}
    curves = export.curves_table("g", records, {"ppo": history, "a2c": history})
    assert sorted(curves["label"].unique()) == ["a2c", "ppo"]
    assert not [c for c in curves.columns if c.startswith("names.")]  # the label says them
    assert [plot.format_value("label", v) for v in ("ppo", "a2c")] == ["PPO", "A2C"]


def _flat(cfg) -> dict:
    from adapt.run.tracking import flatten

    return flatten(OmegaConf.to_container(cfg, resolve=True))


def test_python_config_from_a_logged_config_yaml_names_the_same(tmp_path) -> None:
    """A run re-made in Python from its logged, resolved ``config.yaml`` keeps its name."""
    cfg = compose_train("algorithm=a2c", "env=riverswim", "seed=2")
    path = tmp_path / "config.yaml"
    path.write_text(OmegaConf.to_yaml(cfg, resolve=True))
    assert train.describe(OmegaConf.load(path))[0] == "a2c/riverswim-n6/seed2"


def test_cli_runs_of_ppo_and_a2c_get_distinct_names(tracking_uri: str, tmp_path) -> None:
    env = {**os.environ, "MLFLOW_TRACKING_URI": tracking_uri}
    procs = [
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                "adapt.train",
                f"algorithm={a}",
                *SB3,
                "progress=false",
                "experiment_name=names-cli",
            ],
            cwd=tmp_path,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for a in ("ppo", "a2c")
    ]
    for proc in procs:
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err
    client = MlflowClient(tracking_uri)
    found = client.search_runs([client.get_experiment_by_name("names-cli").experiment_id])
    assert sorted(r.info.run_name for r in found) == [
        "a2c/frozenlake-n4/seed0",
        "ppo/frozenlake-n4/seed0",
    ]
    assert sorted(r.data.tags["label"] for r in found) == ["a2c", "ppo"]


def test_study_names_come_from_the_same_names() -> None:
    cfg = compose_train("experiment=fig4_15")
    assert study_name_for(cfg) == "fig4_15/adapt-consistent/deepsea-n5"
    printed = compose_train("experiment=fig4_15", "algorithm.objective=printed")
    assert study_name_for(printed) == "fig4_15/adapt-printed/deepsea-n5"


def test_export_names_legacy_runs_by_their_algorithm_tag_not_their_class() -> None:
    params = {"algorithm._target_": "adapt.core.algorithms.sb3.StableBaselinesAgent"}
    assert export.algorithm_label(params, {"algorithm": "a2c"}) == "a2c"
    params = {"algorithm.objective": "printed"}
    assert export.algorithm_label(params, {"algorithm": "adapt"}) == "adapt-printed"
    assert export.algorithm_label({}, {"algorithm": "adapt", "label": "ppo"}) == "ppo"


def test_titles_come_from_the_group_files() -> None:
    labels = names.labels()
    assert set(labels) == set(plot.LABEL_COLOURS)  # every label has a colour, and no other
    assert labels["adapt-printed"].legend == "ADAPT (printed J)"
    assert labels["adapt-printed"].short == "ADAPT-printed"
    assert labels["counting-truemodel"].legend == "Counting (true model)"
    titles = names.env_titles()
    assert titles["FrozenLake-v1"] == "Frozen Lake"
    assert titles["adapt/DeepSeaThesisCode-v0"] == "Deep Sea (thesis code)"
    assert names.protocol_titles() == {"text": "text", "thesis_code": "thesis code"}
    assert names.run_names(compose_train("n=5")).env_text == "Deep Sea N=5"
    assert names.run_names(compose_train("env=frozenlake")).env_text == "Frozen Lake n=4"


def test_adapt_with_natural_steps_is_named_like_countings() -> None:
    """``algorithm.natural_step`` adds ``-natural`` to ADAPT's label as to Counting's; the printed
    J takes no natural steps (``ADAPT.natural_objectives``), so it has no such label."""
    cfg = compose_train("experiment=bsuite_deep_sea_counting_bonus", "algorithm=adapt",
                        "n=20", "algorithm.natural_step=10")
    assert names.run_names(cfg).run_name == "adapt-consistent-bonus-natural/deepsea-n20/seed0"
    assert names.run_names(cfg).label.legend == "ADAPT (consistent J, bonus, natural steps)"
    natural = {key for key in names.labels() if key.startswith("adapt-") and "natural" in key}
    assert natural == {"adapt-consistent-natural", "adapt-consistent-bonus-natural",
                       "adapt-consistent-posterior-natural"}
    plain = names.run_names(compose_train("experiment=bsuite_deep_sea_counting_bonus",
                                                 "algorithm=adapt"))
    assert plain.label.key == "adapt-consistent-bonus"


def test_a_config_without_names_is_named_by_its_classes() -> None:
    """A user's group files need not declare ``names``: the algorithm is named by its class, the
    env by its id (``module:EnvId`` → ``EnvId``) or its constructor; with neither, a KeyError."""
    cfg = compose_train("env=gym", "env.id=gymnasium.envs.toy_text:Taxi-v4")
    OmegaConf.set_struct(cfg, False)
    for key in ("algorithm", "algorithm_title", "env", "env_title", "objective"):
        del cfg.names[key]
    cfg.algorithm._target_ = "mypkg.agents.MyAgent"
    got = names.run_names(cfg)
    assert (got.label.key, got.label.title, got.env, got.env_title) == (
        "myagent",
        "MyAgent",
        "Taxi-v4",
        "Taxi-v4",
    )
    assert got.run_name == "myagent/Taxi-v4/seed0"
    del cfg.env["id"]
    cfg.env._target_ = "mypkg.envs.make_env"
    assert names.run_names(cfg).env == "make_env"
    del cfg.algorithm["_target_"]
    with pytest.raises(KeyError, match="names.algorithm"):
        names.run_names(cfg)


@pytest.mark.parametrize("env", sorted(p.stem for p in (CONF_DIR / "env").glob("*.yaml")))
def test_an_env_config_declares_whether_n_sizes_it(env: str) -> None:
    """``env_sized`` (read by the n rule of adapt.run.config) is true exactly when n sizes the
    env."""
    extra = ["env.id=Taxi-v4"] if env == "gym" else []
    cfg = compose_train(f"env={env}", *extra)
    if not cfg.env_sized:
        assert cfg.n is None
        return
    small, large = (compose_train(f"env={env}", f"n={n}", *extra) for n in (3, 5))
    resolved = [OmegaConf.to_container(c.env, resolve=True) for c in (small, large)]
    assert resolved[0] != resolved[1]


def test_titles_can_be_read_inside_a_compose_context() -> None:
    """Figures are drawn inside ``initialize_config_dir`` blocks (pipelines.contour)."""
    from hydra import initialize_config_dir

    names._compose.cache_clear()
    names.protocol_titles.cache_clear()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        assert names.protocol_titles()["thesis_code"] == "thesis code"


def test_trial_run_names_are_short() -> None:
    """A sweep trial's run name fits the MLflow UI's name column: the trial number and each
    swept key by its initial (its whole last part where two share one)."""
    swept = {"algorithm.batch_size": 512, "algorithm.epochs": 4}
    assert names.trial_run_name(21, swept) == "t21 b512 e4"
    assert names.trial_run_name(3, {"optimizer.lr": 0.0015, "seed": 2}) == "t3 l0.0015 s2"
    same = {"algorithm.epochs": 4, "algorithm.entropy": 0.5}
    assert names.trial_run_name(0, same) == "t0 epochs4 entropy0.5"
    assert names.trial_run_name(7, {}) == "t7"


def test_the_default_experiment_is_one_per_env() -> None:
    """Plain runs of two envs land in two experiments (charts compare like with like); a preset
    keeps the experiment it names."""
    assert compose_train("env=deepsea", "n=10").experiment_name == "adapt/deepsea"
    assert compose_train("env=riverswim").experiment_name == "adapt/riverswim"
    assert compose_train("experiment=fig4_15").experiment_name == "fig4_15"
    assert compose_train("env=riverswim", "experiment_name=mine").experiment_name == "mine"
