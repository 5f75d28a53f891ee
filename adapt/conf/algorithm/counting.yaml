# @package _global_
# Counting (thesis Algorithm 5, §3.1)
defaults:
  - /exploration: none   # exploration=none|bonus|posterior (adapt/exploration.py)
  - _self_
names:
  algorithm: counting
  algorithm_title: Counting
algorithm:
  _target_: adapt.algorithms.counting.Counting
  batch_size: 4000
  epochs: 62
  gamma: 0.99
  temperature: 1.0
  pseudo_count: 0.0       # 0: Algorithm 5's estimator; 1: the thesis code
  perfect_model: false    # true: optimise on the env's true model (§4.1)
  natural_step: null      # η: natural policy gradient steps, logits += η·A (issue 14); null: the optimizer
  offline: false
  n_envs: 64              # first round of episodes simulated side by side over the env table (1: env.step)
  pseudo_count_per_batch: false  # true: α once per batch, summed (the thesis code)
  max_episode_steps: null   # null: the env's time limit; 200: the thesis code's cap (truncation ignored)
  absorbing_terminal: true  # false: terminal steps continue in the model (the thesis code)
  reset_optimizer: false  # true: a fresh optimizer state every batch
