# Golden run counting_bonus_bsuite (pipelines/goldens.py): the run of results/bsuite_deep_sea_counting_bonus/curves.csv.gz where the columns equal `where`,
# re-run for its first `checkpoints` evaluation points. Written by `python -m pipelines.goldens record`.
group: bsuite_deep_sea_counting_bonus
where:
  label: counting-bonus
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
    200: -0.005399999999999999
  train/objective:
    0: 0.3813001818882794
    1: 0.4580431123771236
    2: 0.4841127287918622
    3: 0.49053711719743703
    4: 0.49228838652046164
    5: 0.49294483816541
    6: 0.493271879644681
    7: 0.49346465493966796
    8: 0.49358898329985024
    9: 0.4936735288042095
    10: 0.07187218889781434
    11: 0.11868185151967806
    12: 0.1893599086161062
    13: 0.2819780171283631
    14: 0.3790691375791312
    15: 0.4499248821857782
    16: 0.48032217801766575
    17: 0.4879321300870918
    18: 0.4895237698588637
    19: 0.48997575944801075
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
    natural_step: null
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
