# @package _global_
# Figure 4.28 (thesis §4.2.1, Appendix A.5): Deep Sea N=10, 10,000 episodes, 10 runs: ADAPT (both
# objectives), Counting, REINFORCE-squaremax, PPO and A2C, under both protocols (README,
# "Protocols"): protocol=text (Algorithms 5/6 on bsuite's Deep Sea, 10,000·N steps, the env's
# default) and protocol=thesis_code (the thesis code's Deep Sea and algorithms, 10,000·(N-1)
# steps, set by conf/protocol_env/thesis_code_deepsea.yaml; its ADAPT is the printed J only).
# Greedy evaluation after every ADAPT/Counting batch and every 2,000 steps for the others (200
# episodes under text, 222+ under thesis_code).
# This preset holds what the algorithms share; each one's settings are one entry of its
# pipeline.sweeps below: python -m adapt.train --multirun experiment=fig4_28 <entry>
defaults:
  - override /env: deepsea
  - override /features: onehot
  - override /optimizer: adam

experiment_name: fig4_28
progress: false
n: 10
eval:
  every: 2000

hydra:
  sweeper:
    params:
      protocol: text,thesis_code
      seed: range(10)

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  # the claims of reports/claims.md its runs decide (pipelines/claims/thesis.py)
  claims: {7: true, 13: true, 14: true}
  sweeps:   # Appendix A.5
  - algorithm=adapt algorithm.objective=printed,consistent optimizer.lr=0.0015 algorithm.batch_size=4000 algorithm.epochs=62
  - algorithm=counting optimizer.lr=0.0015 algorithm.batch_size=4000 algorithm.epochs=62
  - algorithm=reinforce optimizer.lr=0.0015
  - algorithm=ppo
  - algorithm=a2c
  smoke: seed=0,1 eval.episodes=5 total_timesteps=5000 eval.every=1000
  figures:
    fig4_28:
      title: 'Figure 4.28: Average Reward Comparison (N=10)'
      panels:
      - protocol.name
      xlabel: Episodes
      per_episode: true
      success: true
  benchmark_kinds: [deep-sea-comparison]   # benchmarks/overhead.py's run kinds taken from this group
