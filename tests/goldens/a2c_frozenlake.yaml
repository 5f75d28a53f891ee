# Golden run a2c_frozenlake (pipelines/goldens.py): the run of results/fig4_10/curves.csv.gz where the columns equal `where`,
# re-run for its first `checkpoints` evaluation points. Written by `python -m pipelines.goldens record`.
group: fig4_10
where:
  label: a2c
  seed: '0'
checkpoints: 6
results_version: '1'
values:
  eval/exact_return:
    0: 0.0
    500: 0.013793103445687757
    1000: 0.03819628646947397
    1500: 0.02703962703962703
    2000: 0.03150183150183152
    2500: 0.03150183150183152
  eval/optimal_return:
    0: 0.7441902878292697
  eval/return:
    0: 0.0
    500: 0.0
    1000: 0.0
    1500: 0.1
    2000: 0.0
    2500: 0.0
  train/episode_return:
    500: 0.0
    1000: 0.029850746268656716
    1500: 0.0847457627118644
    2000: 0.012987012987012988
    2500: 0.013888888888888888
config:
  seed: 0
  n: 4
  env_sized: true
  names:
    size: n
    objective: null
    env: frozenlake
    env_title: Frozen Lake
    algorithm: a2c
    algorithm_title: A2C
    features: onehot
    optimizer: adam
  total_timesteps: 10000
  experiment_name: fig4_10
  threads: 1
  progress: false
  eval:
    every: 500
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
    _target_: adapt.core.algorithms.sb3.StableBaselinesAgent
    algorithm_class: stable_baselines3.A2C
    eval_every: 500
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
