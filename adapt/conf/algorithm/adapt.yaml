# @package _global_
# ADAPT (thesis Algorithm 6, §3.2.1); what it shares with Counting: _model_based.yaml
defaults:
  - _model_based
  - _self_
names:
  algorithm: adapt
  algorithm_title: ADAPT
  objective: ${algorithm.objective}
algorithm:
  _target_: adapt.core.algorithms.adapt.ADAPT
  objective: consistent   # consistent | printed (the thesis' formula)
  ridge: 0.01
  natural_step: null      # η: natural policy gradient steps, logits += η·A (consistent J, features=onehot; issue 33); null: the optimizer
  buffer_size: null       # null: all data (Algorithm 6); 10000: the thesis code
  buffer_trim_excess: false  # true: the thesis code's twice-trimmed deque (with buffer_size)
