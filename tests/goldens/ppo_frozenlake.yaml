# Golden run ppo_frozenlake (pipelines/goldens.py): the run of results/fig4_10/curves.csv.gz where the columns equal `where`,
# re-run for its first `checkpoints` evaluation points. Written by `python -m pipelines.goldens record`.
group: fig4_10
where:
  label: ppo
  seed: '0'
checkpoints: 14
results_version: '1'
values:
  eval/exact_return:
    0: 0.0
    500: 0.0
    1000: 0.0
    1500: 0.0
    2000: 0.0
    2500: 0.05594405555403431
    3000: 0.05594405555403431
    3500: 0.05594405555403431
    4000: 0.05594405555403431
    4500: 0.0
    5000: 0.0
    5500: 0.0
    6000: 0.0
    6500: 0.0
  eval/optimal_return:
    0: 0.7441902878292697
  eval/return:
    0: 0.0
    500: 0.0
    1000: 0.0
    1500: 0.0
    2000: 0.0
    2500: 0.0
    3000: 0.0
    3500: 0.0
    4000: 0.0
    4500: 0.0
    5000: 0.0
    5500: 0.0
    6000: 0.0
    6500: 0.0
  train/episode_return:
    500: 0.015384615384615385
    1000: 0.016129032258064516
    1500: 0.0625
    2000: 0.015625
    2500: 0.014492753623188406
    3000: 0.0
    3500: 0.014925373134328358
    4000: 0.014084507042253521
    4500: 0.05
    5000: 0.014925373134328358
    5500: 0.017543859649122806
    6000: 0.0
    6500: 0.0
config:
  seed: 0
  n: 4
  env_sized: true
  names:
    size: n
    objective: null
    env: frozenlake
    env_title: Frozen Lake
    algorithm: ppo
    algorithm_title: PPO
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
    algorithm_class: stable_baselines3.PPO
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
