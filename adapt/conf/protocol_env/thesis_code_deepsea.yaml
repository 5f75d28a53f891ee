# @package _global_
# The thesis code's Deep Sea ("Code/Custom Environments/Deep Sea Exploration.py"): episodes of
# N-1 steps, so 10,000 episodes are 10,000·(N-1) steps.
total_timesteps: ${adapt.mul:${adapt.sub:${n},1},10000}
env:
  id: adapt/DeepSeaThesisCode-v0
  randomize_actions: false
