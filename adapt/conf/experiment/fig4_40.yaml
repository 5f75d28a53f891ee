# @package _global_
# Figure 4.40 (thesis §4.3.2, Appendix A.10): Temperature Control online, 20,000 steps, 10 runs:
# ADAPT (both objectives; gaussian2 RFF, 30 features; lr 0.01, batches of 4,000 steps, 45 epochs)
# versus PPO and A2C (library defaults, evaluated every 2,000 steps as in the thesis; ADAPT is
# evaluated after each batch).
#   python -m adapt.train --multirun experiment=fig4_40 algorithm=adapt 'algorithm.objective=printed,consistent' \
#       optimizer.lr=0.01 algorithm.batch_size=4000 algorithm.epochs=45
#   python -m adapt.train --multirun experiment=fig4_40 algorithm=ppo      # and algorithm=a2c
defaults:
  - override /env: temperature
  - override /features: rff
  - override /optimizer: adam

experiment_name: fig4_40
progress: false
total_timesteps: 20000
features:
  num_features: 30
  kernel: gaussian
  sine: true
  seed: ${seed}
eval:
  every: 2000

hydra:
  sweeper:
    params:
      seed: range(10)

# How the DVC pipeline runs and draws this group (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  # the claims of reports/claims.md its runs decide (pipelines/claims/thesis.py)
  claims: {12: true}
  sweeps:   # Appendix A.10
  - algorithm=adapt algorithm.objective=printed,consistent optimizer.lr=0.01 algorithm.batch_size=4000 algorithm.epochs=45
  - algorithm=ppo
  - algorithm=a2c
  smoke: seed=0,1 eval.episodes=5 total_timesteps=10000
  figures:
    fig4_40:
      title: 'Figure 4.40: Temperature Control: Performance Comparison'
  benchmark_kinds: [rff-online]   # benchmarks/overhead.py's run kinds taken from this group
