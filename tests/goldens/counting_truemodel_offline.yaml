# Golden run counting_truemodel_offline (pipelines/goldens.py): the run of results/fig4_02/curves.csv.gz where the columns equal `where`,
# re-run for its first `checkpoints` evaluation points. Written by `python -m pipelines.goldens record`.
group: fig4_02
where:
  label: counting-truemodel
  env.id: Taxi-v4
  seed: '0'
checkpoints: 5
results_version: '1'
values:
  eval/exact_return:
    0: -199.99999999999994
    1: 7.930000000000001
    2: 7.596666666666668
    3: 7.596666666666668
    4: 7.596666666666668
  eval/optimal_return:
    0: 7.930000000000001
  eval/return:
    0: -200.0
  train/episode_return:
    0: -773.35
  train/objective:
    0: -384.804036835817
    1: -380.0516471577158
    2: -375.2577670993365
    3: -370.41921070950656
config:
  seed: 0
  n: null
  env_sized: false
  names:
    size: n
    objective: null
    env: taxi
    env_title: Taxi
    exploration: none
    algorithm: counting
    algorithm_title: Counting
    features: onehot
    optimizer: adam
  total_timesteps: 75000
  experiment_name: fig4_02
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
    id: Taxi-v4
  algorithm:
    exploration:
      _target_: adapt.core.exploration.NoExploration
    _target_: adapt.core.algorithms.counting.Counting
    batch_size: 4000
    epochs: 1000
    gamma: 0.99
    temperature: 1.0
    pseudo_count: 0.0
    perfect_model: true
    natural_step: null
    offline: true
    n_envs: 64
    pseudo_count_per_batch: false
    max_episode_steps: null
    absorbing_terminal: true
    reset_optimizer: false
  features:
    _target_: adapt.core.features.onehot.OneHotFeatures
    dense: false
  optimizer:
    _target_: torch.optim.Adam
    _partial_: true
    lr: 0.01
  protocol:
    name: text
    title: text
    caption: text (bsuite Deep Sea, Algorithms 5/6)
