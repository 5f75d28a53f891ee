# Golden run counting_bonus_natural_bsuite (pipelines/goldens.py): the run of results/bsuite_deep_sea_counting_bonus/curves.csv.gz where the columns equal `where`,
# re-run for its first `checkpoints` evaluation points. Written by `python -m pipelines.goldens record`.
group: bsuite_deep_sea_counting_bonus
where:
  label: counting-bonus-natural
  n: '10'
  seed: '0'
checkpoints: 3
results_version: '1'
values:
  eval/exact_return:
    0: -0.005
    100: -0.005
    200: -0.008
  eval/optimal_return:
    0: 0.99
  eval/return:
    0: -0.005
    100: -0.005
    200: -0.008
  train/episode_return:
    100: -0.004700000000000001
    200: -0.005599999999999999
  train/objective:
    0: 0.3813001818882794
    1: 0.4900691576280489
    2: 0.49042722548658696
    3: 0.49054982651461876
    4: 0.49066540924330504
    5: 0.49077571018125454
    6: 0.4908810366287091
    7: 0.4909816752378954
    8: 0.4910779001904893
    9: 0.49116997245243055
    10: 0.17881174434684702
    11: 0.47334621360844853
    12: 0.4845466611675917
    13: 0.48466597776620257
    14: 0.4847451511651747
    15: 0.48481877576067467
    16: 0.4848874731991165
    17: 0.484951616442583
    18: 0.4850115532079571
    19: 0.4850676078177523
config:
  seed: 0
  n: 10
  env_sized: true
  names:
    size: N
    objective: null
    env: deepsea
    env_title: Deep Sea
    exploration: bonus
    algorithm: counting
    algorithm_title: Counting
    features: onehot
    optimizer: adam
  total_timesteps: 100000
  experiment_name: bsuite_deep_sea_counting_bonus
  threads: 1
  progress: false
  eval:
    every: 1000
    episodes: 1
    max_steps: 500
    every_epochs: 10
    seed: 1000000
    stop_when:
      _target_: adapt.core.envs.deepsea.BsuiteSolved
  env:
    _target_: gymnasium.make
    id: adapt/DeepSea-v0
    size: 10
    randomize_actions: true
    mapping_seed: 42
    move_cost: 0.01
  algorithm:
    exploration:
      _target_: adapt.core.exploration.Bonus
      scale: 0.005
    _target_: adapt.core.algorithms.counting.Counting
    batch_size: 100
    epochs: 10
    gamma: 0.99
    temperature: 1.0
    pseudo_count: 0.0
    perfect_model: false
    natural_step: 10
    offline: false
    n_envs: 64
    pseudo_count_per_batch: false
    max_episode_steps: null
    absorbing_terminal: true
    reset_optimizer: true
  features:
    _target_: adapt.core.features.onehot.OneHotFeatures
    dense: false
  optimizer:
    _target_: torch.optim.Adam
    _partial_: true
    lr: 0.3
    eps: 1.0e-30
  protocol:
    name: text
    title: text
    caption: text (bsuite Deep Sea, Algorithms 5/6)
