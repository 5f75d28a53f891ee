# @package _global_
# Figure 4.29: ADAPT (N=11) (lr=0.0012) -- Deep Sea, thesis §4.2.1; 10,000 episodes
# (10,000·N steps; protocol=thesis_code: the thesis code's Deep Sea, 10,000·(N-1) steps, and its
# ADAPT with the printed J). python -m adapt.train --multirun experiment=fig4_29 [n=...] [algorithm.objective=printed | protocol=thesis_code]
defaults:
  - _sweep
  - override /env: deepsea
  - override /algorithm: adapt
  - override /features: onehot
  - override /optimizer: adam

experiment_name: fig4_29
n: 11
optimizer:
  lr: 0.0012
