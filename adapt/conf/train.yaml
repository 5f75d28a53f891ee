# python -m adapt.train env=<env> n=<size> algorithm=<alg> features=<f> optimizer=<opt> protocol=<p> seed=<s>
defaults:
  - _self_
  - env: deepsea
  - algorithm: adapt
  - features: onehot
  - optimizer: adam
  - protocol: text
  - experiment: null
  # the protocol's specialisations (Hydra's "specializing configuration" pattern)
  - optional protocol_env: ${protocol}_${env}
  - optional protocol_algorithm: ${protocol}_${algorithm}

seed: 0
# size of the chosen env (Deep Sea N, River Swim states, FrozenLake side); set by sized envs
n: null
# an env file that n sizes sets env_sized: true and writes the constructor argument n sets
# as <argument>: ${n} under env: (deepsea: size, riverswim: n_states, frozenlake: desc)
env_sized: false
# names of the choices, set by each group file (run names, study names, labels, titles); an env
# file of a user's own that sets none is named by its id or constructor (adapt.run.config)
names:
  size: n
  objective: null
  env: ${adapt.env_name:}
  env_title: ${names.env}
total_timesteps: 100000
# the MLflow experiment: one per env, so that its charts compare like with like (presets set theirs)
experiment_name: adapt/${names.env}
threads: 1
progress: true

eval:
  every: 1000        # env steps between evaluations (PPO, A2C, REINFORCE); ADAPT/Counting: each batch
  episodes: 10
  max_steps: 500
  every_epochs: 10   # exploitation-only: sampled eval/return every this many epochs
  seed: 1000000      # evaluation episodes use seeds eval.seed + seed*eval.episodes + i
  stop_when: null    # a _target_ judging the training returns (and bad-episode flags) so far: true ends the run early

hydra:
  job:
    chdir: false
  help:  # Hydra's --help, its list of groups without the bases (files starting with _)
    app_name: python -m adapt.train
    template: |
      ${hydra.help.header}
      == Configuration groups ==
      Compose your configuration from those groups (group=option)

      ${adapt.config_groups:}

      == Config ==
      Override anything in the config (foo.bar=value)

      $CONFIG

      ${hydra.help.footer}
