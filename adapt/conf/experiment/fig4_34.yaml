# @package _global_
# Figure 4.34 (thesis §4.2.2, Appendix A.7): River Swim (6 states), 200,000 steps, 5 runs:
# ADAPT (both objectives) and Counting (lr 0.001, batches of 1,019 steps, 45 epochs per batch),
# REINFORCE-squaremax (lr 0.001), PPO and A2C (library defaults). Greedy evaluation after every
# ADAPT/Counting batch and every 5,000 steps for the others.
# This preset holds what the algorithms share; each one's settings are one entry of its
# pipeline.sweeps below: python -m adapt.train --multirun experiment=fig4_34 <entry>
defaults:
  - override /env: riverswim
  - override /features: onehot
  - override /optimizer: adam

experiment_name: fig4_34
progress: false
total_timesteps: 200000
eval:
  every: 5000

hydra:
  sweeper:
    params:
      seed: range(5)

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  # the claims of reports/claims.md its runs decide (pipelines/claims/thesis.py)
  claims: {9: true}
  sweeps:   # Appendix A.7
  - algorithm=adapt algorithm.objective=printed,consistent optimizer.lr=0.001 algorithm.batch_size=1019 algorithm.epochs=45
  - algorithm=counting optimizer.lr=0.001 algorithm.batch_size=1019 algorithm.epochs=45
  - algorithm=reinforce optimizer.lr=0.001
  - algorithm=ppo
  - algorithm=a2c
  smoke: seed=0,1 eval.episodes=5 total_timesteps=10000 eval.every=1000
  figures:
    fig4_34:
      title: 'Figure 4.34: River Swim'
      success: true
  benchmark_kinds: [river-swim]   # benchmarks/overhead.py's run kinds taken from this group
