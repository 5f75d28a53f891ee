# @package _global_
# no exploration term: the thesis' method (adapt/exploration.py, NoExploration)
names:
  exploration: none
algorithm:
  exploration:
    _target_: adapt.exploration.NoExploration
