# @package _global_
# posterior sampling, one model per batch: Dirichlet rows of P̂, N(r̂, σ²/(n+1)) rewards (counts);
# ŵ ~ N(C_λ⁻¹E, σ²C_λ⁻¹) (any features) (adapt/core/exploration.py, Posterior)
names:
  exploration: posterior
algorithm:
  exploration:
    _target_: adapt.core.exploration.Posterior
    scale: 0.1
    prior: 1.0
