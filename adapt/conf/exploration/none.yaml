# @package _global_
# no exploration term: the thesis' method (adapt/core/exploration.py, NoExploration)
names:
  exploration: none
algorithm:
  exploration:
    _target_: adapt.core.exploration.NoExploration
