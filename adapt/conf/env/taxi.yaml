# @package _global_
total_timesteps: 75000
env:
  _target_: gymnasium.make
  id: Taxi-v4
