# @package _global_
# Figure 4.17: ADAPT (N=6) (lr=0.01) -- Deep Sea contour (_deepsea_contour.yaml).
#   python -m adapt.train --multirun experiment=fig4_17 [algorithm.objective=printed | protocol=thesis_code]
defaults:
  - _deepsea_contour
  - override /algorithm: adapt

experiment_name: fig4_17
n: 6
optimizer:
  lr: 0.01
pipeline:
  # the claims of reports/claims.md its studies decide (pipelines/claims/thesis.py)
  claims: {6: true}
  contour:
    title: 'Figure 4.17: ADAPT (N=6) (lr=0.01)'
