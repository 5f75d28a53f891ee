# @package _global_
# bsuite's deep_sea_stochastic experiment (issue 33), added to a deep_sea preset: Deep Sea with
# env.deterministic=false -- a right move fails with probability 1/N, N(0, 1) reward noise in the
# bottom row's two end cells -- on the same sweep (N = 10, 12, ..., 50, mapping_seed 42, 10,000
# episodes, 5 seeds). bsuite's bad episodes (a left move on the diagonal) are reported by the env
# (info["bad_episode"]: noisy returns cannot tell them) into every run's episodes.csv (column
# bad); a run stops once deep_sea_stochastic's criterion is met (running bad fraction below 0.8
# at an episode >= 100: bsuite.experiments.deep_sea_stochastic.analysis), which the bsuite stage
# scores the group's episode table with (pipeline.bsuite; results/bsuite/deep_sea_stochastic/).
env:
  deterministic: false
eval:
  stop_when:
    threshold: 0.8       # deep_sea_stochastic's find_solution: thresh=0.8 ...
    min_episode: 100     # ... on the episodes >= 100
    from_returns: false  # the env's flags, never the (noisy) returns

# How the DVC pipeline scores these groups (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  bsuite: deep_sea_stochastic
