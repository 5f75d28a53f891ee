# @package _global_
# Deep Sea (thesis §4.2.1, bsuite): 10,000 episodes of N steps
n: 10
total_timesteps: ${adapt.mul:${n},10000}
names:
  env: deepsea
  env_title: Deep Sea
  size: N   # how titles name n
env_sized: true   # n is its size
env:
  _target_: gymnasium.make
  id: adapt/DeepSea-v0
  size: ${n}
  randomize_actions: true
  mapping_seed: 42  # bsuite's deep_sea experiment
  move_cost: 0.01
  deterministic: true   # false: bsuite's deep_sea_stochastic (right fails w.p. 1/N, N(0,1) end-cell noise)
