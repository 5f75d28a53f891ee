"""rlberry's tabular agents (UCBVI and PSRL of rlberry-research 0.7.3; its UCBVI is rlberry-scool's)
on bsuite's deep_sea, with the same sizes, mapping (seed 42), seeds and 10,000-episode budget as
our bsuite run groups (``adapt/conf/experiment/_bsuite.yaml``; issue 14). rlberry 0.7.3 pins
gymnasium<0.30, so it runs in a venv of its own and this file imports nothing of ``adapt``; the
env's table comes from our Deep Sea (identical to bsuite's, tests/test_envs.py), exported by the
project's venv:

    .venv/bin/python -m pipelines.rlberry_peers tables --sizes 10 20 30   # results/.../tables/
    python3.11 -m venv /work/rlberry-venv
    /work/rlberry-venv/bin/pip install rlberry==0.7.3 rlberry-scool==0.7.3 gymnasium==0.29.1
    /work/rlberry-venv/bin/pip install <a checkout of github.com/rlberry-py/rlberry-research>
    /work/rlberry-venv/bin/python pipelines/rlberry_peers.py run --agent ucbvi --sizes 10 20 30 \\
        --seeds 0 1 2 --out results/bsuite/rlberry_ucbvi.csv
    gzip results/bsuite/rlberry_ucbvi.csv   # a table of pipelines.bsuite (dvc.yaml)

The peers' scan (issue 33; the same sizes bsuite does not score as our explorers' scan,
benchmarks/exploration.md): every combination of ``--grid`` over ``--param``, one summary row
a run in ``results/bsuite/scans/rlberry_<agent>.csv``; PSRL with ``--unit-rewards`` (rewards
mapped affinely into [0, 1], :func:`unit_map`, so its Beta-Bernoulli model is valid):

    /work/rlberry-venv/bin/python pipelines/rlberry_peers.py scan --agent ucbvi \\
        --param real_time_dp=true --grid bonus_scale_factor=0,0.005,0.05,1 --sizes 15 25 41
    /work/rlberry-venv/bin/python pipelines/rlberry_peers.py run --agent ucbvi --label tuned \\
        --param real_time_dp=true bonus_scale_factor=<chosen>   # rlberry_ucbvi_tuned.csv

bsuite's deep_sea_stochastic (``--stochastic``; issue 33): the tables of our Deep Sea with
``deterministic=False`` (``deepsea_stochastic_<N>.npz``: the transitions of a right move that
fails with probability 1/N, and the env's ``reward_noise_std`` and ``bad_actions``) become a
:class:`NoisyRewards` FiniteMDP: N(0, std²) noise on each step's mean reward, and each
episode's bad flag (a left move on the diagonal, as the env reports it: noisy returns cannot
tell), written as the rows' ``bad`` column into ``results/bsuite/deep_sea_stochastic/`` and met
by that experiment's criterion (:data:`CRITERIA`):

    .venv/bin/python -m pipelines.rlberry_peers tables --stochastic
    /work/rlberry-venv/bin/python pipelines/rlberry_peers.py run --stochastic --agent ucbvi \
        --label tuned --param real_time_dp=true bonus_scale_factor=0

The table becomes an rlberry ``FiniteMDP`` (every transition of the table; a terminal outcome
goes to one extra absorbing state of reward 0). Each agent plans over horizon N (γ = 1, the
agents' finite-horizon setting) and learns in chunks of 10 episodes (``fit(10)``); the returns
of its training episodes are read from its writer (``episode_rewards``) and written as rows
``agent, seed, size, episode, return, wall_seconds``. Like the ADAPT-family runs, a run stops
at the end of the chunk where bsuite's criterion is first met (0.9 running bad fraction;
deep_sea_stochastic: 0.8, from episode 100 on).

``--budget K`` (K < 10,000) cuts runs at K episodes where the whole budget does not fit the
machine (dense planning, H·S²·A a step: UCBVI ~0.04 s an episode at N = 28, ~0.7 s at N = 50).
Such runs are censored: their agent is ``rlberry-<agent>@K`` (table ``rlberry_<agent>_K.csv``),
and an unsolved one says only that the agent needs more than K episodes (``pipelines.beyond``
draws and reports it as that lower bound).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parents[1] / "results" / "bsuite"
TABLES = RESULTS / "tables"
CHUNK = 10
BUDGET = 10_000
#: bsuite's criteria (its analyses' ``find_solution``), experiment → (threshold of the running
#: bad fraction, first episode counted): deep_sea's, and deep_sea_stochastic's harsher one
CRITERIA = {"deep_sea": (0.9, 1), "deep_sea_stochastic": (0.8, 100)}
#: where each experiment's tables go (``pipelines.bsuite.experiment_folder``)
FOLDERS = {"deep_sea": RESULTS, "deep_sea_stochastic": RESULTS / "deep_sea_stochastic"}


def table_path(size: int, stochastic: bool = False, folder: Path = TABLES) -> Path:
    """The exported table of Deep Sea N (``deepsea_<N>.npz``; ``deepsea_stochastic_<N>.npz``)."""
    return folder / f"deepsea{'_stochastic' if stochastic else ''}_{size}.npz"


def export_tables(sizes: list[int], folder: Path = TABLES, stochastic: bool = False) -> None:
    """(project venv) Write :func:`table_path`: our DeepSea's table (TabularModel.from_env);
    ``stochastic`` (``deterministic=False``): with its ``reward_noise_std`` and ``bad_actions``."""
    import gymnasium as gym

    import adapt.core.envs  # noqa: F401
    from adapt.core.tabular import TabularModel

    folder.mkdir(parents=True, exist_ok=True)
    for n in sizes:
        env = gym.make("adapt/DeepSea-v0", size=n, deterministic=not stochastic)
        model = TabularModel.from_env(env)
        extra = {}
        if stochastic:
            extra = {"reward_noise_std": env.unwrapped.reward_noise_std,
                     "bad_actions": env.unwrapped.bad_actions}
        np.savez(table_path(n, stochastic, folder), sa=model.sa, next_state=model.next_state,
                 prob=model.prob, reward=model.reward, initial=model.initial, **extra)


def unit_map(reward: np.ndarray) -> tuple[float, float]:
    """``(low, width)`` of the affine map r ↦ (r − low)/width of a reward table into [0, 1].

    Every Deep Sea episode has exactly N steps, so a return R maps to (R − N·low)/width: the
    same affine map for every policy, which keeps every policy's ranking (and bsuite's bad
    episodes, read back through :func:`unit_return`) and makes the rewards valid means of
    Bernoulli draws (PSRL's Beta-Bernoulli reward model, ``bernoullized_reward=True``)."""
    low, high = float(reward.min()), float(reward.max())
    return low, (high - low) or 1.0


def unit_return(mapped: float, size: int, low: float, width: float) -> float:
    """The env's return of an N-step episode whose rewards were mapped by :func:`unit_map`."""
    return mapped * width + size * low


class NoisyRewards:
    """The stochastic Deep Sea's extras over a FiniteMDP (mixed in before it, :func:`finite_mdp`):
    N(0, ``noise_std[s, a]``²) noise on the mean reward of each step, drawn from the env's
    seeded ``rng``, and each episode's bsuite bad flag: whether it took a pair of
    ``bad_actions`` (a left move on the diagonal). An episode is what lies between two
    ``reset`` calls; :meth:`bad_flags` lists the flags of every episode begun so far."""

    noise_std: np.ndarray
    bad_actions: np.ndarray

    def reset(self, seed=None, options=None):
        if getattr(self, "_steps", 0):
            self._flags.append(self._bad)
        if not hasattr(self, "_flags"):
            self._flags = []
        self._bad, self._steps = False, 0
        return super().reset(seed=seed, options=options)

    def step(self, action):
        self._bad = self._bad or bool(self.bad_actions[self.state, action])
        self._steps += 1
        return super().step(action)

    def reward_fn(self, state, action, next_state):
        mean = super().reward_fn(state, action, next_state)
        std = self.noise_std[state, action]
        return mean + std * self.rng.normal() if std else mean

    def bad_flags(self) -> list[bool]:
        return [*getattr(self, "_flags", []), *([self._bad] if getattr(self, "_steps", 0) else [])]


def mdp_arrays(table) -> dict[str, np.ndarray]:
    """A table's FiniteMDP arrays (``R``, ``P``, ``initial``; and ``noise_std``,
    ``bad_actions`` of a stochastic table) over its states plus one absorbing state: the
    continuation as stored, the terminal mass to the absorbing state (reward 0, no noise, never
    bad; never acted on within the horizon N)."""
    n_states, n_actions = table["reward"].shape
    p = np.zeros((n_states + 1, n_actions, n_states + 1))
    sa = table["sa"]
    p[sa // n_actions, sa % n_actions, table["next_state"]] += table["prob"]
    p[:n_states, :, n_states] = 1.0 - p[:n_states, :, :n_states].sum(axis=2)
    p[n_states, :, n_states] = 1.0
    reward = np.zeros((n_states + 1, n_actions))
    reward[:n_states] = table["reward"]
    arrays = {"R": reward, "P": p, "initial": np.append(table["initial"], 0.0)}
    for key, dtype in (("reward_noise_std", float), ("bad_actions", bool)):
        if key in table:
            padded = np.zeros((n_states + 1, n_actions), dtype=dtype)
            padded[:n_states] = table[key]
            arrays["noise_std" if key == "reward_noise_std" else key] = padded
    return arrays


def finite_mdp(path: Path, unit_rewards: bool = False):
    """rlberry FiniteMDP of a table (:func:`mdp_arrays`), a :class:`NoisyRewards` one for a
    stochastic table; ``unit_rewards``: mapped into [0, 1] (not for noisy rewards, which leave
    it: one line)."""
    from rlberry.envs import FiniteMDP

    table = np.load(path)
    arrays = mdp_arrays(table)
    if unit_rewards:
        if "noise_std" in arrays:
            raise SystemExit("--unit-rewards --stochastic: N(0, 1) reward noise leaves [0, 1], "
                             "so no affine map makes the rewards Bernoulli means")
        low, width = unit_map(table["reward"])
        arrays["R"][:-1] = (table["reward"] - low) / width
    if "noise_std" not in arrays:
        return FiniteMDP(arrays["R"], arrays["P"], initial_state_distribution=arrays["initial"])
    env = type("NoisyFiniteMDP", (NoisyRewards, FiniteMDP), {})(
        arrays["R"], arrays["P"], initial_state_distribution=arrays["initial"])
    env.noise_std, env.bad_actions = arrays["noise_std"], arrays["bad_actions"]
    return env


def solve_episode(
    returns: list[float], bad: list[bool] | None = None, experiment: str = "deep_sea"
) -> int | None:
    """bsuite's ``find_solution`` of ``experiment`` (:data:`CRITERIA`): the first episode
    (1-based), from its first counted one on, whose running fraction of bad episodes is below
    its threshold (deep_sea: 0.9 from episode 1; deep_sea_stochastic: 0.8 from episode 100);
    ``None`` if none. The bad flags are ``bad`` where the env reported them, else read from the
    returns (return < 1/2, adapt.core.envs.deepsea: the deterministic Deep Sea only)."""
    threshold, first = CRITERIA[experiment]
    flags = np.asarray(returns) < 0.5 if bad is None else np.asarray(bad, dtype=bool)
    episode = np.arange(1, len(flags) + 1)
    below = np.flatnonzero((np.cumsum(flags) / episode < threshold) & (episode >= first))
    return int(below[0]) + 1 if len(below) else None


def solved(returns: list[float], bad: list[bool] | None = None,
           experiment: str = "deep_sea") -> bool:
    """bsuite's criterion met at some episode (:func:`solve_episode`)."""
    return solve_episode(returns, bad, experiment) is not None


def _jit_ucbvi_planning() -> None:
    """rlberry-research 0.7.3's UCBVI imports its backward induction from rlberry-scool, whose
    copy is the same loops without numba's ``@jit`` (pure Python, H·S²·A steps an episode:
    ~0.1 s at N = 10). The UCBVI module is given rlberry-research's own jitted copies
    (``rlberry_research.agents.dynprog.utils``, identical source but for the decorator): the
    same returns episode for episode (N = 10, seed 0: 370 episodes in 33 s before, 1.2 s after).
    Still dense: at N = 40 an episode's planning takes ~0.2 s."""
    import rlberry_research.agents.ucbvi.ucbvi as ucbvi
    from rlberry_research.agents.dynprog import utils as jitted

    for name in ("backward_induction_sd", "backward_induction_reward_sd",
                 "backward_induction_in_place"):
        setattr(ucbvi, name, getattr(jitted, name))


#: each agent's library defaults as the first rows ran them (PSRL: real rewards, which are not
#: Bernoulli means, so ``bernoullized_reward=False``); ``--param`` overrides them
DEFAULTS: dict[str, dict] = {"ucbvi": {}, "psrl": {"bernoullized_reward": False}}


def make_agent(name: str, env, size: int, seed: int, params: dict | None = None):
    """rlberry-research's agent ``name`` planning over horizon N (γ = 1), with ``params`` over
    :data:`DEFAULTS` (e.g. UCBVI's ``bonus_scale_factor``, ``real_time_dp``; PSRL's
    ``scale_prior_reward``, ``scale_prior_transition``, ``bernoullized_reward``)."""
    if name not in DEFAULTS:
        raise ValueError(f"--agent {name}: ucbvi or psrl")
    kwargs = {**DEFAULTS[name], **(params or {})}
    if name == "ucbvi":
        from rlberry_research.agents import UCBVIAgent

        _jit_ucbvi_planning()
        return UCBVIAgent(env, gamma=1.0, horizon=size, seeder=seed, **kwargs)
    from rlberry_research.agents import PSRLAgent

    return PSRLAgent(env, gamma=1.0, horizon=size, seeder=seed, **kwargs)


def run(
    name: str,
    size: int,
    seed: int,
    budget: int = BUDGET,
    tables: Path = TABLES,
    params: dict | None = None,
    unit_rewards: bool = False,
    stochastic: bool = False,
) -> tuple[list[float], list[bool] | None, float]:
    """One run until bsuite's criterion is met (checked every ``CHUNK`` episodes) or ``budget``
    episodes: the env's returns of its episodes (mapped back if ``unit_rewards``), their bad
    flags (``stochastic``: as the env reports them, else ``None``) and its wall seconds."""
    path = table_path(size, stochastic, tables)
    experiment = "deep_sea_stochastic" if stochastic else "deep_sea"
    env = finite_mdp(path, unit_rewards)
    low, width = unit_map(np.load(path)["reward"]) if unit_rewards else (0.0, 1.0)
    agent = make_agent(name, env, size, seed, params)
    started = time.perf_counter()
    done, bad = 0, None
    while done < budget:
        agent.fit(CHUNK)
        done += CHUNK
        data = agent.writer.data
        mapped = data[data["tag"] == "episode_rewards"].sort_values("global_step")["value"]
        returns = [unit_return(float(r), size, low, width) for r in mapped]
        if stochastic:  # the agent's own copy of the env stepped (rlberry copies it)
            bad = agent.env.unwrapped.bad_flags()
            if len(bad) != len(returns):
                raise RuntimeError(f"{len(bad)} bad flags for {len(returns)} episodes: the "
                                   f"agent's episodes are not its env's resets")
        if solved(returns, bad, experiment):
            break
    return returns, bad, time.perf_counter() - started


def agent_name(name: str, budget: int = BUDGET, label: str = "") -> str:
    """The table's agent: ``rlberry-<name>[-<label>]`` (``label``: e.g. ``tuned``, the scan's
    choice), or with ``@<budget>`` for a run censored at fewer episodes than bsuite's 10,000
    (unsolved there says only: more than ``budget``)."""
    agent = f"rlberry-{name}" + (f"-{label}" if label else "")
    return agent if budget >= BUDGET else f"{agent}@{budget}"


def parse_params(items: list[str]) -> dict:
    """``key=value`` pairs (values as YAML scalars: ``0.005``, ``true``) → keyword arguments;
    one line naming the fix for anything else."""
    import yaml

    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise SystemExit(f"--param {item}: expected key=value, e.g. bonus_scale_factor=0.005")
        out[key] = yaml.safe_load(value)
    return out


def grid_configs(grid: list[str]) -> list[dict]:
    """``key=v1,v2`` items → every combination, in the order given (the scan's configs)."""
    import itertools

    axes = []
    for item in grid:
        key, sep, values = item.partition("=")
        if not sep or not values:
            raise SystemExit(f"--grid {item}: expected key=v1,v2,..., e.g. "
                             "bonus_scale_factor=0,0.01")
        axes.append([(key, value) for value in values.split(",")])
    return [parse_params([f"{k}={v}" for k, v in combo]) for combo in itertools.product(*axes)]


def config_text(params: dict) -> str:
    """A config as one CSV-safe cell: ``key=value`` pairs joined by spaces, sorted."""
    return " ".join(f"{k}={params[k]}" for k in sorted(params)) or "defaults"


def finished_runs(out: Path) -> set[tuple[int, int]]:
    """The (seed, size) runs ``out`` holds: a run's rows are appended once it has ended, so a
    sweep started again after an interruption runs only the others."""
    lines = out.read_text().splitlines()[1:]
    return {(int(cells[1]), int(cells[2])) for cells in (line.split(",") for line in lines)}


SCAN_HEADER = "agent,config,unit_rewards,seed,size,episodes,solve_episode,wall_seconds\n"


def scan(args) -> int:
    """Every config of ``--grid`` (over ``--param``) × sizes × seeds, one summary row a run
    (``solve_episode`` empty: not solved within the budget); resumes an interrupted scan."""
    suffix = "_stochastic" if args.stochastic else ""
    out = args.out or RESULTS / "scans" / f"rlberry_{args.agent}{suffix}.csv"
    out.parent.mkdir(parents=True, exist_ok=True)
    if not out.exists():
        out.write_text(SCAN_HEADER)
    rows = [line.split(",") for line in out.read_text().splitlines()[1:]]
    done = {(cells[1], cells[2], int(cells[3]), int(cells[4])) for cells in rows}
    fixed = parse_params(args.param)
    unit = str(args.unit_rewards)
    for params in grid_configs(args.grid):
        config = config_text({**fixed, **params})
        for size in args.sizes:
            for seed in args.seeds:
                if (config, unit, seed, size) in done:
                    continue
                returns, bad, wall = run(args.agent, size, seed, args.budget, args.tables,
                                         {**fixed, **params}, args.unit_rewards, args.stochastic)
                first = solve_episode(returns, bad, experiment(args))
                with out.open("a") as f:
                    f.write(f"{args.agent},{config},{unit},{seed},{size},{len(returns)},"
                            f"{'' if first is None else first},{wall:.3f}\n")
                print(f"{args.agent} [{config}] unit={unit} N={size} seed={seed}: "
                      f"solved at {first}, {wall:.1f} s", flush=True)
    return 0


def experiment(args) -> str:
    """The bsuite experiment of a command: deep_sea, or deep_sea_stochastic (``--stochastic``)."""
    return "deep_sea_stochastic" if args.stochastic else "deep_sea"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("command", choices=["tables", "run", "scan"])
    parser.add_argument("--agent", default="ucbvi")
    parser.add_argument("--sizes", type=int, nargs="+", default=list(range(10, 51, 2)))
    parser.add_argument("--seeds", type=int, nargs="+", default=list(range(5)))
    parser.add_argument("--out", type=Path)
    parser.add_argument("--tables", type=Path, default=TABLES, help="the deepsea_<N>.npz folder")
    parser.add_argument("--budget", type=int, default=BUDGET,
                        help="episodes a run may use; below bsuite's 10,000 the run is censored "
                             "and its agent is named rlberry-<agent>@<budget>")
    parser.add_argument("--param", nargs="*", default=[], metavar="KEY=VALUE",
                        help="the agent's keyword arguments over its defaults")
    parser.add_argument("--unit-rewards", action="store_true",
                        help="map rewards affinely into [0, 1] (unit_map); returns are mapped back")
    parser.add_argument("--label", default="", help="run: the agent is rlberry-<agent>-<label>")
    parser.add_argument("--grid", nargs="*", default=[], metavar="KEY=V1,V2",
                        help="scan: the configs, every combination")
    parser.add_argument("--stochastic", action="store_true",
                        help="bsuite's deep_sea_stochastic: its tables, criterion and folder; "
                             "the rows gain the episodes' bad flags (column bad)")
    args = parser.parse_args(argv)
    if args.command == "tables":
        export_tables(args.sizes, args.tables, args.stochastic)
        return 0
    if args.command == "scan":
        return scan(args)
    params = parse_params(args.param)
    agent = agent_name(args.agent, args.budget, args.label)
    folder = FOLDERS[experiment(args)]
    out = args.out or folder / f"{agent.replace('-', '_').replace('@', '_')}.csv"
    if not out.exists():
        out.parent.mkdir(parents=True, exist_ok=True)
        bad_column = "bad," if args.stochastic else ""
        out.write_text(f"agent,seed,size,episode,return,{bad_column}wall_seconds\n")
    done = finished_runs(out)
    for size in args.sizes:
        for seed in args.seeds:
            if (seed, size) in done:
                print(f"{args.agent} N={size} seed={seed}: in {out.name} already", flush=True)
                continue
            returns, bad, wall = run(args.agent, size, seed, args.budget, args.tables, params,
                                     args.unit_rewards, args.stochastic)
            with out.open("a") as f:  # one run at a time: an interrupted sweep keeps its runs
                for i, r in enumerate(returns, start=1):
                    flag = "" if bad is None else f"{int(bad[i - 1])},"
                    f.write(f"{agent},{seed},{size},{i},{r!r},{flag}{wall:.3f}\n")
            print(f"{args.agent} N={size} seed={seed}: {len(returns)} episodes, "
                  f"solved={solved(returns, bad, experiment(args))}, {wall:.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
