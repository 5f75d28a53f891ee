# @package _global_
# Figure 4.16: Counting (N=6) (lr=0.01) -- Deep Sea contour (_deepsea_contour.yaml).
#   python -m adapt.train --multirun experiment=fig4_16 [protocol=thesis_code]
defaults:
  - _deepsea_contour
  - override /algorithm: counting

experiment_name: fig4_16
n: 6
optimizer:
  lr: 0.01
pipeline:
  # the claims of reports/claims.md its studies decide (pipelines/claims/thesis.py)
  claims: {6: true}
  contour:
    title: 'Figure 4.16: Counting (N=6) (lr=0.01)'
