# @package _global_
total_timesteps: 20000
env:
  _target_: gymnasium.make
  id: CliffWalking-v1
