# tabular REINFORCE with the squaremax policy (Appendix A)
_target_: adapt.algorithms.reinforce.Reinforce
gamma: 0.99
eval_every: ${eval.every}
