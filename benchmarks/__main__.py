"""``python -m benchmarks [--only a,b,...]``: the speed and scale ratios of issue #5.

Each figure is a ratio (or a bound) measured in one process run with ``time.perf_counter``,
warm-ups and medians of repeats. Prints a table and writes ``benchmarks/results.md``.
Never run by the test suite.
"""

from __future__ import annotations

import argparse
import os
import platform
import secrets
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

import adapt.core.envs  # noqa: F401
from adapt.core.algorithms.fits import TabularRidgeFit, fit_ridge
from adapt.core.data import TabularVectorCollector
from adapt.core.features.onehot import OneHotFeatures
from adapt.core.policies import SoftmaxPolicy
from adapt.core.tabular import TabularModel, TransitionCounts
from benchmarks import overhead

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results.md"


def median_time(fn: Callable[[], object], repeats: int, warmup: int = 1) -> float:
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def epoch_step(objective, policy: SoftmaxPolicy) -> Callable[[], None]:
    def step() -> None:
        policy.theta.grad = None
        objective(policy).backward()

    return step


def random_policy(features, seed: int = 0) -> SoftmaxPolicy:
    policy = SoftmaxPolicy(features, temperature=1.0)
    with torch.no_grad():
        policy.theta.copy_(
            torch.randn(
                features.dim, dtype=torch.float64, generator=torch.Generator().manual_seed(seed)
            )
        )
    return policy


def bench_a() -> list[dict]:
    """(a) objective + gradient per epoch, default path vs the dense formula, Taxi, 10k steps."""
    env = gym.make("Taxi-v4")
    uniform = np.full((env.observation_space.n, env.action_space.n), 1 / env.action_space.n)
    data = TabularVectorCollector(env, seed=0, n_envs=16).collect(10_000, lambda obs: uniform)
    rows = []
    for kind in ("consistent", "printed"):
        times = {}
        for dense in (False, True):
            features = OneHotFeatures(env.observation_space, env.action_space, dense=dense)
            dataset = features.dataset(None)
            dataset.add(data)
            fit = fit_ridge(features, dataset, 0.01, 0.99)
            policy = random_policy(features)
            times[dense] = median_time(
                epoch_step(getattr(fit, kind), policy), repeats=3 if dense else 50
            )
        rows.append(
            {
                "benchmark": f"(a) Taxi 10k transitions, {kind}: epoch default vs dense formula",
                "measured": f"{times[False] * 1e3:.2f} ms vs {times[True]:.2f} s",
                "ratio": times[True] / times[False],
                "target": ">= 500x",
                "met": times[True] / times[False] >= 500,
            }
        )
    return rows


def deep_sea_all_visited(size: int) -> TransitionCounts:
    """Counts with every reachable (s, a, s') of Deep Sea N seen once (all reachable cells)."""
    env = gym.make("adapt/DeepSea-v0", size=size)
    model = TabularModel.from_env(env)
    n_states, n_actions = model.n_states, model.n_actions
    reachable = np.zeros(n_states, dtype=bool)
    reachable[0] = True
    for row in range(size):  # rows are visited in order: propagate reachability
        for s in np.flatnonzero(reachable[row * size : (row + 1) * size]) + row * size:
            reachable[model.next_state[model.state_of == s]] = True
    keep = reachable[model.state_of]
    n_sa = np.zeros(n_states * n_actions)
    n_sa[
        np.repeat(np.flatnonzero(reachable), n_actions) * n_actions
        + np.tile(np.arange(n_actions), reachable.sum())
    ] = 1
    reward_sum = model.reward.reshape(-1) * n_sa
    start = np.zeros(n_states)
    start[0] = size  # one start per episode
    return TransitionCounts(
        n_states,
        n_actions,
        model.sa[keep],
        model.next_state[keep],
        np.ones(keep.sum()),
        n_sa,
        reward_sum,
        start,
    )


def bench_b() -> list[dict]:
    """(b) per-epoch time for Deep Sea N = 10, 20, 30, 50, all reachable cells visited."""
    sizes, nnz, times = [10, 20, 30, 50], [], []
    for size in sizes:
        counts = deep_sea_all_visited(size)
        fit = TabularRidgeFit(counts, 0.01, 0.99)
        features = OneHotFeatures(gym.spaces.Discrete(size * size), gym.spaces.Discrete(2))
        policy = random_policy(features)
        nnz.append(len(counts.count) + size * size)
        times.append(median_time(epoch_step(fit.consistent, policy), repeats=30, warmup=3))
    slope = float(np.polyfit(np.log(nnz), np.log(times), 1)[0])
    detail = ", ".join(
        f"N={s}: {t * 1e3:.2f} ms (nnz {z})" for s, t, z in zip(sizes, times, nnz, strict=True)
    )
    return [
        {
            "benchmark": "(b) Deep Sea per-epoch time by N",
            "measured": detail,
            "ratio": times[-1] * 1e3,
            "target": "N=50 < 20 ms",
            "met": times[-1] < 0.020,
        },
        {
            "benchmark": "(b) log-log slope of epoch time vs nonzeros",
            "measured": f"{slope:.2f}",
            "ratio": slope,
            "target": "<= ~1.2",
            "met": slope <= 1.2,
        },
    ]


def thesis_loop(env: gym.Env, n_steps: int, theta: torch.Tensor) -> None:
    """The thesis code's collection: env.step one transition at a time, torch sampling."""
    obs, _ = env.reset(seed=0)
    stored = []
    for _ in range(n_steps):
        probs = torch.softmax(theta[obs], dim=-1)
        action = int(torch.multinomial(probs, 1).item())
        next_obs, reward, terminated, truncated, _ = env.step(action)
        stored.append((obs, action, reward, next_obs, terminated))
        obs = env.reset()[0] if terminated or truncated else next_obs


def _table(table: np.ndarray, obs: np.ndarray) -> np.ndarray:
    return table


def bench_c() -> list[dict]:
    """(c) env steps per second, batched vs the thesis' one-step loop with torch sampling."""
    rows = []
    for env_id, kwargs in (("adapt/DeepSea-v0", {"size": 10}), ("Taxi-v4", {})):
        env = gym.make(env_id, **kwargs)
        n_states, n_actions = env.observation_space.n, env.action_space.n
        theta = torch.zeros(n_states, n_actions, dtype=torch.float64)
        table = np.full((n_states, n_actions), 1 / n_actions)
        plain_steps, batched_steps = 20_000, 400_000
        plain = median_time(partial(thesis_loop, env, plain_steps, theta), 3)
        collector = TabularVectorCollector(env, seed=0, n_envs=64)  # adapt/conf/algorithm default
        batched = median_time(partial(collector.collect, batched_steps, partial(_table, table)), 3)
        ratio = (batched_steps / batched) / (plain_steps / plain)
        rows.append(
            {
                "benchmark": f"(c) collection {env_id}: batched vs thesis loop",
                "measured": f"{batched_steps / batched:,.0f} vs {plain_steps / plain:,.0f} steps/s",
                "ratio": ratio,
                "target": ">= 20x",
                "met": ratio >= 20,
            }
        )
    return rows


def _train(*overrides: str) -> float:
    """Wall time of one ``python -m adapt.train`` run in-process (MLflow store in a temp dir)."""
    from hydra import compose, initialize_config_dir

    from adapt.run import cli as train
    from adapt.run.config import CONF_DIR

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose(
            "train", overrides=["progress=false", "experiment_name=benchmarks", *overrides]
        )
    start = time.perf_counter()
    train.run(cfg)
    return time.perf_counter() - start


def bench_d() -> list[dict]:
    """(d) whole run, Deep Sea N=10, 100,000 steps: ADAPT (A.5) vs SB3 PPO at defaults."""
    adapt_time = _train(
        "env=deepsea",
        "n=10",
        "algorithm=adapt",
        "algorithm.batch_size=4000",
        "algorithm.epochs=62",
        "optimizer.lr=0.0015",
    )
    ppo_time = _train("env=deepsea", "n=10", "algorithm=ppo", "eval.every=4000")
    return [
        {
            "benchmark": "(d) Deep Sea N=10, 100k steps: ADAPT vs PPO wall time",
            "measured": f"{adapt_time:.1f} s vs {ppo_time:.1f} s",
            "ratio": ppo_time / adapt_time,
            "target": ">= 10x",
            "met": ppo_time / adapt_time >= 10,
        }
    ]


def bench_e() -> list[dict]:
    """(e) sweep throughput: trials per hour with 2 joblib workers vs 1."""
    times = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as folder:
            env = {**os.environ, "MLFLOW_TRACKING_URI": f"sqlite:///{folder}/mlflow.db"}
            command = [
                sys.executable,
                "-m",
                "adapt.train",
                "--multirun",
                "experiment=_deepsea_contour",  # an ADAPT Deep Sea contour study (N = 8)
                "algorithm=adapt",
                "n=8",
                "optimizer.lr=0.01",
                "hydra.sweeper.n_trials=8",
                f"hydra.sweeper.storage=sqlite:///{folder}/optuna.db",
                "hydra/launcher=joblib",
                f"hydra.launcher.n_jobs={workers}",
                f"hydra.sweep.dir={folder}/multirun",
                "progress=false",
            ]
            start = time.perf_counter()
            subprocess.run(command, cwd=ROOT, env=env, check=True, capture_output=True)
            times[workers] = time.perf_counter() - start
    ratio = times[1] / times[2]
    return [
        {
            "benchmark": "(e) sweep of 8 trials: 2 joblib workers vs 1",
            "measured": f"{3600 * 8 / times[2]:.0f} vs {3600 * 8 / times[1]:.0f} trials/hour",
            "ratio": ratio,
            "target": ">= 1.7x",
            "met": ratio >= 1.7,
        }
    ]


def _peak_rss_mb(steps: int) -> float:
    code = (
        "import resource, sys\n"
        "from benchmarks.__main__ import _train\n"
        f"_train('env=taxi', 'algorithm=adapt', 'total_timesteps={steps}',"
        " 'algorithm.batch_size=4000', 'algorithm.epochs=5')\n"
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)\n"
    )
    with tempfile.TemporaryDirectory() as folder:
        env = {**os.environ, "MLFLOW_TRACKING_URI": f"sqlite:///{folder}/mlflow.db"}
        out = subprocess.run(
            [sys.executable, "-c", code],
            cwd=ROOT,
            env=env,
            check=True,
            capture_output=True,
            text=True,
        ).stdout
    return int(out.strip().splitlines()[-1]) / 1024


def bench_f() -> list[dict]:
    """(f) peak memory of a Taxi run (one-hot) at 100,000 and 1,000,000 steps."""
    small, large = _peak_rss_mb(100_000), _peak_rss_mb(1_000_000)
    ratio = large / small
    return [
        {
            "benchmark": "(f) Taxi one-hot peak RSS, 1M vs 100k steps",
            "measured": f"{large:.0f} MB vs {small:.0f} MB",
            "ratio": ratio,
            "target": "within 10%",
            "met": ratio <= 1.10,
        }
    ]


def bench_g() -> list[dict]:
    """A full Deep Sea N=50 ADAPT run: 10,000 episodes (500,000 steps)."""
    seconds = _train(
        "env=deepsea",
        "n=50",
        "algorithm=adapt",
        "algorithm.batch_size=4000",
        "algorithm.epochs=62",
        "optimizer.lr=0.0015",
    )
    return [
        {
            "benchmark": "(g) Deep Sea N=50 ADAPT, 10,000 episodes (batch 4000, 62 epochs)",
            "measured": f"{seconds:.1f} s",
            "ratio": seconds,
            "target": "< 300 s",
            "met": seconds < 300,
        }
    ]


def _timed_sweep(launcher: str, workers: int, n_trials: int) -> dict[str, float]:
    """One Deep Sea N=10 sweep (ADAPT, 3 seeds of 100,000 steps per trial, batch ~4,000 and ~61
    epochs: >= 20 s a trial on a quiet machine) in a fresh process with ``workers`` workers of
    ``launcher`` (joblib or a local Ray); wall time, the time inside the trials' MLflow runs and
    where the rest goes (:func:`_idle_time`)."""
    from mlflow.tracking import MlflowClient

    with tempfile.TemporaryDirectory() as folder:
        store = f"sqlite:///{folder}/mlflow.db"
        env = {
            **os.environ,
            "MLFLOW_TRACKING_URI": store,
            "RAY_AUTH_TOKEN_PATH": f"{folder}/ray_token",
            "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0",  # a local Ray on 127.0.0.1
        }
        token = Path(folder) / "ray_token"  # a local Ray's token (never ~/.ray of the user)
        token.write_text(secrets.token_hex(32))
        if launcher == "ray":
            chosen = ["hydra/launcher=ray", f"++hydra.launcher.ray.init.num_cpus={workers}"]
        else:
            chosen = ["hydra/launcher=joblib", f"hydra.launcher.n_jobs={workers}"]
        command = [
            sys.executable,
            "-m",
            "adapt.train",
            "--multirun",
            "experiment=_deepsea_contour",  # Figure 4.25's study: ADAPT, N = 10, lr 0.0015
            "algorithm=adapt",
            "n=10",
            "optimizer.lr=0.0015",
            "experiment_name=sweep_throughput",
            "sweep.seeds=3",
            "algorithm.batch_size=int(interval(3990,4010))",
            "algorithm.epochs=int(interval(60,62))",
            f"hydra.sweeper.n_trials={n_trials}",
            f"hydra.sweeper.n_jobs={workers}",
            f"hydra.sweeper.storage=sqlite:///{folder}/optuna.db",
            *chosen,
            f"hydra.sweep.dir={folder}/multirun",
            "progress=false",
        ]
        start, started_at = time.perf_counter(), time.time()
        subprocess.run(command, cwd=ROOT, env=env, check=True, capture_output=True)
        wall, ended_at = time.perf_counter() - start, time.time()
        client = MlflowClient(store)
        experiment = client.get_experiment_by_name("sweep_throughput")
        runs = client.search_runs(
            [experiment.experiment_id], "tags.`sweep.role` = 'trial'", max_results=1000
        )
        spans = sorted((r.info.start_time / 1000, r.info.end_time / 1000) for r in runs)
        inside = [end - begin for begin, end in spans]
        assert len(inside) == n_trials and all(r.info.status == "FINISHED" for r in runs)
    return {
        "wall": wall,
        "trial": float(np.mean(inside)),
        "inside": float(sum(inside)),
        **_idle_time(spans, workers, started_at, ended_at),
    }


def _idle_time(
    spans: list[tuple[float, float]], workers: int, started_at: float, ended_at: float
) -> dict[str, float]:
    """Where a sweep's wall time goes outside its trials, from the trials' (start, end) times:
    ``start`` (launch to the first trial: imports, MLflow parent run, the first workers'
    start), ``end`` (last trial to exit), ``gaps`` (between one batch's last end and the next
    batch's first start: Optuna's tell/ask, MLflow, dispatch) and ``wait`` (worker-seconds a
    batch's faster trials wait for its slowest: the sweeper launches batches of ``workers``)."""
    batches = [spans[i : i + workers] for i in range(0, len(spans), workers)]
    ends = [max(end for _, end in batch) for batch in batches]
    return {
        "start": spans[0][0] - started_at,
        "end": ended_at - ends[-1],
        "gaps": sum(b[0][0] - e for b, e in zip(batches[1:], ends[:-1], strict=True)),
        "wait": sum(e - end for b, e in zip(batches, ends, strict=True) for _, end in b),
    }


def bench_sweep_workers(letter: str, launcher: str) -> list[dict]:
    """(k: joblib, l: a local Ray) sweep throughput on >= 20 s trials (Deep Sea N=10), 2 workers
    vs 1; the overhead per trial outside the trials' runs (sweep start, worker start and
    imports, batches waiting for their slower trial)."""
    n_trials, rows = 8, []
    load = os.getloadavg()[0]
    one, two = (_timed_sweep(launcher, w, n_trials) for w in (1, 2))
    ratio = one["wall"] / two["wall"]
    overhead = {
        w: (m["wall"] * w - m["inside"]) / n_trials for w, m in ((1, one), (2, two))
    }
    rows.append(
        {
            "benchmark": f"({letter}) Deep Sea N=10 sweep of {n_trials} trials, {launcher}: "
            "2 workers vs 1",
            "measured": f"{3600 * n_trials / two['wall']:.0f} vs "
            f"{3600 * n_trials / one['wall']:.0f} trials/hour; trial "
            f"{two['trial']:.1f} s vs {one['trial']:.1f} s inside its run; overhead per "
            f"trial {overhead[2]:.1f} vs {overhead[1]:.1f} worker-s; outside the trials, 2 "
            f"vs 1 workers: launch to first trial {two['start']:.1f} vs {one['start']:.1f} s, "
            f"between batches {two['gaps']:.1f} vs {one['gaps']:.1f} s in all, waiting for a "
            f"batch's slowest trial {two['wait']:.1f} worker-s, last trial to exit "
            f"{two['end']:.1f} vs {one['end']:.1f} s; load {load:.1f} at start, "
            f"{os.getloadavg()[0]:.1f} at end",
            "ratio": ratio,
            "target": ">= 1.8x",
            "met": ratio >= 1.8,
        }
    )
    return rows


REFUSED = ["-m", "adapt.train", "algorithm.bach_size=10"]
RUN_100 = ["-m", "adapt.train", "env=deepsea", "n=4", "total_timesteps=100", "progress=false"]
BARE = ["-c", "import torch, mlflow, hydra, gymnasium, optuna"]
STARTUP = [  # (label, arguments of python, expected exit code)
    ("a refused command (`python -m adapt.train algorithm.bach_size=10`, exit 2)", REFUSED, 2),
    ("a 100-step run (`python -m adapt.train env=deepsea n=4 total_timesteps=100`)", RUN_100, 0),
    ('the bare imports (`python -c "import torch, mlflow, hydra, gymnasium, optuna"`)', BARE, 0),
]


def _process_time(args: list[str], returncode: int, home: str) -> float:
    """Wall time of one whole ``python`` process (start, imports, work, exit)."""
    env = {**os.environ, "ADAPT_HOME": home, "MLFLOW_DISABLE_TELEMETRY": "true"}
    start = time.perf_counter()
    done = subprocess.run([sys.executable, *args], env=env, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    if done.returncode != returncode:
        raise RuntimeError(
            f"python {' '.join(args)}: exit {done.returncode}, expected {returncode}: "
            f"{done.stderr[-500:]}"
        )
    return elapsed


def bench_m(repeats: int = 5) -> list[dict]:
    """(m) start-up (issue 32): whole-process wall time of a refused command and of a 100-step
    run against the bare imports of the stack; medians of ``repeats`` fresh processes each,
    interleaved, in one MLflow store that a first (unmeasured) run creates."""
    times: dict[str, list[float]] = {label: [] for label, _, _ in STARTUP}
    with tempfile.TemporaryDirectory() as home:
        _process_time(RUN_100, 0, home)
        for _ in range(repeats):
            for label, args, code in STARTUP:
                times[label].append(_process_time(args, code, home))
    medians = {label: float(np.median(values)) for label, values in times.items()}
    bare = medians[STARTUP[2][0]]
    load = "/".join(f"{x:.1f}" for x in os.getloadavg()[:2])
    rows = []
    for label, seconds in medians.items():
        spread = f"{min(times[label]):.1f}–{max(times[label]):.1f} s"
        rows.append(
            {
                "benchmark": f"(m) start-up, whole process: {label}",
                "measured": f"{seconds:.1f} s median of {repeats} ({spread}); "
                f"{seconds / bare:.2f}x the bare imports; load {load}",
                "ratio": seconds,
                "target": "< the bare imports" if label == STARTUP[0][0] else "measured",
                "met": seconds < bare if label == STARTUP[0][0] else True,
            }
        )
    return rows


BENCHMARKS = {
    "a": bench_a,
    "b": bench_b,
    "c": bench_c,
    "d": bench_d,
    "e": bench_e,
    "f": bench_f,
    "g": bench_g,
    "h": overhead.bench_h,
    "i": overhead.bench_i,
    "j": overhead.bench_j,
    "k": partial(bench_sweep_workers, "k", "joblib"),
    "l": partial(bench_sweep_workers, "l", "ray"),
    "m": bench_m,
}


def machine() -> str:
    return (
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"torch {torch.__version__} with {torch.get_num_threads()} thread(s), "
        f"Python {platform.python_version()}"
    )


def merge_rows(previous: str, new_rows: dict[str, list[str]]) -> str:
    """Table rows of the results file: every row of the benchmarks run now, and the previous
    rows of the benchmarks not run this time, in letter order (one letter can have several rows).
    """
    rows = {key: list(lines) for key, lines in new_rows.items()}
    for line in previous.splitlines(keepends=True):
        if line.startswith("| (") and line[2:5] not in new_rows:
            rows.setdefault(line[2:5], []).append(line)
    return "".join(sum((rows[key] for key in sorted(rows)), []))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--only", default="".join(BENCHMARKS), help="letters of the benchmarks to run, e.g. abc"
    )
    parser.add_argument(
        "--base", default=overhead.BASE, help="(h): the commit before the cuts, to compare with"
    )
    args = parser.parse_args()
    overhead.BASE = args.base
    os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")
    torch.set_num_threads(1)
    rows = []
    for letter in args.only.replace(",", ""):
        print(f"running ({letter}) …", file=sys.stderr, flush=True)
        rows += BENCHMARKS[letter]()
    header = "| benchmark | measured | ratio / value | target | met |\n|---|---|---|---|---|\n"
    lines = {r["benchmark"][:3]: [] for r in rows}
    for r in rows:
        lines[r["benchmark"][:3]].append(
            f"| {r['benchmark']} | {r['measured']} | {r['ratio']:.3g} | {r['target']} | "
            f"{'yes' if r['met'] else 'NO'} | {time.strftime('%Y-%m-%d %H:%M')} |\n"
        )
    print(header + "".join(sum(lines.values(), [])))
    body = merge_rows(RESULTS.read_text() if RESULTS.exists() else "", lines)
    RESULTS.write_text(
        f"# Benchmarks\n\nMachine: {machine()}.\nCommand: `python -m benchmarks` (each row: "
        "the run it was measured in).\n\n"
        "| benchmark | measured | ratio / value | target | met | measured at |\n"
        f"|---|---|---|---|---|---|\n{body}"
    )


if __name__ == "__main__":
    main()
