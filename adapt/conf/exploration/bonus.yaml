# @package _global_
# optimism: r̂ + β(n+1)^-½, β/(1-γ) unvisited (counts); r̂ + β·sqrt(φᵀC_λ⁻¹φ) (any features)
# (adapt/exploration.py, Bonus; β from the scan in benchmarks/exploration.md)
names:
  exploration: bonus
algorithm:
  exploration:
    _target_: adapt.exploration.Bonus
    scale: 0.005
