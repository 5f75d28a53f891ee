# @package _global_
# any registered gymnasium task with Discrete actions: env=gym env.id=<id> [+env.<kwarg>=<value>]
names:
  env: ${env.id}
  env_title: ${env.id}
env:
  _target_: gymnasium.make
  id: ???
