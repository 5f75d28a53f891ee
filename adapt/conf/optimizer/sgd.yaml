# @package _global_
names:
  optimizer: sgd
optimizer:
  _target_: torch.optim.SGD
  _partial_: true
  lr: 0.01
