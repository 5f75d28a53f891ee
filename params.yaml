# Parameters of the DVC pipeline (dvc.yaml). README, "Figures and claims (DVC)".
#
# Each run group <g> (one MLflow experiment, one results/<g>/ folder) is run as
#   python -m adapt.train --multirun experiment=<g> <sweep> <profile overrides> progress=false
# once per entry of sweeps.<g>; adapt/conf/experiment/<g>.yaml holds what the sweeps share (env, budget,
# the thesis' seeds as hydra.sweeper.params). `python -m pipelines.run <g> --dry-run` prints the
# commands. A stage depends on profile, sweeps.<g> and <profile>.<g> only, so editing one group
# re-runs only that group's stages (and the report).

# smoke: 2 seeds and small budgets (the whole pipeline in < 30 min on 2 cores; its verdicts are
# not evidence). full: the thesis' seeds, budgets and epochs (hours of CPU; run it stage by stage
# with `dvc repro run@<g>`; an interrupted stage resumes from the runs it already finished).
profile: full

sweeps:
  fig4_01:   # ADAPT, SGD vs Adam; the preset sweeps env x optimizer x objective x seed
    - algorithm=adapt
  fig4_02:   # Counting, SGD vs Adam; plus Counting on the true model (Adam) as a reference
    - algorithm=counting
    - algorithm=counting algorithm.perfect_model=true optimizer=adam
  fig4_03: &offline_adapt_vs_counting
    - algorithm=adapt algorithm.objective=printed,consistent
    - algorithm=counting
  fig4_04: *offline_adapt_vs_counting
  fig4_05: *offline_adapt_vs_counting
  fig4_06: *offline_adapt_vs_counting
  fig4_07: *offline_adapt_vs_counting
  fig4_08: *offline_adapt_vs_counting
  fig4_10:   # Appendix A.4
    - algorithm=adapt algorithm.objective=printed,consistent optimizer.lr=0.1 algorithm.batch_size=200 algorithm.epochs=40
    - algorithm=counting optimizer.lr=0.1 algorithm.batch_size=200 algorithm.epochs=40
    - algorithm=reinforce optimizer.lr=0.01
    - algorithm=ppo
    - algorithm=a2c
  fig4_11:
    - algorithm=adapt algorithm.objective=printed,consistent optimizer.lr=0.1 algorithm.batch_size=1000 algorithm.epochs=40
    - algorithm=counting optimizer.lr=0.1 algorithm.batch_size=1000 algorithm.epochs=40
    - algorithm=reinforce optimizer.lr=0.01
    - algorithm=ppo
    - algorithm=a2c
  fig4_12:
    - algorithm=adapt algorithm.objective=printed,consistent optimizer.lr=0.1 algorithm.batch_size=4000 algorithm.epochs=40
    - algorithm=counting optimizer.lr=0.1 algorithm.batch_size=4000 algorithm.epochs=40
    - algorithm=reinforce optimizer.lr=0.01
    - algorithm=ppo
    - algorithm=a2c
  # Deep Sea: the presets sweep protocol=text,thesis_code (README, "Protocols"); under thesis_code
  # the consistent-J ADAPT runs are ours (the code's ADAPT is the printed J)
  fig4_27:   # Deep Sea N=9, Appendix A.5 (Counting's printed batch size is a typo; we use ADAPT's)
    - algorithm=adapt algorithm.objective=printed,consistent optimizer.lr=0.01 algorithm.batch_size=3600 algorithm.epochs=62
    - algorithm=counting optimizer.lr=0.0015 algorithm.batch_size=3600 algorithm.epochs=62
    - algorithm=reinforce optimizer.lr=0.01
    - algorithm=ppo
    - algorithm=a2c
  fig4_28:   # Deep Sea N=10, Appendix A.5
    - algorithm=adapt algorithm.objective=printed,consistent optimizer.lr=0.0015 algorithm.batch_size=4000 algorithm.epochs=62
    - algorithm=counting optimizer.lr=0.0015 algorithm.batch_size=4000 algorithm.epochs=62
    - algorithm=reinforce optimizer.lr=0.0015
    - algorithm=ppo
    - algorithm=a2c
  fig4_31:   # Deep Sea N=11, Appendix A.6
    - algorithm=adapt algorithm.objective=printed,consistent optimizer.lr=0.0012 algorithm.batch_size=4000 algorithm.epochs=62
    - algorithm=counting optimizer.lr=0.0012 algorithm.batch_size=4000 algorithm.epochs=62
    - algorithm=reinforce optimizer.lr=0.0012
    - algorithm=ppo
    - algorithm=a2c
  fig4_32:   # Deep Sea N=12, Appendix A.6
    - algorithm=adapt algorithm.objective=printed,consistent optimizer.lr=0.001 algorithm.batch_size=4335 algorithm.epochs=62
    - algorithm=counting optimizer.lr=0.001 algorithm.batch_size=4335 algorithm.epochs=62
    - algorithm=reinforce optimizer.lr=0.001
    - algorithm=ppo
    - algorithm=a2c
  fig4_34:   # River Swim, Appendix A.7
    - algorithm=adapt algorithm.objective=printed,consistent optimizer.lr=0.001 algorithm.batch_size=1019 algorithm.epochs=45
    - algorithm=counting optimizer.lr=0.001 algorithm.batch_size=1019 algorithm.epochs=45
    - algorithm=reinforce optimizer.lr=0.001
    - algorithm=ppo
    - algorithm=a2c
  fig4_35:   # Temperature, six RFF variants (figures 4.35 and 4.36); the preset sweeps them
    - algorithm=adapt
  fig4_37:   # Temperature, learning rates (figures 4.37 and 4.38); the preset sweeps them
    - algorithm=adapt
  # issue 14: bsuite's deep_sea, every agent on the same sizes, seeds, budget; a group per agent
  # (unsolved runs use all 10,000 episodes: hours for the agents that do not explore)
  bsuite_deep_sea:   # the explorers: Counting + bonus, natural steps and Adam
    - algorithm=counting exploration=bonus algorithm.natural_step=10   # benchmarks/exploration.md, phase 5
    - algorithm=counting exploration=bonus
  bsuite_deep_sea_adapt_bonus:   # the preset: ADAPT + bonus (Adam)
    - ''
  bsuite_deep_sea_counting:   # the preset: Counting, exploration=none
    - ''
  bsuite_deep_sea_adapt:      # the preset: ADAPT, exploration=none
    - ''
  # PPO, stable-baselines3's defaults (the preset bsuite_deep_sea_ppo): N = 10..26 with the
  # whole budget, N = 28..50 cut at 1,000 episodes (the presets say why)
  bsuite_deep_sea_ppo_n10_26:
    - ''
  bsuite_deep_sea_ppo_1000:
    - ''
  bsuite_deep_sea_n100:   # beyond bsuite's sizes: N = 100 by the natural-step explorer
    - algorithm.natural_step=10
  fig4_40:   # Temperature online, Appendix A.10
    - algorithm=adapt algorithm.objective=printed,consistent optimizer.lr=0.01 algorithm.batch_size=4000 algorithm.epochs=45
    - algorithm=ppo
    - algorithm=a2c

# Overrides appended to every sweep of a group (after it, so they win).
smoke:
  fig4_01: seed=0,1 algorithm.epochs=100
  fig4_02: seed=0,1 algorithm.epochs=100
  fig4_03: seed=0,1 algorithm.epochs=100 total_timesteps=800,10000
  fig4_04: seed=0,1 algorithm.epochs=100 total_timesteps=15000,50000
  fig4_05: seed=0,1 algorithm.epochs=100
  fig4_06: seed=0,1 algorithm.epochs=100
  fig4_07: seed=0,1 algorithm.epochs=100
  fig4_08: seed=0,1 algorithm.epochs=100
  fig4_10: seed=0,1 eval.episodes=5 total_timesteps=5000 eval.every=500
  fig4_11: seed=0,1 eval.episodes=5 total_timesteps=6000 eval.every=1500
  fig4_12: seed=0,1 eval.episodes=5 total_timesteps=10000 eval.every=2500
  # Deep Sea: 500·N steps under both protocols (500 episodes of text's N steps, 500·N/(N-1) of
  # the thesis code's N-1)
  fig4_27: seed=0,1 eval.episodes=5 total_timesteps=4500 eval.every=900
  fig4_28: seed=0,1 eval.episodes=5 total_timesteps=5000 eval.every=1000
  fig4_31: seed=0,1 eval.episodes=5 total_timesteps=5500 eval.every=1100
  fig4_32: seed=0,1 eval.episodes=5 total_timesteps=6000 eval.every=1200
  fig4_34: seed=0,1 eval.episodes=5 total_timesteps=10000 eval.every=1000
  fig4_35: seed=0,1 algorithm.epochs=50 eval.every_epochs=5
  fig4_37: seed=0,1 algorithm.epochs=50 eval.every_epochs=5
  fig4_40: seed=0,1 eval.episodes=5 total_timesteps=10000
  bsuite_deep_sea: seed=0 n=10,12
  bsuite_deep_sea_adapt_bonus: seed=0 n=10,12
  bsuite_deep_sea_counting: seed=0 n=10,12
  bsuite_deep_sea_adapt: seed=0 n=10,12
  bsuite_deep_sea_ppo_n10_26: seed=0 n=10
  bsuite_deep_sea_ppo_1000: seed=0 n=28
  bsuite_deep_sea_n100: seed=0
  # contour figures (adapt/conf/experiment/_sweep.yaml: 50 trials of 3 seeds in the full profile)
  contour_frozenlake: hydra.sweeper.n_trials=3 sweep.seeds=1
  # Deep Sea: text and thesis_code studies alike get 500·N steps
  contour_deepsea: hydra.sweeper.n_trials=3 sweep.seeds=1 total_timesteps='${adapt.mul:${n},500}'
  contour_temperature: hydra.sweeper.n_trials=3 sweep.seeds=1 total_timesteps=5000

full:       # the presets' own settings are the thesis'
  fig4_01: ''
  fig4_02: ''
  fig4_03: ''
  fig4_04: ''
  fig4_05: ''
  fig4_06: ''
  fig4_07: ''
  fig4_08: ''
  fig4_10: ''
  fig4_11: ''
  fig4_12: ''
  fig4_27: ''
  fig4_28: ''
  fig4_31: ''
  fig4_32: ''
  fig4_34: ''
  fig4_35: ''
  fig4_37: ''
  fig4_40: ''
  bsuite_deep_sea: ''
  bsuite_deep_sea_adapt_bonus: ''
  bsuite_deep_sea_counting: ''
  bsuite_deep_sea_adapt: ''
  bsuite_deep_sea_ppo_n10_26: ''
  bsuite_deep_sea_ppo_1000: ''
  bsuite_deep_sea_n100: ''
  contour_frozenlake: ''
  contour_deepsea: ''
  contour_temperature: ''
