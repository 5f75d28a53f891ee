# @package _global_
# optimism: r̂ + β(n+1)^-½, β/(1-γ) unvisited (counts); r̂ + β·sqrt(φᵀC_λ⁻¹φ) (any features)
# (adapt/core/exploration.py, Bonus; β from the scan in benchmarks/exploration.md)
names:
  exploration: bonus
algorithm:
  exploration:
    _target_: adapt.core.exploration.Bonus
    scale: 0.005
