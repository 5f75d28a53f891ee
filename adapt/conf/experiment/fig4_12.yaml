# @package _global_
# Figure 4.12 (thesis §4.2, Appendix A.4): online comparison on Taxi — ADAPT (both objectives),
# Counting, REINFORCE-squaremax, PPO and A2C; 10 runs. The thesis does not state the budget ("set
# to be challenging to learn optimally"); we use 75,000 env steps, where PPO and A2C at their
# library defaults are not yet optimal. Greedy evaluation after every ADAPT/Counting batch and
# every eval.every=5000 steps for the others.
# This preset holds what the algorithms share; each one's A.4 settings are one entry of its
# pipeline.sweeps below: python -m adapt.train --multirun experiment=fig4_12 <entry>
defaults:
  - override /env: taxi
  - override /features: onehot
  - override /optimizer: adam

experiment_name: fig4_12
progress: false
total_timesteps: 75000
eval:
  every: 5000

hydra:
  sweeper:
    params:
      seed: range(10)

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  # the claims of reports/claims.md its runs decide (pipelines/claims/thesis.py)
  claims: {5: true}
  sweeps:   # Appendix A.4
  - algorithm=adapt algorithm.objective=printed,consistent optimizer.lr=0.1 algorithm.batch_size=4000 algorithm.epochs=40
  - algorithm=counting optimizer.lr=0.1 algorithm.batch_size=4000 algorithm.epochs=40
  - algorithm=reinforce optimizer.lr=0.01
  - algorithm=ppo
  - algorithm=a2c
  smoke: seed=0,1 eval.episodes=5 total_timesteps=10000 eval.every=2500
  figures:
    fig4_12:
      title: 'Figure 4.12: Taxi sample efficiency'
