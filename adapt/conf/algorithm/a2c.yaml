# @package _global_
# stable-baselines3 A2C at its default hyperparameters (Appendix A)
names:
  algorithm: a2c
  algorithm_title: A2C
algorithm:
  _target_: adapt.core.algorithms.sb3.StableBaselinesAgent
  algorithm_class: stable_baselines3.A2C
  eval_every: ${eval.every}
