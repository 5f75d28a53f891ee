# Golden run adapt_bonus_bsuite (pipelines/goldens.py): the run of results/bsuite_deep_sea_adapt_bonus/curves.csv.gz where the columns equal `where`,
# re-run for its first `checkpoints` evaluation points. Written by `python -m pipelines.goldens record`.
group: bsuite_deep_sea_adapt_bonus
where:
  label: adapt-consistent-bonus
  n: '10'
  seed: '0'
checkpoints: 3
results_version: '1'
values:
  eval/exact_return:
    0: -0.005
    100: -0.005
    200: -0.005
  eval/optimal_return:
    0: 0.99
  eval/return:
    0: -0.005
    100: -0.005
    200: -0.005
  train/episode_return:
    100: -0.004700000000000001
    200: -0.005399999999999999
  train/objective:
    0: 0.37299483411830675
    1: 0.4498400318498549
    2: 0.47736252352373004
    3: 0.4850376530195212
    4: 0.4875852806036229
    5: 0.48872301735931994
    6: 0.4893406474418614
    7: 0.4897112946781102
    8: 0.48994671611011936
    9: 0.49010226642217536
    10: 0.06512582900754067
    11: 0.10755207333125331
    12: 0.1726794885098691
    13: 0.26039355090178123
    14: 0.3567565924252073
    15: 0.4329594980335789
    16: 0.46992509267941396
    17: 0.48072194077009756
    18: 0.4834910242920143
    19: 0.4844940589636574
config:
  seed: 0
  n: 10
  env_sized: true
  names:
    size: N
    objective: consistent
    env: deepsea
    env_title: Deep Sea
    exploration: bonus
    algorithm: adapt
    algorithm_title: ADAPT
    features: onehot
    optimizer: adam
  total_timesteps: 100000
  experiment_name: bsuite_deep_sea_adapt_bonus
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
    _target_: adapt.core.algorithms.adapt.ADAPT
    objective: consistent
    batch_size: 100
    epochs: 10
    gamma: 0.99
    temperature: 1.0
    ridge: 0.01
    buffer_size: null
    offline: false
    n_envs: 64
    buffer_trim_excess: false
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
