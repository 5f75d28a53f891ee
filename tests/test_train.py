"""The single-run path: bad input, tracking, determinism, failures and interrupts."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from mlflow.tracking import MlflowClient

from adapt.core.algorithms.base import NumericalError
from adapt.core.algorithms.fits import TabularRidgeFit
from adapt.run import cli as train
from adapt.run.config import ConfigError, check_command
from tests.helpers import compose_train

BAD_INPUTS = [
    (["n=0"], "n=0: must be an integer >= 1"),
    (["n=-3"], "n=-3: must be an integer >= 1"),
    (["algorithm.gamma=1.5"], "algorithm.gamma=1.5: must be a number in [0, 1)"),
    (["algorithm.batch_size=0"], "algorithm.batch_size=0: must be an integer >= 1"),
    (["algorithm.epochs=-1"], "algorithm.epochs=-1: must be an integer >= 1"),
    (["optimizer.lr=0"], "optimizer.lr=0: must be a number in (0, inf)"),
    (
        ["env=temperature", "features=rff", "features.num_features=0"],
        "features.num_features=0: must be an integer >= 1",
    ),
    (
        ["env=temperature", "features=rff", "features.kernel=foo"],
        "features.kernel=foo: must be one of gaussian, laplace, cauchy",
    ),
    (
        ["env=temperature", "features=rff", "features.num_features=31"],
        "features.num_features=31: must be even with features.sine=true",
    ),
    (["seed=abc"], "seed=abc: must be an integer in [0, 4294967295]"),
    (["env=temperature"], "features=onehot: needs a Discrete observation space"),
    (["env=taxi", "n=5"], "n=5: env Taxi-v4 has no size parameter"),
    (["env=gym"], "env.id=???: must be set to a registered gymnasium env id"),
    (["env=gym", "env.id=Nope-v0"], "env.id=Nope-v0: must be a registered gymnasium env id"),
    (
        ["algorithm.objective=other"],
        "algorithm.objective=other: must be one of consistent, printed",
    ),
]


def runs(tracking_uri: str, experiment: str) -> list:
    client = MlflowClient(tracking_uri)
    found = client.get_experiment_by_name(experiment)
    return [] if found is None else client.search_runs([found.experiment_id])


@pytest.mark.parametrize(("overrides", "message"), BAD_INPUTS)
def test_bad_input_is_refused_before_any_run(overrides, message, tracking_uri) -> None:
    cfg = compose_train(*overrides, "experiment_name=bad-input")
    with pytest.raises(ConfigError) as error:
        train.run(cfg)
    assert str(error.value).startswith(message)
    assert "\n" not in str(error.value)
    assert runs(tracking_uri, "bad-input") == []


def test_cli_reports_bad_input_in_one_line(tracking_uri, tmp_path) -> None:
    cases = {
        "env=nosuchenv": "error: env=nosuchenv: unknown env; choose one of cliffwalking, deepsea",
        "seed=abc": "error: seed=abc: must be an integer in [0, 4294967295]",
        "n=0": "error: n=0: must be an integer >= 1",
    }
    refused_in_one_line(cases, tracking_uri, tmp_path, "bad-cli")
    assert runs(tracking_uri, "bad-cli") == []


def refused_in_one_line(
    cases: dict[str, str], tracking_uri: str, folder: Path, experiment: str
) -> dict[str, str]:
    """Run ``python -m adapt.train <arg>`` for each case at once; each must exit 2 with one
    stderr line starting with the case's text. The stderr of each."""
    env = {**os.environ, "MLFLOW_TRACKING_URI": tracking_uri}
    procs = {
        arg: subprocess.Popen(
            [sys.executable, "-m", "adapt.train", arg, f"experiment_name={experiment}"],
            cwd=folder,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for arg in cases
    }
    errors = {}
    for arg, proc in procs.items():
        out, err = proc.communicate(timeout=120)
        assert proc.returncode == 2, (arg, out, err)
        lines = [line for line in err.splitlines() if line.strip()]
        assert len(lines) == 1 and lines[0].startswith(cases[arg]), (arg, err)
        errors[arg] = err
    return errors


#: wrong keys: each refused in one line naming the nearest key (and the group's keys)
WRONG_KEYS = {
    "sed=3": "error: sed: no such key; did you mean seed?",
    "algorithm.bach_size=10": "error: algorithm.bach_size: no such key; did you mean "
    "algorithm.batch_size? (algorithm's keys: exploration, batch_size, epochs, gamma,",
    "+algorithm.bach_size=10": "error: algorithm.bach_size: no such key; did you mean "
    "algorithm.batch_size? (algorithm's keys: exploration, batch_size, epochs, gamma,",
    "experiment=fig4_99": "error: experiment=fig4_99: unknown experiment; choose one of "
    "bsuite_deep_sea, ",
}


def test_cli_answers_a_wrong_key_in_one_line_with_the_nearest(tracking_uri, tmp_path) -> None:
    for err in refused_in_one_line(WRONG_KEYS, tracking_uri, tmp_path, "wrong-key").values():
        assert "_sweep" not in err and "_bsuite" not in err  # no private preset offered
    assert runs(tracking_uri, "wrong-key") == []


def test_help_lists_the_groups_without_their_bases(tmp_path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "adapt.train", "--help"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    assert done.stdout.startswith("python -m adapt.train is powered by Hydra.")
    assert "\nalgorithm: a2c, adapt, counting, ppo, reinforce\n" in done.stdout
    assert "\nexperiment: bsuite_deep_sea, " in done.stdout and "_sweep" not in done.stdout


def test_a_refused_command_imports_no_torch_mlflow_sb3_or_optuna(tmp_path) -> None:
    """Refused before the heavy imports: its cost is Hydra's start-up, not torch's."""
    probe = (
        "import runpy, sys\n"
        "sys.argv = ['adapt.train', 'sed=3']\n"
        "try:\n    runpy.run_module('adapt.train', run_name='__main__')\n"
        "except SystemExit as stop:\n    code = stop.code\n"
        "heavy = ('torch', 'mlflow', 'stable_baselines3', 'optuna', 'pandas')\n"
        "print(code, [m for m in heavy if m in sys.modules])\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", probe], cwd=tmp_path, capture_output=True, text=True, timeout=120
    )
    assert done.stdout.split("\n")[0] == "2 []", done.stdout + done.stderr
    assert done.stderr.strip() == "error: sed: no such key; did you mean seed?"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["algorithm=ppo", "algorithm.n_steps=5"], "algorithm.n_steps: not in the config; add it "
         "with +algorithm.n_steps=5"),
        (["algorithm=ppo", "+algorithm.n_stepz=5"], "algorithm.n_stepz: no such key; did you "
         "mean algorithm.n_steps? (algorithm's keys: algorithm_class, eval_every, policy,"),
        (["algo.batch_size=3"], "algo.batch_size: no such key; did you mean algorithm.batch_size?"),
        (["+seed=3"], "+seed=3: seed is already in the config; set it with seed=3"),
        (["~algorithm.ridg"], "algorithm.ridg: no such key; did you mean algorithm.ridge?"),
        (["features.dens=true"], "features.dens: no such key; did you mean features.dense? "
         "(features' keys: dense)"),
        (["eval.every.x=1"], "eval.every.x: no such key; eval.every is a value, not a group"),
        (["seed=0,1"], "seed=0,1: several values need --multirun"),
        (["--multirun", "algorithm=adapt,ppo", "algorithm.batch_size=10"],
         "algorithm.batch_size: not in the config; add it with +algorithm.batch_size=10"),
        (["--multirun", "seed=0,1", "sed=3"], "sed: no such key; did you mean seed?"),
        (["--multirun", "experiment=fig4_27,fig4_99"], "experiment=fig4_99: unknown experiment"),
        (["--cfg", "job", "sed=3"], "sed: no such key; did you mean seed?"),
        (["n=0"], "n=0: must be an integer >= 1"),
    ],
)
def test_a_command_is_checked_before_hydra_composes_it(argv, message) -> None:
    with pytest.raises(ConfigError) as error:
        check_command(argv)
    assert str(error.value).startswith(message) and "\n" not in str(error.value)


def test_valid_commands_pass_the_check_unchanged() -> None:
    cfg = check_command(["env=deepsea", "n=5", "total_timesteps=100"])
    assert cfg.n == 5 and cfg.total_timesteps == 100 and "pipeline" not in cfg
    assert check_command(["algorithm=ppo", "+algorithm.n_steps=256"]).algorithm.n_steps == 256
    assert check_command(["--multirun", "seed=0,1", "algorithm=adapt,counting"]) is None
    sweep = ["--multirun", "experiment=fig4_20", "algorithm.batch_size=int(interval(10,20))"]
    assert check_command([*sweep, "hydra/launcher=joblib", "hydra.launcher.n_jobs=2"]) is None
    assert check_command(["--help"]) is None  # Hydra's own
    assert check_command(["--cfg", "job", "env=taxi"]).env.id == "Taxi-v4"


SMALL_DEEPSEA = [
    "env=deepsea",
    "n=4",
    "total_timesteps=2000",
    "algorithm.batch_size=500",
    "algorithm.epochs=5",
]


def test_run_is_tracked_and_deterministic(tracking_uri) -> None:
    cfg = compose_train(*SMALL_DEEPSEA, "experiment_name=determinism")
    first, second = train.run(cfg), train.run(cfg)
    assert first == second
    found = runs(tracking_uri, "determinism")
    assert len(found) == 2
    client = MlflowClient(tracking_uri)
    histories = [
        [m.value for m in client.get_metric_history(r.info.run_id, "train/objective")]
        for r in found
    ]
    assert histories[0] == histories[1] and len(histories[0]) == 4 * 5
    run = found[0]
    assert run.info.status == "FINISHED"
    assert run.data.tags["objective"] == "consistent"
    assert run.data.params["algorithm.batch_size"] == "500"
    assert {
        "eval/return",
        "eval/exact_return",
        "eval/optimal_return",
        "train/objective",
        "time/steps_per_second",
    } <= set(run.data.metrics)
    assert run.data.metrics["eval/optimal_return"] == pytest.approx(0.99)
    artifacts = {a.path for a in client.list_artifacts(run.info.run_id)}
    assert {"config.yaml", "learning_curve.csv", "learning_curve.png"} <= artifacts


def test_numerical_failure_ends_the_run_failed(tracking_uri, monkeypatch) -> None:
    monkeypatch.setattr(
        TabularRidgeFit, "consistent", lambda self, policy: policy.theta.sum() * torch.nan
    )
    cfg = compose_train(*SMALL_DEEPSEA, "experiment_name=numerical-failure")
    with pytest.raises(NumericalError, match="objective is nan"):
        train.run(cfg)
    (run,) = runs(tracking_uri, "numerical-failure")
    assert run.info.status == "FAILED"
    assert "objective is nan" in run.data.tags["error"]


def test_interrupt_ends_the_run_killed_and_keeps_its_metrics(tracking_uri, monkeypatch) -> None:
    calls = {"n": 0}
    original = TabularRidgeFit.consistent

    def interrupt_on_second_batch(self, policy):
        calls["n"] += 1
        if calls["n"] > 5:
            raise KeyboardInterrupt
        return original(self, policy)

    monkeypatch.setattr(TabularRidgeFit, "consistent", interrupt_on_second_batch)
    cfg = compose_train(*SMALL_DEEPSEA, "experiment_name=interrupt")
    with pytest.raises(KeyboardInterrupt):
        train.run(cfg)
    (run,) = runs(tracking_uri, "interrupt")
    assert run.info.status == "KILLED"
    history = MlflowClient(tracking_uri).get_metric_history(run.info.run_id, "train/objective")
    assert len(history) == 5
    assert "eval/exact_return" in run.data.metrics


@pytest.mark.parametrize(
    "overrides",
    [
        ["algorithm=reinforce", "eval.every=500"],
        ["algorithm=ppo", "eval.every=500", "+algorithm.n_steps=256"],
        ["algorithm=a2c", "eval.every=500"],
        ["algorithm=counting", "algorithm.batch_size=500", "algorithm.epochs=3"],
        [
            "algorithm=adapt",
            "algorithm.batch_size=500",
            "algorithm.epochs=3",
            "algorithm.objective=printed",
        ],
    ],
    ids=["reinforce", "ppo", "a2c", "counting", "adapt-printed"],
)
def test_every_algorithm_runs_through_the_cli_config(overrides, tracking_uri) -> None:
    name = f"cli-{overrides[0].split('=')[1]}"
    cfg = compose_train(
        "env=frozenlake", "total_timesteps=1000", f"experiment_name={name}", *overrides
    )
    final = train.run(cfg)
    assert set(final) == {"eval/return", "eval/exact_return"}
    (run,) = runs(tracking_uri, name)
    assert run.info.status == "FINISHED"
    assert run.data.tags["algorithm"] in run.info.run_name
    history = MlflowClient(tracking_uri).get_metric_history(run.info.run_id, "eval/exact_return")
    assert [m.step for m in history][-1] == 1000


def test_runs_started_together_on_a_new_sqlite_store_all_succeed(tmp_path) -> None:
    """Two processes creating one MLflow SQLite store at once raced in its schema migration
    (alembic: "Online migration expected to match one row"); first use is now serialised."""
    env = {**os.environ, "MLFLOW_TRACKING_URI": f"sqlite:///{tmp_path / 'new.db'}"}
    procs = [
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                "adapt.train",
                *SMALL_DEEPSEA,
                f"seed={seed}",
                "progress=false",
                "experiment_name=race",
                f"hydra.run.dir={tmp_path / f'run{seed}'}",
            ],
            cwd=tmp_path,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for seed in range(3)
    ]
    for proc in procs:
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err[-2000:]
    assert len(runs(env["MLFLOW_TRACKING_URI"], "race")) == 3


def test_a_sqlite_store_keeps_its_artifacts_beside_it(tmp_path, monkeypatch) -> None:
    from adapt.run.tracking import ensure_experiment

    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{tmp_path / 'store' / 'mlflow.db'}")
    (tmp_path / "store").mkdir()
    experiment_id = ensure_experiment("beside")
    experiment = MlflowClient(os.environ["MLFLOW_TRACKING_URI"]).get_experiment(experiment_id)
    assert experiment.artifact_location == (tmp_path / "store" / "mlartifacts").as_uri()


def test_experiments_open_in_the_model_training_view(tmp_path, monkeypatch) -> None:
    from adapt.run import tracking

    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{tmp_path / 'kinds.db'}")
    client = MlflowClient(tracking.tracking_uri())
    new = client.get_experiment(tracking.ensure_experiment("fresh"))
    assert new.tags["mlflow.experimentKind"] == "custom_model_development"
    assert "eval/optimal_return" in new.tags["mlflow.note.content"]
    # the saved views the printed pages open (tracking.experiment_page), in the UI's envelope
    for view in tracking.VIEWS:
        envelope = json.loads(new.tags[tracking.SAVED_VIEW_PREFIX + view])
        assert isinstance(envelope["name"], str) and isinstance(envelope["createdAt"], int)
        state = json.loads(envelope["state"])
        assert "metrics.`eval/return`" in state["selectedColumns"]
        assert state["runsHiddenMode"] == "SHOW_ALL"  # the charts show every run
    page = tracking.experiment_page(new.experiment_id, "adapt-trials")
    assert page == (
        f"#/experiments/{new.experiment_id}/runs?workflowType=machine_learning"
        "&viewStateShareKey=adapt-trials"
    )
    old = client.create_experiment("created-elsewhere")  # an older store: no kind yet
    client.set_experiment_tag(old, "mlflow.note.content", "my notes")
    assert tracking.ensure_experiment("created-elsewhere") == old
    tags = client.get_experiment(old).tags
    assert tags["mlflow.experimentKind"] == "custom_model_development"
    assert tags["mlflow.note.content"] == "my notes"  # what a user wrote stays


@pytest.mark.slow
def test_the_seeds_of_a_multirun_equal_their_runs_in_processes_of_their_own(
    tmp_path, monkeypatch
) -> None:
    """Seeds run one after another in one process (a pipeline command) log the same curves as
    each seed run alone in its own process: nothing carries over from one run to the next.
    Read back through the runs' ``metrics.csv`` artifacts, equal to their metric histories."""
    from adapt.run.tracking import experiment_runs, metric_histories, run_series

    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    monkeypatch.setenv("MLFLOW_TRACKING_URI", uri)
    keys = ("eval/return", "eval/exact_return", "train/objective", "train/episode_return")
    small = [
        "env=deepsea",
        "n=5",
        "total_timesteps=1500",
        "eval.every=500",
        "progress=false",
        f"hydra.sweep.dir={tmp_path / 'multirun'}",
        f"hydra.run.dir={tmp_path / 'run'}",
    ]
    for algorithm, extra in (("counting", ["algorithm.batch_size=500"]), ("ppo", [])):
        for args in (
            ["--multirun", "seed=0,1", "experiment_name=together"],
            ["seed=1", "experiment_name=alone"],
        ):
            subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "adapt.train",
                    *args,
                    f"algorithm={algorithm}",
                    *small,
                    *extra,
                ],
                check=True,
                capture_output=True,
                cwd=tmp_path,
            )
        together = [r for r in experiment_runs("together") if r["tags"]["algorithm"] == algorithm]
        alone = [r for r in experiment_runs("alone") if r["tags"]["algorithm"] == algorithm]
        assert [r["params"]["seed"] for r in together] == ["0", "1"] and len(alone) == 1
        assert all(r["status"] == "FINISHED" for r in [*together, *alone])
        series = [run_series(r, keys) for r in (together[1], alone[0])]
        assert series[0] == series[1]
        assert len(series[0]["eval/return"]) >= 3
        assert series[0] == metric_histories(together[1]["run_id"], keys)
        if algorithm == "counting":  # another seed, other data: another objective curve
            assert run_series(together[0], keys)["train/objective"] != series[0]["train/objective"]


def test_a_run_ends_with_a_summary_a_person_reads(
    tracking_uri, tmp_path, monkeypatch, capsys
) -> None:
    """Through the CLI (in this process): the metrics line, then the run's name, its verdict
    against the optimum (the evaluation's near-optimal criterion, the budget in episodes on Deep
    Sea), its MLflow run id and store, and the one command that opens it in the UI."""
    argv = [*SMALL_DEEPSEA, "progress=false", "experiment_name=summary"]
    monkeypatch.setattr(sys, "argv", ["adapt.train", *argv, f"hydra.run.dir={tmp_path}"])
    train.cli()
    done = capsys.readouterr()
    (run,) = runs(tracking_uri, "summary")
    metrics, experiment = run.data.metrics, run.info.experiment_id
    first, *lines = done.out.strip().splitlines()
    logged = dict(item.split("=") for item in first.split())
    assert float(logged["eval/exact_return"]) == pytest.approx(
        metrics["eval/exact_return"], abs=5e-5
    )
    assert lines[0] == "run      adapt-consistent/deepsea-n4/seed0"
    value = f"{metrics['eval/exact_return']:.2f}"
    solved = metrics["eval/exact_return"] >= 0.99 - 0.099
    assert lines[1] == (
        f"result   eval/exact_return {value} of optimum 0.99 — "
        + ("near-optimal in 500 episodes" if solved else
           "not solved in 500 episodes (near-optimal: >= 0.89)")
    )
    assert lines[2] == f"tracked  MLflow run {run.info.run_id}, store {tracking_uri}"
    assert lines[3].startswith("UI       ") and lines[3].endswith(
        f"mlflow ui --backend-store-uri {tracking_uri}  # then open "
        f"http://127.0.0.1:5000/#/experiments/{experiment}/runs/{run.info.run_id}"
        "?workflowType=machine_learning"
    )
    assert len(lines) == 4


def test_the_summary_verdict_and_budget_read_plainly() -> None:
    from adapt.run import summary
    from adapt.run.tracking import ui_command

    assert summary.verdict({"eval/exact_return": 0.0}, 0.99, "10,000 episodes") == (
        "eval/exact_return 0.00 of optimum 0.99 — not solved in 10,000 episodes "
        "(near-optimal: >= 0.89)"
    )
    assert summary.verdict({"eval/return": 0.9, "eval/exact_return": 0.95}, 0.99, "9 episodes") == (
        "eval/exact_return 0.95 of optimum 0.99 — near-optimal in 9 episodes"
    )
    assert summary.verdict({"eval/return": -13.5}, -12.6, "20,000 env steps") == (
        "eval/return -13.50 of optimum -12.60 — near-optimal in 20,000 env steps"
    )
    assert summary.verdict({"eval/return": 3.0}, None, "100 env steps") == (
        "eval/return 3.00 after 100 env steps (no optimum known for this env)"
    )
    deepsea = compose_train("env=deepsea", "n=10")
    assert summary.budget(deepsea, []) == "10,000 episodes"
    assert summary.budget(deepsea, [{"step": 0}, {"step": 4000}]) == "400 episodes"  # stopped
    code = compose_train("env=deepsea", "n=10", "protocol=thesis_code", "algorithm=counting")
    assert summary.budget(code, []) == "10,000 episodes"  # of N - 1 = 9 steps
    assert summary.budget(compose_train("env=frozenlake"), []) == "5,000 env steps"
    offline = compose_train("env=taxi", "algorithm.offline=true", "algorithm.epochs=1000")
    assert summary.budget(offline, [{"step": 1000}]) == (
        "1,000 epochs on 75,000 env steps of data"
    )
    server = ui_command("#/experiments/1/runs/r", "http://me:secret@host:5000/")
    assert server == "open http://me:***@host:5000/#/experiments/1/runs/r"
