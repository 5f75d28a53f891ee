# Golden run rff_offline_consistent (pipelines/goldens.py): the run of results/fig4_35/curves.csv.gz where the columns equal `where`,
# re-run for its first `checkpoints` evaluation points. Written by `python -m pipelines.goldens record`.
group: fig4_35
where:
  label: adapt-consistent
  features.kernel: gaussian
  features.sine: 'True'
  seed: '0'
checkpoints: 4
results_version: '1'
values:
  eval/optimal_return:
    0: -12.6
  eval/return:
    0: -55.0
    1: -55.0
    2: -55.0
    3: -55.0
  train/episode_return:
    0: -78.4251968503937
  train/objective:
    0: -75.90809215917739
    1: -75.00654309662981
    2: -74.13105310932295
config:
  seed: 0
  n: null
  env_sized: false
  names:
    size: n
    objective: consistent
    env: temperature
    env_title: Temperature Control
    exploration: none
    algorithm: adapt
    algorithm_title: ADAPT
    features: rff
    optimizer: adam
  total_timesteps: 10000
  experiment_name: fig4_35
  threads: 1
  progress: false
  eval:
    every: 1000
    episodes: 10
    max_steps: 500
    every_epochs: 1
    seed: 1000000
    stop_when: null
  env:
    _target_: gymnasium.make
    id: adapt/TemperatureControl-v0
    low: 15.0
    high: 30.0
    target: 22.5
    tolerance: 0.5
    step_size: 0.25
  algorithm:
    exploration:
      _target_: adapt.core.exploration.NoExploration
    _target_: adapt.core.algorithms.adapt.ADAPT
    objective: consistent
    batch_size: 4000
    epochs: 100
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
    _target_: adapt.core.features.rff.RandomFourierFeatures
    num_features: 30
    kernel: gaussian
    sine: true
    bandwidth: 2.0
    seed: 0
    max_transitions: 100000
  optimizer:
    _target_: torch.optim.Adam
    _partial_: true
    lr: 0.01
  protocol:
    name: text
    title: text
    caption: text (bsuite Deep Sea, Algorithms 5/6)
