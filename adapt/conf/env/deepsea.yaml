# @package _global_
# Deep Sea (thesis §4.2.1, bsuite): 10,000 episodes of N steps
n: 10
total_timesteps: ${adapt.mul:${n},10000}
env:
  _target_: gymnasium.make
  id: adapt/DeepSea-v0
  size: ${n}
  randomize_actions: true
  mapping_seed: 42  # bsuite's deep_sea experiment
  move_cost: 0.01
