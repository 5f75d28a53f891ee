# @package _global_
# Temperature Control (thesis §4.3); needs features=rff
total_timesteps: 20000
names:
  env: temperature
  env_title: Temperature Control
env:
  _target_: gymnasium.make
  id: adapt/TemperatureControl-v0
  low: 15.0
  high: 30.0
  target: 22.5
  tolerance: 0.5
  step_size: 0.25
