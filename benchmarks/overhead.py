"""Where a run's wall time goes (issue 15), per run kind, before and after the overhead cuts.

Each run kind is one representative job of a full-profile group (its config composed as the
pipeline composes it; the SB3 kinds at a fifth of their budget, their cost being linear in the
steps), trained with ``time.perf_counter`` sections wrapped around the public entry points of
each part: MLflow writes (``TrackedRun``), the learning-curve artifact (matplotlib), building
the run (``instantiate``), the optimal return (dynamic programming), greedy evaluation (the
greedy table, the sampled episodes, the exact return), collection (our collectors; SB3's
``collect_rollouts``), model fitting, epochs (one Adam step on J; REINFORCE's per-episode
update) and SB3's gradient steps (``train``). Sections are exclusive: time spent in a nested
section (an evaluation inside SB3's rollout callback) is counted there only.

Every kind runs in a fresh interpreter (its start and imports are measured: ``process start
+ imports``) with a fresh MLflow store, after one small warm-up run that pays the once-per-
process costs (store schema, lazy imports: ``first run extra``), once on the code *before* the
cuts (a detached git worktree of ``--base``) and once on the committed code (one of ``HEAD``),
one after the other, so both see the same load. The two runs' evaluation histories are
compared: the cuts must not change a number.

This file runs as a script in the worker processes (``python benchmarks/overhead.py worker
...``) so that the base tree's ``adapt`` is imported there, never this tree's.
"""

from __future__ import annotations

import functools
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: the last commit of main before issue 15's cuts (``python -m benchmarks --base`` overrides)
BASE = "e21b9bf"


def load() -> str:
    """The 1-minute load average (``uptime``'s first number) as text."""
    return f"{os.getloadavg()[0]:.1f}"


class Sections:
    """Exclusive wall time per section of wrapped callables (``time.perf_counter``)."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)
        self._stack: list[float] = []

    def wrap(self, owner: object, name: str, section: str) -> None:
        if isinstance(owner, type) and name not in owner.__dict__:
            return  # not defined by this class (e.g. the base tree's)
        original = getattr(owner, name, None)
        if original is None:
            return

        @functools.wraps(original)
        def timed(*args, **kwargs):
            start = time.perf_counter()
            self._stack.append(0.0)
            try:
                return original(*args, **kwargs)
            finally:
                elapsed = time.perf_counter() - start
                inner = self._stack.pop()
                self.seconds[section] += elapsed - inner
                if self._stack:
                    self._stack[-1] += elapsed

        setattr(owner, name, timed)


def _instrument(sections: Sections) -> None:
    import stable_baselines3
    from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

    import adapt.run.build
    from adapt.core import data, evaluation
    from adapt.core.algorithms.adapt import ADAPT
    from adapt.core.algorithms.base import ModelBasedPolicyGradient
    from adapt.core.algorithms.counting import Counting
    from adapt.core.algorithms.reinforce import Reinforce
    from adapt.run import tracking

    sections.wrap(tracking.TrackedRun, "__init__", "mlflow: create run + params")
    sections.wrap(tracking.TrackedRun, "flush", "mlflow: metrics")
    sections.wrap(tracking.TrackedRun, "log_artifact", "mlflow: artifacts")
    for method in ("set_tags", "end"):
        sections.wrap(tracking.TrackedRun, method, "mlflow: tags, end")
    sections.wrap(adapt.run.build, "write_learning_curve", "learning-curve PNG+CSV")
    sections.wrap(adapt.run.build, "instantiate", "build env/agent")
    sections.wrap(evaluation.Evaluator, "__init__", "optimal return (DP)")
    sections.wrap(evaluation.Evaluator, "__call__", "evaluation: greedy table")
    sections.wrap(evaluation.Evaluator, "sampled_return", "evaluation: episodes")
    sections.wrap(evaluation.Evaluator, "_episodes", "evaluation: episodes")
    sections.wrap(evaluation, "policy_return", "evaluation: exact return")
    for collector in (data.RolloutCollector, data.TabularVectorCollector):
        sections.wrap(collector, "collect", "collection")
    sections.wrap(OnPolicyAlgorithm, "collect_rollouts", "collection")
    for cls in (ADAPT, Counting):
        sections.wrap(cls, "fit", "model fit")
    sections.wrap(ModelBasedPolicyGradient, "_ascend", "epochs")
    sections.wrap(Reinforce, "update", "epochs")
    for cls in (stable_baselines3.PPO, stable_baselines3.A2C):
        sections.wrap(cls, "train", "SB3 gradient steps")


@dataclass(frozen=True)
class RunKind:
    """A kind of job, run from the preset that declares it (its ``pipeline.benchmark_kinds``)."""

    name: str
    kind: str
    overrides: tuple[str, ...]

    @property
    def group(self) -> str:
        return benchmark_groups()[self.kind]


@functools.cache
def benchmark_groups() -> dict[str, str]:
    """kind → the run group whose preset declares it (results/index.yaml)."""
    from pipelines.index import load_index

    return load_index()["benchmark_kinds"]


DEEP_SEA = ("protocol=text", "seed=0")
FIFTH = "total_timesteps=20000"
#: one representative job per kind of a full-profile group (its preset's sweeps)
RUN_KINDS = (
    RunKind(
        "ADAPT one-hot online, Deep Sea N=10, 100k steps",
        "deep-sea-comparison",
        (
            "algorithm=adapt",
            "algorithm.objective=consistent",
            "optimizer.lr=0.0015",
            "algorithm.batch_size=4000",
            "algorithm.epochs=62",
            *DEEP_SEA,
        ),
    ),
    RunKind(
        "Counting online, Deep Sea N=10, 100k steps",
        "deep-sea-comparison",
        (
            "algorithm=counting",
            "optimizer.lr=0.0015",
            "algorithm.batch_size=4000",
            "algorithm.epochs=62",
            *DEEP_SEA,
        ),
    ),
    RunKind(
        "REINFORCE, Deep Sea N=10, 100k steps",
        "deep-sea-comparison",
        ("algorithm=reinforce", "optimizer.lr=0.0015", *DEEP_SEA),
    ),
    RunKind(
        "PPO, Deep Sea N=10, 20k of its 100k steps",
        "deep-sea-comparison",
        ("algorithm=ppo", FIFTH, *DEEP_SEA),
    ),
    RunKind(
        "A2C, Deep Sea N=10, 20k of its 100k steps",
        "deep-sea-comparison",
        ("algorithm=a2c", FIFTH, *DEEP_SEA),
    ),
    RunKind(
        "ADAPT one-hot exploitation-only, CliffWalking 20k steps, 1,000 epochs",
        "one-hot-offline-adapt",
        ("algorithm=adapt", "algorithm.objective=consistent", "optimizer.lr=0.01", "seed=0"),
    ),
    RunKind(
        "Counting exploitation-only, Taxi 75k steps, 1,000 epochs",
        "one-hot-offline-counting",
        ("algorithm=counting", "optimizer.lr=0.01", "seed=0"),
    ),
    RunKind(
        "ADAPT RFF exploitation-only, Temperature 10k steps, 100 epochs",
        "rff-offline",
        (
            "algorithm=adapt",
            "features.kernel=gaussian",
            "features.sine=true",
            "algorithm.objective=consistent",
            "seed=0",
        ),
    ),
    RunKind(
        "ADAPT RFF online, Temperature 20k steps",
        "rff-online",
        (
            "algorithm=adapt",
            "algorithm.objective=consistent",
            "optimizer.lr=0.01",
            "algorithm.batch_size=4000",
            "algorithm.epochs=45",
            "seed=0",
        ),
    ),
    RunKind(
        "PPO, River Swim, 40k of its 200k steps",
        "river-swim",
        ("algorithm=ppo", "total_timesteps=40000", "seed=0"),
    ),
)
WARM_UP = RunKind(
    "warm-up",
    "deep-sea-comparison",
    ("algorithm=counting", "total_timesteps=400", "algorithm.batch_size=200", "seed=1"),
)


# --- the worker (a fresh interpreter on one source tree) --------------------------------------


def _compose(group: str, overrides: tuple[str, ...]):
    from hydra import compose, initialize_config_dir

    from adapt.run.config import CONF_DIR

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose("train", overrides=[f"experiment={group}", *overrides, "progress=false"])


def _timed_run(kind: RunKind, sections: Sections | None = None) -> dict:
    from adapt.run import cli as train

    start = time.perf_counter()
    cfg = _compose(kind.group, kind.overrides)
    composed = time.perf_counter() - start
    before = dict(sections.seconds) if sections else {}
    start = time.perf_counter()
    _, history, _ = train.run_tracked(cfg)
    total = time.perf_counter() - start
    parts = {"compose config": composed}
    if sections:
        parts.update({k: v - before.get(k, 0.0) for k, v in sections.seconds.items()})
        parts["other (tags, validation, callbacks)"] = total + composed - sum(parts.values())
    return {"total": total + composed, "parts": parts, "history": history}


def worker(started: float, kind_index: int) -> dict:
    """Run the warm-up and kind ``kind_index`` in this process (fresh MLflow store)."""
    import stable_baselines3  # noqa: F401

    import adapt.train

    startup = time.time() - started  # interpreter start + imports (wall clock since spawn)
    os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")
    with tempfile.TemporaryDirectory() as folder:
        os.environ["MLFLOW_TRACKING_URI"] = f"sqlite:///{folder}/mlflow.db"
        warm = _timed_run(WARM_UP)
        again = _timed_run(WARM_UP)
        sections = Sections()
        _instrument(sections)
        load_before = load()
        result = _timed_run(RUN_KINDS[kind_index], sections)
    return {
        "adapt": str(Path(adapt.run.cli.__file__).resolve().parents[1]),
        "startup": startup,
        "first_run_extra": warm["total"] - again["total"],
        "load": f"{load_before}/{load()}",
        **result,
    }


@contextmanager
def temporary_store() -> Iterator[str]:
    """A fresh SQLite MLflow store for the block (``MLFLOW_TRACKING_URI``)."""
    previous = os.environ.get("MLFLOW_TRACKING_URI")
    with tempfile.TemporaryDirectory() as folder:
        os.environ["MLFLOW_TRACKING_URI"] = f"sqlite:///{folder}/mlflow.db"
        try:
            yield folder
        finally:
            if previous is None:
                os.environ.pop("MLFLOW_TRACKING_URI", None)
            else:
                os.environ["MLFLOW_TRACKING_URI"] = previous


# --- the driver ------------------------------------------------------------------------------


@contextmanager
def source_tree(commit: str) -> Iterator[Path]:
    """A detached git worktree of ``commit`` for the block (removed afterwards)."""
    folder = Path(tempfile.mkdtemp(prefix="adapt-base-"))
    tree = folder / "tree"
    subprocess.run(
        ["git", "worktree", "add", "--detach", str(tree), commit],
        cwd=ROOT,
        check=True,
        capture_output=True,
    )
    try:
        yield tree
    finally:
        subprocess.run(
            ["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT, capture_output=True
        )
        os.rmdir(folder)


def run_worker(tree: Path, kind_index: int, script_dir: Path) -> dict:
    """:func:`worker` (this file, from ``script_dir``) in a fresh interpreter importing
    ``adapt`` from ``tree``."""
    env = {**os.environ, "PYTHONPATH": str(tree), "MLFLOW_DISABLE_TELEMETRY": "true"}
    code = (
        "import sys, json; sys.path.insert(0, sys.argv[1]); "
        "import overhead; print('RESULT ' + json.dumps(overhead.worker(float(sys.argv[2]), "
        "int(sys.argv[3]))))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, str(script_dir), repr(time.time()), str(kind_index)],
        cwd=tree,
        env=env,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return json.loads(out.split("RESULT ", 1)[1])


def format_parts(parts: dict[str, float], total: float) -> str:
    ordered = sorted(parts.items(), key=lambda item: -item[1])
    return ", ".join(
        f"{name} {seconds:.2f} s ({100 * seconds / total:.0f}%)"
        for name, seconds in ordered
        if seconds >= 0.01
    )


def same_numbers(a: list[dict], b: list[dict]) -> bool:
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def bench_h(base: str | None = None, kinds: tuple[int, ...] | None = None) -> list[dict]:
    """(h) where a run's wall time goes, per run kind: before (``base``) and after the cuts."""
    base = base or BASE
    rows = []
    indices = kinds if kinds is not None else tuple(range(len(RUN_KINDS)))
    dirty = subprocess.run(
        ["git", "status", "--porcelain", "--untracked-files=no", "adapt", "pyproject.toml"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    if dirty:
        print(
            "  (h) note: uncommitted changes under adapt/ are not measured (HEAD is)",
            file=sys.stderr,
        )
    with source_tree(base) as before_tree, source_tree("HEAD") as after_tree:
        for index in indices:
            kind = RUN_KINDS[index]
            print(f"  (h) {kind.name} …", file=sys.stderr, flush=True)
            script_dir = after_tree / "benchmarks"  # the committed benchmark, not edits since
            before = run_worker(before_tree, index, script_dir)
            after = run_worker(after_tree, index, script_dir)
            for tree, result in ((before_tree, before), (after_tree, after)):
                if Path(result["adapt"]) != tree.resolve():
                    raise RuntimeError(f"worker imported adapt from {result['adapt']}, not {tree}")
            same = same_numbers(before["history"], after["history"])
            for label, result in (("before", before), ("after", after)):
                rows.append(
                    {
                        "benchmark": f"(h) {kind.name}, {label}",
                        "measured": f"{result['total']:.2f} s: "
                        + format_parts(result["parts"], result["total"])
                        + f"; process start + imports {result['startup']:.1f} s, first run "
                        f"extra {result['first_run_extra']:.1f} s; load {result['load']}",
                        "ratio": result["total"],
                        "target": f"same numbers: {'yes' if same else 'NO'}"
                        if label == "after"
                        else f"base {base}",
                        "met": same,
                    }
                )
            rows[-1]["ratio"] = before["total"] / after["total"]
            rows[-1]["measured"] += f" (speed-up {before['total'] / after['total']:.2f}x)"
    return rows


if __name__ == "__main__" and sys.argv[1:2] == ["worker"]:
    print("RESULT " + json.dumps(worker(float(sys.argv[2]), int(sys.argv[3]))))


# --- (i) exports: one query per run and metric vs one artifact per run --------------------------

#: a Deep Sea group's runs as they log (the N = 10 comparison, 120 runs): (label, runs,
#: objective points, checkpoints); exploitation-only groups log ~1,000 objective points and
#: 1,000 checkpoints
GROUP_RUNS = (
    ("adapt-consistent", 40, 1550, 25),
    ("counting", 20, 1550, 25),
    ("reinforce", 20, 10000, 50),
    ("ppo", 40, 0, 50),
)


def _synthetic_group(experiment: str) -> None:
    """Runs logging the metric volumes of :data:`GROUP_RUNS` through ``TrackedRun``."""
    import numpy as np

    from adapt.run.tracking import TrackedRun

    rng = np.random.default_rng(0)
    for label, count, objective_points, checkpoints in GROUP_RUNS:
        for seed in range(count):
            params = {"seed": str(seed), "algorithm.objective": "consistent", "env.id": "x"}
            tags = {"algorithm": label.split("-")[0], "label": label}
            with TrackedRun(experiment, f"{label}/{seed}", tags=tags, params=params) as run:
                run.log_metric("eval/optimal_return", 0.99, 0)
                for epoch in range(objective_points):
                    run.log_metric("train/objective", rng.random(), epoch)
                for k in range(checkpoints + 1):
                    step = k * 2000
                    for key in ("eval/return", "eval/exact_return", "train/episode_return"):
                        run.log_metric(key, rng.random(), step)
                    run.log_metric("time/steps_per_second", 1000.0, step)


def bench_i() -> list[dict]:
    """(i) export of a Deep Sea group's 120 runs: metric histories vs ``metrics.csv``."""
    from adapt.run.tracking import client, experiment_runs, metric_histories, run_series
    from pipelines.export import HISTORY_KEYS, curves_table

    with temporary_store():
        _synthetic_group("export")
        mlflow_client = client()
        load_before = load()
        start = time.perf_counter()
        records = experiment_runs("export", mlflow_client)
        query = time.perf_counter() - start
        start = time.perf_counter()
        old = {
            r["run_id"]: metric_histories(r["run_id"], HISTORY_KEYS, mlflow_client) for r in records
        }
        per_metric = time.perf_counter() - start
        start = time.perf_counter()
        new = {r["run_id"]: run_series(r, HISTORY_KEYS, mlflow_client) for r in records}
        per_run = time.perf_counter() - start
        same = curves_table("export", records, old).equals(curves_table("export", records, new))
    return [
        {
            "benchmark": f"(i) export of {len(records)} runs (a Deep Sea group's metric volumes): "
            f"{len(HISTORY_KEYS)} metric-history queries per run vs one metrics.csv per run",
            "measured": f"{per_metric:.1f} s vs {per_run:.1f} s (+ {query:.1f} s for the "
            f"group's runs, one search); same curves table: {'yes' if same else 'NO'}; "
            f"load {load_before}/{load()}",
            "ratio": per_metric / per_run,
            "target": "exports <= 2 min in all",
            "met": same,
        }
    ]


# --- (j) the full profile's run stages, estimated from (h)'s per-run costs ------------------------


def _measured(results: str) -> dict[str, dict[str, float]]:
    """(h)'s rows of ``results.md``: kind → {before, after (seconds), startup, first}."""
    import re

    found: dict[str, dict[str, float]] = {}
    for line in results.splitlines():
        match = re.match(
            r"\| \(h\) (.+), (before|after) \| ([\d.]+) s: .*process start \+ "
            r"imports ([\d.]+) s, first run extra ([\d.-]+) s",
            line,
        )
        if match:
            kind, when, total, startup, first = match.groups()
            kind = re.sub(r" \(\w+\)$", "", kind)  # rows measured before kinds named no group
            found.setdefault(kind, {})[when] = float(total)
            found[kind][f"startup_{when}"] = float(startup) + max(float(first), 0.0)
    return found


def _cost(params: dict[str, str], kinds: dict[str, dict[str, float]], when: str) -> float:
    """One job's seconds from the measured kind it scales from (``RUN_KINDS``' names):
    SB3 and REINFORCE by env steps, online ADAPT/Counting by epochs (batches × epochs),
    exploitation-only runs per run (the CliffWalking run for FrozenLake and CliffWalking, the
    Taxi run for Taxi), RFF runs per run."""
    names = [k.name for k in RUN_KINDS]
    target = params["algorithm._target_"].rsplit(".", 1)[-1]
    steps = float(params["total_timesteps"])
    env = params["env.id"]
    if target == "StableBaselinesAgent":
        algorithm = params["algorithm.algorithm_class"].rsplit(".", 1)[-1]
        deep_sea = kinds[names[3] if algorithm == "PPO" else names[4]][when] / 20_000
        if env == "adapt/RiverSwim-v0":
            return (
                deep_sea * kinds[names[9]][when] / 40_000 / (kinds[names[3]][when] / 20_000) * steps
            )
        return deep_sea * steps
    if target == "Reinforce":
        return kinds[names[2]][when] / 100_000 * steps
    rff = params.get("features._target_", "").endswith("RandomFourierFeatures")
    if params.get("algorithm.offline") == "True":
        if rff:
            return kinds[names[7]][when]
        return kinds[names[6] if env == "Taxi-v4" else names[5]][when]
    if rff:
        return kinds[names[8]][when]
    epochs = float(params["algorithm.epochs"]) * -(-steps // float(params["algorithm.batch_size"]))
    kind = names[0] if target == "ADAPT" else names[1]
    return kinds[kind][when] / (25 * 62) * epochs


def bench_j(results: Path | None = None) -> list[dict]:
    """(j) the full profile's run stages on 2 cores, before and after, from (h)'s costs."""
    from pipelines.index import load_index
    from pipelines.run import plan_commands
    from pipelines.spec import GroupSpec

    kinds = _measured((results or ROOT / "benchmarks" / "results.md").read_text())
    rows, totals = [], {"before": 0.0, "after": 0.0}
    for group in load_index()["table_groups"]:  # the thesis' run groups
        spec = GroupSpec.load(group, "full")
        commands = len(plan_commands(spec, spec.jobs, 2))
        seconds = {}
        for when in totals:
            startup = max(k[f"startup_{when}"] for k in kinds.values())
            work = sum(_cost(job.params, kinds, when) for job in spec.jobs)
            seconds[when] = (work + commands * startup) / 2  # 2 commands side by side
            totals[when] += seconds[when]
        rows.append(
            {
                "benchmark": f"(j) run@{group}: {len(spec.jobs)} runs in {commands} commands, "
                "estimated on 2 cores",
                "measured": f"{seconds['before'] / 60:.1f} min before, "
                f"{seconds['after'] / 60:.1f} min after",
                "ratio": seconds["before"] / seconds["after"],
                "target": "estimate",
                "met": True,
            }
        )
    rows.append(
        {
            "benchmark": "(j) all 19 run stages, estimated on 2 cores (at (h)'s load)",
            "measured": f"{totals['before'] / 3600:.2f} h before, {totals['after'] / 3600:.2f} h "
            "after",
            "ratio": totals["before"] / totals["after"],
            "target": "<= 3 h with the studies",
            "met": totals["after"] <= 3 * 3600,
        }
    )
    return rows
