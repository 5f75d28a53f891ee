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

The table becomes an rlberry ``FiniteMDP`` (every transition of the table; a terminal outcome
goes to one extra absorbing state of reward 0). Each agent plans over horizon N (γ = 1, the
agents' finite-horizon setting) and learns in chunks of 10 episodes (``fit(10)``); the returns
of its training episodes are read from its writer (``episode_rewards``) and written as rows
``agent, seed, size, episode, return, wall_seconds``. Like the ADAPT-family runs, a run stops
at the end of the chunk where bsuite's criterion is first met (0.9 running bad fraction).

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


def export_tables(sizes: list[int], folder: Path = TABLES) -> None:
    """(project venv) Write ``deepsea_<N>.npz``: our DeepSea's table (TabularModel.from_env)."""
    import gymnasium as gym

    import adapt.core.envs  # noqa: F401
    from adapt.core.tabular import TabularModel

    folder.mkdir(parents=True, exist_ok=True)
    for n in sizes:
        model = TabularModel.from_env(gym.make("adapt/DeepSea-v0", size=n))
        np.savez(folder / f"deepsea_{n}.npz", sa=model.sa, next_state=model.next_state,
                 prob=model.prob, reward=model.reward, initial=model.initial)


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


def finite_mdp(path: Path, unit_rewards: bool = False):
    """rlberry FiniteMDP of a table: continuation as stored, terminal mass to an absorbing state
    (reward 0; never acted on within the horizon N); ``unit_rewards``: mapped into [0, 1]."""
    from rlberry.envs import FiniteMDP

    table = np.load(path)
    n_states, n_actions = table["reward"].shape
    p = np.zeros((n_states + 1, n_actions, n_states + 1))
    sa = table["sa"]
    p[sa // n_actions, sa % n_actions, table["next_state"]] += table["prob"]
    p[:n_states, :, n_states] = 1.0 - p[:n_states, :, :n_states].sum(axis=2)
    p[n_states, :, n_states] = 1.0
    reward = np.zeros((n_states + 1, n_actions))
    reward[:n_states] = table["reward"]
    if unit_rewards:
        low, width = unit_map(table["reward"])
        reward[:n_states] = (table["reward"] - low) / width
    initial = np.append(table["initial"], 0.0)
    return FiniteMDP(reward, p, initial_state_distribution=initial)


def solve_episode(returns: list[float]) -> int | None:
    """bsuite's ``find_solution`` on returns: the first episode (1-based) whose running fraction
    of bad episodes (return < 1/2, adapt.core.envs.deepsea) is below 0.9; ``None`` if none."""
    bad = np.cumsum(np.asarray(returns) < 0.5)
    below = np.flatnonzero(bad / np.arange(1, len(bad) + 1) < 0.9)
    return int(below[0]) + 1 if len(below) else None


def solved(returns: list[float]) -> bool:
    """bsuite's 0.9 criterion met at some episode (:func:`solve_episode`)."""
    return solve_episode(returns) is not None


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
) -> tuple[list[float], float]:
    """One run until bsuite's criterion is met (checked every ``CHUNK`` episodes) or ``budget``
    episodes: the env's returns of its episodes (mapped back if ``unit_rewards``) and its wall
    seconds."""
    path = tables / f"deepsea_{size}.npz"
    env = finite_mdp(path, unit_rewards)
    low, width = unit_map(np.load(path)["reward"]) if unit_rewards else (0.0, 1.0)
    agent = make_agent(name, env, size, seed, params)
    started = time.perf_counter()
    done = 0
    while done < budget:
        agent.fit(CHUNK)
        done += CHUNK
        data = agent.writer.data
        mapped = data[data["tag"] == "episode_rewards"].sort_values("global_step")["value"]
        returns = [unit_return(float(r), size, low, width) for r in mapped]
        if solved(returns):
            break
    return returns, time.perf_counter() - started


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
    out = args.out or RESULTS / "scans" / f"rlberry_{args.agent}.csv"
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
                returns, wall = run(args.agent, size, seed, args.budget, args.tables,
                                    {**fixed, **params}, args.unit_rewards)
                first = solve_episode(returns)
                with out.open("a") as f:
                    f.write(f"{args.agent},{config},{unit},{seed},{size},{len(returns)},"
                            f"{'' if first is None else first},{wall:.3f}\n")
                print(f"{args.agent} [{config}] unit={unit} N={size} seed={seed}: "
                      f"solved at {first}, {wall:.1f} s", flush=True)
    return 0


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
    args = parser.parse_args(argv)
    if args.command == "tables":
        export_tables(args.sizes, args.tables)
        return 0
    if args.command == "scan":
        return scan(args)
    params = parse_params(args.param)
    agent = agent_name(args.agent, args.budget, args.label)
    out = args.out or RESULTS / f"{agent.replace('-', '_').replace('@', '_')}.csv"
    if not out.exists():
        out.write_text("agent,seed,size,episode,return,wall_seconds\n")
    done = finished_runs(out)
    for size in args.sizes:
        for seed in args.seeds:
            if (seed, size) in done:
                print(f"{args.agent} N={size} seed={seed}: in {out.name} already", flush=True)
                continue
            returns, wall = run(args.agent, size, seed, args.budget, args.tables, params,
                                args.unit_rewards)
            with out.open("a") as f:  # one run at a time: an interrupted sweep keeps its runs
                for i, r in enumerate(returns, start=1):
                    f.write(f"{agent},{seed},{size},{i},{r!r},{wall:.3f}\n")
            print(f"{args.agent} N={size} seed={seed}: {len(returns)} episodes, "
                  f"solved={solved(returns)}, {wall:.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
