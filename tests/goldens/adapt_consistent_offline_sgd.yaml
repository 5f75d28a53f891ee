# Golden run adapt_consistent_offline_sgd (pipelines/goldens.py): the run of results/fig4_01/curves.csv.gz where the columns equal `where`,
# re-run for its first `checkpoints` evaluation points. Written by `python -m pipelines.goldens record`.
group: fig4_01
where:
  label: adapt-consistent
  env.id: FrozenLake-v1
  optimizer._target_: torch.optim.SGD
  seed: '0'
checkpoints: 5
results_version: '1'
values:
  eval/exact_return:
    0: 0.0
    1: 0.32965171840053753
    2: 0.32965171840053753
    3: 0.32965171840053753
    4: 0.32965171840053753
  eval/optimal_return:
    0: 0.7441902878292697
  eval/return:
    0: 0.0
  train/episode_return:
    0: 0.013595166163141994
  train/objective:
    0: 0.009145266694933417
    1: 0.0091455694927166
    2: 0.009145872306455251
    3: 0.009146175136150528
config:
  seed: 0
  n: 4
  env_sized: true
  names:
    size: n
    objective: consistent
    env: frozenlake
    env_title: Frozen Lake
    exploration: none
    algorithm: adapt
    algorithm_title: ADAPT
    features: onehot
    optimizer: sgd
  total_timesteps: 5000
  experiment_name: fig4_01
  threads: 1
  progress: false
  eval:
    every: 1000
    episodes: 10
    max_steps: 500
    every_epochs: 10
    seed: 1000000
    stop_when: null
  env:
    _target_: gymnasium.make
    _convert_: all
    id: FrozenLake-v1
    desc:
    - SFFF
    - FHFH
    - FFFH
    - HFFG
    is_slippery: true
  algorithm:
    exploration:
      _target_: adapt.core.exploration.NoExploration
    _target_: adapt.core.algorithms.adapt.ADAPT
    objective: consistent
    batch_size: 4000
    epochs: 1000
    gamma: 0.99
    temperature: 1.0
    ridge: 0.01
    buffer_size: null
    offline: true
    n_envs: 64
    buffer_trim_excess: false
    max_episode_steps: null
    absorbing_terminal: true
    reset_optimizer: false
  features:
    _target_: adapt.core.features.onehot.OneHotFeatures
    dense: false
  optimizer:
    _target_: torch.optim.SGD
    _partial_: true
    lr: 0.01
  protocol:
    name: text
    title: text
    caption: text (bsuite Deep Sea, Algorithms 5/6)
