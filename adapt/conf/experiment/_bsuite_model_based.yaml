# @package _global_
# bsuite's deep_sea experiment (issue 14, beyond the thesis): sizes N = 10, 12, ..., 50,
# mapping_seed 42, 10,000 episodes, 5 seeds; scored by bsuite's own analysis
# (bsuite.experiments.deep_sea.analysis.score / find_solution) in pipelines/bsuite.py from every
# run's episodes.csv artifact (pipelines/episodes.py). The ADAPT-family explorers by default
# (Counting, exploration=bonus). Shared by the run groups of the ADAPT family on bsuite's sweep
# (the bsuite presets that extend it: Counting-bonus with natural steps or Adam,
# ADAPT-bonus, ADAPT-bonus with natural steps after every episode (phase 6 of the scan),
# Counting and ADAPT without exploration, N = 100); PPO's: _bsuite.yaml. Add
# hydra/launcher=joblib hydra.launcher.n_jobs=2 for two workers. rlberry's UCBVI and PSRL:
# pipelines/rlberry_peers.py, in a venv of their own (README there).
# Batches of 10 episodes, 10 epochs of Adam (lr 0.3, eps 1e-30: a step of ~lr on every logit
# whose gradient is not exactly 0, however rarely the policy visits its state) from a fresh
# optimizer state every batch: the settings of the scan in benchmarks/exploration.md (sizes 15,
# 25, 41 and, in its first phases, 12 -- the only one among bsuite's scored sizes; the tests use 8).
# algorithm.natural_step=10 replaces the Adam steps by natural policy gradient steps (phase 5 of
# the scan: every stalled run of the Adam sweep solves).
defaults:
  - _bsuite
  - override /algorithm: counting
  - override /exploration: bonus
  - override /features: onehot
  - override /optimizer: adam

algorithm:
  batch_size: ${adapt.mul:${n},10}
  epochs: 10
  reset_optimizer: true
optimizer:
  lr: 0.3
  eps: 1.0e-30

