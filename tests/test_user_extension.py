"""A user's own env, agent and presets outside the package (issue 31): an external package in a
temporary folder -- bsuite's dm_env DeepSea behind a gymnasium wrapper (no table ``P``), its own
agent class, its own config folder with presets extending the packaged ones -- run from another
folder through ``python -m adapt.train``, a launcher script and the Python API, all tracked in
one MLflow store."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from mlflow.tracking import MlflowClient

from adapt.api import compose, train
from adapt.run.build import make_evaluator
from adapt.run.config import ConfigError, check_command, config_origins, size_arguments
from pipelines.bsuite import bsuite_log, solutions

ROOT = Path(__file__).resolve().parents[1]

#: the user's package: bsuite's DeepSea as a gymnasium env, and two agents of their own
FILES = {
    "mypkg/__init__.py": '"""A user\'s package: its own env and agents for adapt."""\n',
    "mypkg/bsuite_gym.py": '''
        """bsuite's dm_env DeepSea as a gymnasium env: the one-hot N x N grid as Discrete(N*N + 1)
        (the cell's index; N*N: bsuite's all-zero observation after the last step). No ``P``."""
        import gymnasium as gym
        import numpy as np
        from bsuite.environments.deep_sea import DeepSea


        class BsuiteDeepSea(gym.Env):
            def __init__(self, size: int = 10, mapping_seed: int = 42) -> None:
                self.size = size
                self._env = DeepSea(size=size, mapping_seed=mapping_seed, seed=mapping_seed)
                self.observation_space = gym.spaces.Discrete(size * size + 1)
                self.action_space = gym.spaces.Discrete(2)

            def _obs(self, grid) -> int:
                flat = np.asarray(grid).reshape(-1)
                return int(flat.argmax()) if flat.any() else self.size * self.size

            def reset(self, *, seed=None, options=None):
                super().reset(seed=seed)
                return self._obs(self._env.reset().observation), {}

            def step(self, action):
                step = self._env.step(int(action))
                reward = float(step.reward or 0.0)
                return self._obs(step.observation), reward, step.last(), False, {}


        gym.register("user/BsuiteDeepSea-v0", entry_point="mypkg.bsuite_gym:BsuiteDeepSea")
    ''',
    "mypkg/agents.py": '''
        """Agents of the user's own, behind adapt's Agent interface (learn, predict)."""
        import numpy as np

        from adapt.core.algorithms.base import Agent, TrainingCallback


        class OptimisticQ(Agent):
            """Greedy tabular Q-learning from Q = ``optimism`` everywhere; it takes the env and
            the seed of what the run builds, not its features or optimizer."""

            def __init__(self, env, seed: int = 0, lr: float = 0.5, gamma: float = 0.99,
                         optimism: float = 1.0, episodes_per_checkpoint: int = 10) -> None:
                self.env, self.seed, self.lr, self.gamma = env, seed, lr, gamma
                self.q = np.full((env.observation_space.n, env.action_space.n), float(optimism))
                self.every = episodes_per_checkpoint
                self.num_timesteps = 0

            def learn(self, total_timesteps: int, callback: TrainingCallback | None = None):
                callback = callback or TrainingCallback()
                obs, _ = self.env.reset(seed=self.seed)
                returns, total = [], 0.0
                while self.num_timesteps < total_timesteps and not callback.should_stop():
                    action = int(self.q[obs].argmax())
                    nxt, reward, terminated, truncated, _ = self.env.step(action)
                    target = reward + (0.0 if terminated else self.gamma * self.q[nxt].max())
                    self.q[obs, action] += self.lr * (target - self.q[obs, action])
                    self.num_timesteps += 1
                    total, obs = total + reward, nxt
                    if terminated or truncated:
                        returns.append(total)
                        total, (obs, _) = 0.0, self.env.reset()
                        if len(returns) == self.every:
                            callback.on_episodes(self.num_timesteps, returns)
                            callback.on_checkpoint(self.num_timesteps)
                            returns = []
                callback.on_episodes(self.num_timesteps, returns)
                callback.on_checkpoint(self.num_timesteps, final=True)
                return self

            def predict(self, observation, state=None, episode_start=None, deterministic=False):
                obs = np.asarray(observation, dtype=np.int64).reshape(-1)
                return self.q[obs].argmax(axis=1), None


        class FixedAction(Agent):
            """SB3's bare ``learn(total_timesteps)``: no callback, so the run evaluates it once
            after learning."""

            def __init__(self, env, action: int = 1) -> None:
                self.action = action

            def learn(self, total_timesteps: int):
                return self

            def predict(self, observation, state=None, episode_start=None, deterministic=False):
                return np.full(len(np.atleast_1d(observation)), self.action), None
    ''',
    # n sets the wrapper's size: the same two lines as the packaged sized envs (env_sized, ${n})
    "conf/env/bsuite_deepsea.yaml": """
        # @package _global_
        n: 10
        total_timesteps: ${adapt.mul:${n},10000}
        env_sized: true
        names:
          env: bsuite_deepsea
          env_title: bsuite Deep Sea
        env:
          _target_: gymnasium.make
          id: mypkg.bsuite_gym:user/BsuiteDeepSea-v0
          size: ${n}
    """,
    # the same env by its own constructor, no names (they default to the constructor's)
    "conf/env/bsuite_deepsea_class.yaml": """
        # @package _global_
        n: 6
        total_timesteps: 600
        env_sized: true
        env:
          _target_: mypkg.bsuite_gym.BsuiteDeepSea
          size: ${n}
    """,
    "conf/algorithm/optimistic_q.yaml": """
        # @package _global_
        algorithm:
          _target_: mypkg.agents.OptimisticQ
          lr: 0.5
          gamma: 0.99
          optimism: 1.0
    """,
    "conf/algorithm/fixed_action.yaml": """
        # @package _global_
        algorithm:
          _target_: mypkg.agents.FixedAction
          action: 1
    """,
    # the packaged explorer preset (Counting, count bonus; natural steps) on the user's env
    "conf/experiment/my_deepsea.yaml": """
        # @package _global_
        defaults:
          - bsuite_deep_sea_counting_bonus
          - override /env: bsuite_deepsea
          - _self_
        experiment_name: my_deepsea
        algorithm:
          natural_step: 10
    """,
    "conf/experiment/my_agent.yaml": """
        # @package _global_
        defaults:
          - _bsuite
          - override /env: bsuite_deepsea
          - override /algorithm: optimistic_q
          - _self_
        experiment_name: my_agent
    """,
    "conf/experiment/my_sweep.yaml": """
        # @package _global_
        defaults:
          - my_agent
          - override /hydra/sweeper: adapt_optuna
          - _self_
        experiment_name: my_sweep
        n: 8
        sweep:
          seeds: 1
        hydra:
          sweeper:
            n_trials: 4
            sampler:
              seed: 0
            params:
              n: '8'
              seed: '0'
              algorithm.lr: interval(0.1, 1.0)
    """,
}


def write_user_package(folder: Path) -> tuple[Path, str]:
    """The user's package and config folder in ``folder``; the ``hydra.searchpath`` override."""
    for name, text in FILES.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text).lstrip())
    return folder, f"hydra.searchpath=[file://{folder / 'conf'}]"


@pytest.fixture
def user(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    """The user's package importable in this process; the searchpath override."""
    folder, search = write_user_package(tmp_path / "user")
    monkeypatch.syspath_prepend(str(folder))
    for module in [m for m in sys.modules if m == "mypkg" or m.startswith("mypkg.")]:
        monkeypatch.delitem(sys.modules, module)
    return search


def test_the_checks_see_the_user_config_folder(user: str, tmp_path: Path) -> None:
    cfg = check_command([user, "experiment=my_deepsea", "n=8"])
    assert cfg.env.id == "mypkg.bsuite_gym:user/BsuiteDeepSea-v0" and cfg.env.size == 8
    assert cfg.algorithm.natural_step == 10 and cfg.eval.stop_when is not None  # the preset's
    with pytest.raises(
        ConfigError, match=r"^experiment=my_deepse: unknown experiment .*my_deepsea"
    ):
        check_command([user, "experiment=my_deepse"])
    with pytest.raises(ConfigError) as refused:
        check_command([f"hydra.searchpath=[file://{tmp_path / 'nope'}]", "env=deepsea"])
    assert str(refused.value) == (
        f"hydra.searchpath: file://{tmp_path / 'nope'} is not a folder; give an existing config "
        "folder as hydra.searchpath=[file:///absolute/path]"
    )
    origins = {g: where for g, _, where in config_origins([user, "experiment=my_deepsea"])}
    assert origins["env"].endswith("/user/conf/env/bsuite_deepsea.yaml")
    assert origins["env"].startswith("hydra.searchpath  file://")
    assert origins["algorithm"] == "packaged  adapt/conf/algorithm/counting.yaml"


def test_an_env_id_names_its_module_and_n_its_size_argument(user: str) -> None:
    env = "env.id=mypkg.bsuite_gym:user/BsuiteDeepSea-v0"
    assert check_command(["env=gym", env]).env.id.endswith(":user/BsuiteDeepSea-v0")
    with pytest.raises(ConfigError, match=r"^env.id=nomodule:X-v0: cannot import module nomodule"):
        check_command(["env=gym", "env.id=nomodule:X-v0"])
    with pytest.raises(ConfigError, match=r"n=5: env mypkg.*has no size parameter; drop n, or "):
        check_command(["env=gym", env, "n=5"])
    with pytest.raises(ConfigError, match=r"^env_sized=true: no key of env refers to n"):
        check_command(["env=gym", env, "n=5", "env_sized=true"])
    sized = check_command(["env=gym", env, "n=5", "env_sized=true", "+env.size=${n}"])
    assert sized.env.size == 5
    with pytest.raises(ConfigError, match=r"^algorithm._target_=nopkg.Agent: cannot import it"):
        check_command([user, "algorithm=optimistic_q", "algorithm._target_=nopkg.Agent"])


@pytest.mark.parametrize(
    ("env", "arguments"),
    [("deepsea", ["size"]), ("riverswim", ["n_states"]), ("frozenlake", ["desc"]), ("taxi", [])],
)
def test_the_packaged_envs_are_sized_the_same_way(env: str, arguments: list[str]) -> None:
    """``env_sized: true`` and ``<argument>: ${n}`` under ``env:``, as a user's env file."""
    cfg = compose([f"env={env}"])[0]
    assert size_arguments(cfg) == arguments and cfg.env_sized == bool(arguments)


def test_a_user_agent_and_env_constructor_run_through_the_api(user: str, tracking_uri) -> None:
    """A user's env by its own ``_target_`` and a user's agent without a callback or names:
    named by their classes, evaluated once after ``learn``, tagged ``evaluation=sampled``."""
    overrides = [user, "env=bsuite_deepsea_class", "algorithm=fixed_action", "progress=false"]
    assert compose(overrides)[0].experiment_name == "adapt/BsuiteDeepSea"  # named by its class
    cfg, choices = compose([*overrides, "experiment_name=user-api"])
    assert (choices["env"], choices["algorithm"]) == ("bsuite_deepsea_class", "fixed_action")
    result = train(cfg)
    assert result.run_name == "fixedaction/BsuiteDeepSea-n6/seed0"
    assert [row["step"] for row in result.history] == [0, 600]  # before and after learn()
    assert list(result.metrics) == ["eval/return"]
    run = MlflowClient(tracking_uri).get_run(result.run_id)
    assert run.data.tags["evaluation"] == "sampled" and run.info.status == "FINISHED"
    assert "eval/optimal_return" not in run.data.metrics


def test_an_env_with_a_table_gets_exact_optima(tracking_uri) -> None:
    """gymnasium's toy_text exposes ``P``: the exact return and the optimum, as packaged envs."""
    module_id = "env.id=gymnasium.envs.toy_text.frozen_lake:FrozenLake-v1"
    result = train(
        [
            "env=gym",
            module_id,
            "total_timesteps=400",
            "algorithm=counting",
            "algorithm.batch_size=200",
            "progress=false",
            "experiment_name=user-exact",
        ]
    )
    run = MlflowClient(tracking_uri).get_run(result.run_id)
    assert run.data.tags["evaluation"] == "exact"
    assert "eval/exact_return" in result.metrics
    packaged = make_evaluator(compose(["env=frozenlake"])[0]).optimal_return  # the same env
    assert run.data.metrics["eval/optimal_return"] == pytest.approx(packaged) and packaged > 0


def test_a_launcher_script_in_any_folder_runs_the_cli(user: str, tmp_path: Path) -> None:
    folder = tmp_path / "launcher"
    folder.mkdir()
    (folder / "launch.py").write_text("from adapt.train import cli\n\ncli()\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(tmp_path / "user")])}
    done = subprocess.run(
        [sys.executable, "launch.py", user, "experiment=my_deepsea", "n=8", "--cfg", "job"],
        cwd=folder,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("# config groups and their files")
    assert "id: mypkg.bsuite_gym:user/BsuiteDeepSea-v0" in done.stdout
    helped = subprocess.run(
        [sys.executable, "launch.py", user, "--help"],
        cwd=folder, env=env, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert "\nalgorithm: a2c, adapt, counting, fixed_action, optimistic_q, ppo," in helped.stdout


def _solved(client: MlflowClient, run_id: str, folder: Path, size: int) -> bool:
    """bsuite's own criterion (``find_solution``, :mod:`pipelines.bsuite`) on a run's training
    episodes (its ``episodes.csv`` artifact)."""
    path = Path(client.download_artifacts(run_id, "episodes.csv", str(folder)))
    returns = [float(line.split(",")[1]) for line in path.read_text().splitlines()[1:]]
    found = solutions(bsuite_log(returns, size, agent="explorer", seed=0))
    return bool(found["solved"].iloc[0])


@pytest.mark.slow
def test_a_user_package_runs_and_sweeps_from_another_folder(tmp_path: Path) -> None:
    """The acceptance of issue 31: one run and a 4-trial Optuna sweep through
    ``python -m adapt.train`` and through the Python API, from a folder outside the repo, in one
    MLflow store; the explorer meets bsuite's criterion at N=8 on the user's env."""
    folder, search = write_user_package(tmp_path / "user")
    cwd = tmp_path / "elsewhere"
    cwd.mkdir()
    store = f"sqlite:///{tmp_path / 'mlflow.db'}"
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT), str(folder)]),
        "MLFLOW_TRACKING_URI": store,
        "ADAPT_HOME": str(tmp_path / "home"),
        "ADAPT_SWEEP_STORAGE": f"sqlite:///{tmp_path / 'optuna.db'}",
    }
    cli = [sys.executable, "-m", "adapt.train"]
    commands = [
        [*cli, search, "experiment=my_deepsea", "n=8", "seed=0"],
        [*cli, "--multirun", search, "experiment=my_sweep", "hydra.sweeper.study_name=cli"],
    ]
    for command in commands:
        done = subprocess.run(
            command, cwd=cwd, env=env, capture_output=True, text=True, timeout=900
        )
        assert done.returncode == 0, done.stderr[-3000:]
    (cwd / "notebook.py").write_text(
        textwrap.dedent(f"""
        import json
        from adapt.api import sweep, train

        search = "{search}"
        run = train([search, "experiment=my_deepsea", "n=8", "seed=1"])
        swept = sweep([search, "experiment=my_sweep", "hydra.sweeper.study_name=api"])
        print(json.dumps({{"run": run.run_id, "metrics": run.metrics,
                          "parent": swept.parent_run_id, "complete": swept.complete}}))
    """)
    )
    done = subprocess.run(
        [sys.executable, "notebook.py"],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    api = json.loads(done.stdout.strip().splitlines()[-1])
    assert api["complete"] == 4 and api["metrics"]["eval/return"] == pytest.approx(0.99)

    client = MlflowClient(store)
    explorer = client.get_experiment_by_name("my_deepsea")
    runs = client.search_runs([explorer.experiment_id])
    assert sorted(r.data.tags["seed"] for r in runs) == ["0", "1"]
    assert api["run"] in {r.info.run_id for r in runs}
    for run in runs:
        assert run.info.status == "FINISHED"
        name = f"counting-bonus-natural/bsuite_deepsea-n8/seed{run.data.tags['seed']}"
        assert run.info.run_name == name
        assert run.data.tags["evaluation"] == "sampled"
        assert run.data.tags["experiment"] == "my_deepsea"
        assert _solved(client, run.info.run_id, tmp_path / run.info.run_id, size=8)

    sweeps = client.get_experiment_by_name("my_sweep")
    swept = client.search_runs([sweeps.experiment_id])
    parents = {
        r.data.tags["optuna.study"]: r for r in swept if r.data.tags.get("sweep.role") == "parent"
    }
    assert sorted(parents) == ["api", "cli"] and parents["api"].info.run_id == api["parent"]
    for study, parent in parents.items():
        trials = [r for r in swept if r.data.tags.get("mlflow.parentRunId") == parent.info.run_id]
        assert len(trials) == 4 and all(r.data.tags["sweep.role"] == "trial" for r in trials)
        assert parent.data.metrics["trials/complete"] == 4
        for trial in trials:
            assert trial.data.tags["algorithm"] == "optimisticq", study
            assert trial.data.params["algorithm._target_"] == "mypkg.agents.OptimisticQ"
