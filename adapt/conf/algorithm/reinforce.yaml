# @package _global_
# tabular REINFORCE with the squaremax policy (Appendix A)
names:
  algorithm: reinforce
  algorithm_title: REINFORCE
algorithm:
  _target_: adapt.core.algorithms.reinforce.Reinforce
  gamma: 0.99
  eval_every: ${eval.every}
