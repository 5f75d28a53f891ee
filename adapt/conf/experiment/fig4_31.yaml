# @package _global_
# Figure 4.31 (thesis §4.2.1, Appendix A.6): Deep Sea N=11, 10,000 episodes, 10 runs: ADAPT (both
# objectives), Counting, REINFORCE-squaremax, PPO and A2C, under both protocols (README,
# "Protocols"): protocol=text (Algorithms 5/6 on bsuite's Deep Sea, 10,000·N steps, the env's
# default) and protocol=thesis_code (the thesis code's Deep Sea and algorithms, 10,000·(N-1)
# steps, set by conf/protocol_env/thesis_code_deepsea.yaml; its ADAPT is the printed J only).
# Greedy evaluation after every ADAPT/Counting batch and every 2,200 steps for the others (200
# episodes under text, 220 under thesis_code).
# This preset holds what the algorithms share; each one's settings are one entry of its
# pipeline.sweeps below: python -m adapt.train --multirun experiment=fig4_31 <entry>
defaults:
  - override /env: deepsea
  - override /features: onehot
  - override /optimizer: adam

experiment_name: fig4_31
progress: false
n: 11
eval:
  every: 2200

hydra:
  sweeper:
    params:
      protocol: text,thesis_code
      seed: range(10)

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  # the claims of reports/claims.md its runs decide (pipelines/claims/thesis.py)
  claims: {8: true, 13: true, 14: true}
  sweeps:   # Appendix A.6
  - algorithm=adapt algorithm.objective=printed,consistent optimizer.lr=0.0012 algorithm.batch_size=4000 algorithm.epochs=62
  - algorithm=counting optimizer.lr=0.0012 algorithm.batch_size=4000 algorithm.epochs=62
  - algorithm=reinforce optimizer.lr=0.0012
  - algorithm=ppo
  - algorithm=a2c
  smoke: seed=0,1 eval.episodes=5 total_timesteps=5500 eval.every=1100
  figures:
    fig4_31:
      title: 'Figure 4.31: Average Performance Comparison (N=11)'
      panels:
      - protocol.name
      xlabel: Episodes
      per_episode: true
      success: true
