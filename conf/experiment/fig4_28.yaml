# @package _global_
# Figure 4.28 (thesis §4.2.1, Appendix A.5): Deep Sea N=10, 10,000 episodes (10,000·N steps), 10 runs:
# ADAPT (both objectives), Counting, REINFORCE-squaremax, PPO and A2C, each with the bsuite
# randomised action mapping and with the thesis code's fixed one (env.randomize_actions=false).
# Greedy evaluation after every ADAPT/Counting batch and every 200 episodes for the others.
# This preset holds what the five share; each algorithm's settings are one sweep of params.yaml
# (sweeps.fig4_28), e.g. the thesis' ADAPT runs:
#   python -m adapt.train --multirun experiment=fig4_28 algorithm=adapt 'algorithm.objective=printed,consistent' \
#       optimizer.lr=0.0015 algorithm.batch_size=4000 algorithm.epochs=62
#   python -m adapt.train --multirun experiment=fig4_28 algorithm=counting optimizer.lr=0.0015 algorithm.batch_size=4000 algorithm.epochs=62
#   python -m adapt.train --multirun experiment=fig4_28 algorithm=reinforce optimizer.lr=0.0015
#   python -m adapt.train --multirun experiment=fig4_28 algorithm=ppo      # and algorithm=a2c
defaults:
  - override /env: deepsea
  - override /features: onehot
  - override /optimizer: adam

experiment_name: fig4_28
progress: false
n: 10
total_timesteps: 100000
eval:
  every: 2000

hydra:
  sweeper:
    params:
      env.randomize_actions: true,false
      seed: range(10)
