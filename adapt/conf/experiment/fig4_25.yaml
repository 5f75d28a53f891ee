# @package _global_
# Figure 4.25: ADAPT (N=10) (lr=0.0015) -- Deep Sea contour (_deepsea_contour.yaml).
#   python -m adapt.train --multirun experiment=fig4_25 [algorithm.objective=printed | protocol=thesis_code]
defaults:
  - _deepsea_contour
  - override /algorithm: adapt

experiment_name: fig4_25
n: 10
optimizer:
  lr: 0.0015
pipeline:
  # the claims of reports/claims.md its studies decide (pipelines/claims/thesis.py)
  claims: {6: true}
  contour:
    title: 'Figure 4.25: ADAPT (N=10) (lr=0.0015)'
