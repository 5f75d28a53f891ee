# @package _global_
# River Swim (thesis §4.2.2): 200,000 steps, 20-step episodes
n: 6
total_timesteps: 200000
names:
  env: riverswim
  env_title: River Swim
env_sized: true   # n is its size
env:
  _target_: gymnasium.make
  id: adapt/RiverSwim-v0
  n_states: ${n}
  p_right: [0.35, 0.6, 0.05]   # swimming right: success, stay, back (§4.2.2)
  reward_left: 0.005
  reward_right: 1.0
