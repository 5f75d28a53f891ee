# @package _global_
# stable-baselines3 PPO at its default hyperparameters (Appendix A)
names:
  algorithm: ppo
  algorithm_title: PPO
algorithm:
  _target_: adapt.core.algorithms.sb3.StableBaselinesAgent
  algorithm_class: stable_baselines3.PPO
  eval_every: ${eval.every}
