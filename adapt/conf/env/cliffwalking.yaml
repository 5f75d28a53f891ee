# @package _global_
total_timesteps: 20000
names:
  env: cliffwalking
  env_title: Cliff Walking
env:
  _target_: gymnasium.make
  id: CliffWalking-v1
