# Golden run ppo_deepsea_thesis_code (pipelines/goldens.py): the run of results/fig4_27/curves.csv.gz where the columns equal `where`,
# re-run for its first `checkpoints` evaluation points. Written by `python -m pipelines.goldens record`.
group: fig4_27
where:
  label: ppo
  protocol.name: thesis_code
  seed: '0'
checkpoints: 5
results_version: '1'
values:
  eval/exact_return:
    0: -0.0044444444444444444
    1800: -0.0044444444444444444
    3600: -0.0044444444444444444
    5400: -0.0044444444444444444
    7200: 0.9911111111111115
  eval/optimal_return:
    0: 0.9911111111111115
  eval/return:
    0: -0.0044444444444444444
    1800: -0.0044444444444444444
    3600: -0.0044444444444444444
    5400: -0.0044444444444444444
    7200: 0.9911111111111112
  train/episode_return:
    1800: 3.465777777777716e-05
    3600: -0.004439413333333334
    5400: 0.013145751111111109
    7200: 0.04869636888888889
config:
  seed: 0
  n: 9
  env_sized: true
  names:
    size: N
    objective: null
    env: deepsea
    env_title: Deep Sea
    algorithm: ppo
    algorithm_title: PPO
    features: onehot
    optimizer: adam
  total_timesteps: 80000
  experiment_name: fig4_27
  threads: 1
  progress: false
  eval:
    every: 1800
    episodes: 10
    max_steps: 500
    every_epochs: 10
    seed: 1000000
    stop_when: null
  env:
    _target_: gymnasium.make
    id: adapt/DeepSeaThesisCode-v0
    size: 9
    randomize_actions: false
    mapping_seed: 42
    move_cost: 0.01
  algorithm:
    _target_: adapt.core.algorithms.sb3.StableBaselinesAgent
    algorithm_class: stable_baselines3.PPO
    eval_every: 1800
  features:
    _target_: adapt.core.features.onehot.OneHotFeatures
    dense: false
  optimizer:
    _target_: torch.optim.Adam
    _partial_: true
    lr: 0.01
  protocol:
    name: thesis_code
    title: thesis code
    caption: thesis code (its Deep Sea and algorithms)
