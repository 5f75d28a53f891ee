# @package _global_
# bsuite's deep_sea_stochastic experiment (issue 33): the Deep Sea of bsuite's deep_sea preset with
# env.deterministic=false -- a right move fails with probability 1/N, N(0, 1) reward noise in the
# bottom row's two end cells -- on the same sweep (N = 10, 12, ..., 50, mapping_seed 42, 10,000
# episodes, 5 seeds), run by the explorer that solves the deterministic sweep (Counting with the
# count bonus and natural steps, eta = 10). bsuite's bad episodes (a left move on the diagonal)
# are reported by the env (info["bad_episode"]: noisy returns cannot tell them) into every run's
# episodes.csv (column bad); a run stops once deep_sea_stochastic's criterion is met (running bad
# fraction below 0.8 at an episode >= 100: bsuite.experiments.deep_sea_stochastic.analysis), which
# scores the group's episode table:
#   python -m adapt.train --multirun experiment=bsuite_deep_sea_stochastic
#   python -m pipelines.episodes bsuite_deep_sea_stochastic
#   python -m pipelines.bsuite results/episodes/bsuite_deep_sea_stochastic.csv.gz \
#       --analysis bsuite.experiments.deep_sea_stochastic.analysis --out results/bsuite_stochastic
defaults:
  - _bsuite_model_based

experiment_name: bsuite_deep_sea_stochastic

env:
  deterministic: false
algorithm:
  natural_step: 10
eval:
  stop_when:
    threshold: 0.8       # deep_sea_stochastic's find_solution: thresh=0.8 ...
    min_episode: 100     # ... on the episodes >= 100
    from_returns: false  # the env's flags, never the (noisy) returns
