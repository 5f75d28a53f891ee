# @package _global_
# Figure 4.29: ADAPT (N=11) (lr=0.0012) -- Deep Sea contour (_deepsea_contour.yaml).
#   python -m adapt.train --multirun experiment=fig4_29 [algorithm.objective=printed | protocol=thesis_code]
defaults:
  - _deepsea_contour
  - override /algorithm: adapt

experiment_name: fig4_29
n: 11
optimizer:
  lr: 0.0012
pipeline:
  contour:
    title: 'Figure 4.29: ADAPT (N=11) (lr=0.0012)'
