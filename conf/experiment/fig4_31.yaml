# @package _global_
# Figure 4.31 (thesis §4.2.1, Appendix A.6): Deep Sea N=11, 10,000 episodes (10,000·N steps), 10 runs:
# ADAPT (both objectives), Counting, REINFORCE-squaremax, PPO and A2C, each with the bsuite
# randomised action mapping and with the thesis code's fixed one (env.randomize_actions=false).
# Greedy evaluation after every ADAPT/Counting batch and every 200 episodes for the others.
# This preset holds what the five share; each algorithm's settings are one sweep of params.yaml
# (sweeps.fig4_31), e.g. the thesis' ADAPT runs:
#   python -m adapt.train --multirun experiment=fig4_31 algorithm=adapt 'algorithm.objective=printed,consistent' \
#       optimizer.lr=0.0012 algorithm.batch_size=4000 algorithm.epochs=62
#   python -m adapt.train --multirun experiment=fig4_31 algorithm=counting optimizer.lr=0.0012 algorithm.batch_size=4000 algorithm.epochs=62
#   python -m adapt.train --multirun experiment=fig4_31 algorithm=reinforce optimizer.lr=0.0012
#   python -m adapt.train --multirun experiment=fig4_31 algorithm=ppo      # and algorithm=a2c
defaults:
  - override /env: deepsea
  - override /features: onehot
  - override /optimizer: adam

experiment_name: fig4_31
progress: false
n: 11
total_timesteps: 110000
eval:
  every: 2200

hydra:
  sweeper:
    params:
      env.randomize_actions: true,false
      seed: range(10)
