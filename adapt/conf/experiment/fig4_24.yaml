# @package _global_
# Figure 4.24: ADAPT (N=9) (lr=0.01) -- Deep Sea contour (_deepsea_contour.yaml).
#   python -m adapt.train --multirun experiment=fig4_24 [algorithm.objective=printed | protocol=thesis_code]
defaults:
  - _deepsea_contour
  - override /algorithm: adapt

experiment_name: fig4_24
n: 9
optimizer:
  lr: 0.01
pipeline:
  # the claims of reports/claims.md its studies decide (pipelines/claims/thesis.py)
  claims: {6: true}
  contour:
    title: 'Figure 4.24: ADAPT (N=9) (lr=0.01)'
