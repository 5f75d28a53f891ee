# @package _global_
total_timesteps: 75000
names:
  env: taxi
  env_title: Taxi
env:
  _target_: gymnasium.make
  id: Taxi-v4
