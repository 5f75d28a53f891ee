# @package _global_
# ADAPT (thesis Algorithm 6, §3.2.1)
defaults:
  - /exploration: none   # exploration=none|bonus|posterior (adapt/exploration.py)
  - _self_
names:
  algorithm: adapt
  algorithm_title: ADAPT
  objective: ${algorithm.objective}
algorithm:
  _target_: adapt.algorithms.adapt.ADAPT
  objective: consistent   # consistent | printed (the thesis' formula)
  batch_size: 4000
  epochs: 62
  gamma: 0.99
  temperature: 1.0
  ridge: 0.01
  buffer_size: null       # null: all data (Algorithm 6); 10000: the thesis code
  offline: false          # true: exploitation-only (§4.1), one dataset of total_timesteps steps
  n_envs: 64              # first round of episodes simulated side by side over the env table (1: env.step)
  buffer_trim_excess: false  # true: the thesis code's twice-trimmed deque (with buffer_size)
  max_episode_steps: null   # null: the env's time limit; 200: the thesis code's cap (truncation ignored)
  absorbing_terminal: true  # false: terminal steps continue in the model (the thesis code)
  reset_optimizer: false  # true: a fresh optimizer state every batch
