# @package _global_
# FrozenLake-v1, slippery; n is the map side (4: the standard 4x4 map)
n: 4
total_timesteps: 5000
names:
  env: frozenlake
  env_title: Frozen Lake
env_sized: true   # n is its size
env:
  _target_: gymnasium.make
  _convert_: all
  id: FrozenLake-v1
  desc: ${adapt.frozenlake_map:${n}}
  is_slippery: true
