# @package _global_
# Figure 4.30: ADAPT (N=12) (lr=0.001) -- Deep Sea, thesis §4.2.1; 10,000 episodes
# (10,000·N steps; protocol=thesis_code: the thesis code's Deep Sea, 10,000·(N-1) steps, and its
# ADAPT with the printed J). python -m adapt.train --multirun experiment=fig4_30 [n=...] [algorithm.objective=printed | protocol=thesis_code]
defaults:
  - _sweep
  - override /env: deepsea
  - override /algorithm: adapt
  - override /features: onehot
  - override /optimizer: adam

experiment_name: fig4_30
n: 12
optimizer:
  lr: 0.001
