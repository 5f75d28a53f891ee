"""Why an exploring run stays unsolved (``benchmarks/exploration.md``, phase 4): train one
bsuite Deep Sea run of the explorer (``_bsuite_model_based.yaml``) in-process, built by
``adapt.run.build.build`` (no MLflow), then report the untried pairs among reachable states,
how likely the final policy reaches them, and the logit gaps.

    python -m benchmarks.stalled_run 14 1                     # N=14, seed 1 (Adam, chosen)
    python -m benchmarks.stalled_run 14 1 optimizer._target_=torch.optim.Rprop '~optimizer.eps'
"""

from __future__ import annotations

import sys

import numpy as np
from hydra import compose, initialize_config_dir

import adapt.core.envs  # noqa: F401  (registers the adapt/ envs)
from adapt.core.envs.deepsea import BsuiteSolved
from adapt.core.tabular import TabularModel
from adapt.run.build import build
from adapt.run.config import CONF_DIR


def main(argv: list[str]) -> None:
    size, seed, overrides = int(argv[0]), int(argv[1]), argv[2:]
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose(
            "train",
            overrides=[
                "experiment=_bsuite_model_based",
                "experiment_name=stalled_run",
                f"n={size}",
                f"seed={seed}",
                "eval.episodes=1",
                "progress=false",
                *overrides,
            ],
        )
    run = build(cfg)
    agent, env = run.agent, run.env
    solved = run.stop_when or BsuiteSolved()
    monitor = run.monitor(lambda *_: None)
    agent.learn(cfg.total_timesteps, callback=monitor)
    print(
        f"N={size} seed={seed}: {len(monitor.episode_returns)} episodes, "
        f"solved={solved(monitor.episode_returns)}"
    )

    states = size * size
    probs = agent.action_probabilities(np.arange(states))
    counts = agent.dataset.counts().n_sa.reshape(states, -1)
    visited = counts.sum(axis=1) > 0
    model = TabularModel.from_env(env)
    p = model.transition_matrix().toarray().reshape(states, -1, states)
    reach, d = np.zeros(states), model.initial.copy()
    for _ in range(size):  # P(the policy is in s at some step): one visit per episode at most
        reach += d
        d = np.einsum("s,sa,sat->t", d, probs, p)
    logits = np.log(np.clip(probs, 1e-300, None))
    gap = logits.max(axis=1) - logits.min(axis=1)
    print(
        f"visited states {int(visited.sum())} of {states}; logit gap at visited states: "
        f"median {np.median(gap[visited]):.0f}, max {gap[visited].max():.0f}"
    )
    for s, a in np.argwhere((counts == 0) & visited[:, None]):
        print(
            f"untried pair: row {s // size}, column {s % size}, action {a}: P(a|s) = "
            f"{probs[s, a]:.3g}, P(reach s) = {reach[s]:.3g}"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
