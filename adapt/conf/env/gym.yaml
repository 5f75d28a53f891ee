# @package _global_
# any registered gymnasium task with Discrete actions: env=gym env.id=<id> [+env.<kwarg>=<value>]
env:
  _target_: gymnasium.make
  id: ???
