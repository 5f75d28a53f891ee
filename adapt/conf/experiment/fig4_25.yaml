# @package _global_
# Figure 4.25: ADAPT (N=10) (lr=0.0015) -- Deep Sea, thesis §4.2.1; 10,000 episodes
# (10,000·N steps; protocol=thesis_code: the thesis code's Deep Sea, 10,000·(N-1) steps, and its
# ADAPT with the printed J). python -m adapt.train --multirun experiment=fig4_25 [n=...] [algorithm.objective=printed | protocol=thesis_code]
defaults:
  - _sweep
  - override /env: deepsea
  - override /algorithm: adapt
  - override /features: onehot
  - override /optimizer: adam

experiment_name: fig4_25
n: 10
optimizer:
  lr: 0.0015
sweep:
  panels:
    Counting: [experiment=fig4_21]
    ADAPT: [experiment=fig4_25]
