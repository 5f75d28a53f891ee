# @package _global_
# Figure 4.20: Counting (N=9) (lr=0.01) -- Deep Sea, thesis §4.2.1; 10,000 episodes
# (10,000·N steps; protocol=thesis_code: the thesis code's Deep Sea, 10,000·(N-1) steps, and its
# Counting). python -m adapt.train --multirun experiment=fig4_20 [n=...] [protocol=thesis_code]
defaults:
  - _sweep
  - override /env: deepsea
  - override /algorithm: counting
  - override /features: onehot
  - override /optimizer: adam

experiment_name: fig4_20
n: 9
optimizer:
  lr: 0.01
sweep:
  panels:
    Counting: [experiment=fig4_20]
    ADAPT: [experiment=fig4_24]
