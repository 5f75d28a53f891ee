# @package _global_
# Counting (thesis Algorithm 5, §3.1); what it shares with ADAPT: _model_based.yaml
defaults:
  - _model_based
  - _self_
names:
  algorithm: counting
  algorithm_title: Counting
algorithm:
  _target_: adapt.core.algorithms.counting.Counting
  pseudo_count: 0.0       # 0: Algorithm 5's estimator; 1: the thesis code
  perfect_model: false    # true: optimise on the env's true model (§4.1)
  natural_step: null      # η: natural policy gradient steps, logits += η·A (issue 14); null: the optimizer
  pseudo_count_per_batch: false  # true: α once per batch, summed (the thesis code)
