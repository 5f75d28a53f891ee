# @package _global_
# Figure 4.30: ADAPT (N=12) (lr=0.001) -- Deep Sea contour (_deepsea_contour.yaml).
#   python -m adapt.train --multirun experiment=fig4_30 [algorithm.objective=printed | protocol=thesis_code]
defaults:
  - _deepsea_contour
  - override /algorithm: adapt

experiment_name: fig4_30
n: 12
optimizer:
  lr: 0.001
pipeline:
  contour:
    title: 'Figure 4.30: ADAPT (N=12) (lr=0.001)'
