# @package _global_
# Figure 4.21: Counting (N=10) (lr=0.0015) -- Deep Sea contour (_deepsea_contour.yaml).
#   python -m adapt.train --multirun experiment=fig4_21 [protocol=thesis_code]
defaults:
  - _deepsea_contour
  - override /algorithm: counting

experiment_name: fig4_21
n: 10
optimizer:
  lr: 0.0015
pipeline:
  # the claims of reports/claims.md its studies decide (pipelines/claims/thesis.py)
  claims: {6: true}
  contour:
    title: 'Figure 4.21: Counting (N=10) (lr=0.0015)'
