# @package _global_
# Shared by ADAPT and Counting (adapt/core/algorithms/base.py, ModelBasedPolicyGradient):
# batches of env steps, then epochs of policy optimisation on the fitted model.
defaults:
  - /exploration: none   # exploration=none|bonus|posterior (adapt/core/exploration.py)
algorithm:
  batch_size: 4000
  epochs: 62
  gamma: 0.99
  temperature: 1.0
  offline: false          # true: exploitation-only (§4.1), one dataset of total_timesteps steps
  n_envs: 64              # first round of episodes simulated side by side over the env table (1: env.step)
  max_episode_steps: null   # null: the env's time limit; 200: the thesis code's cap (truncation ignored)
  absorbing_terminal: true  # false: terminal steps continue in the model (the thesis code)
  reset_optimizer: false  # true: a fresh optimizer state every batch
