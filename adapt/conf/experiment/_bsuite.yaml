# @package _global_
# Shared by the bsuite presets (the ADAPT family's base, _bsuite_model_based.yaml, and PPO's): bsuite's
# deep_sea sweep -- N = 10, 12, ..., 50, mapping_seed 42 (conf/env/deepsea.yaml), 10,000
# episodes (the env's budget), 5 seeds -- one run group (MLflow experiment) per agent, scored by
# pipelines/bsuite.py from their episode tables (pipelines/episodes.py).
defaults:
  - override /env: deepsea

progress: false
n: 10
eval:
  episodes: 1        # the greedy policy's sampled return (its exact return is computed too)
  every: ${adapt.mul:${n},100}   # PPO: a greedy evaluation every 100 episodes
  stop_when:         # end a run once bsuite's criterion is met (its score depends on no later episode)
    _target_: adapt.core.envs.deepsea.BsuiteSolved

hydra:
  sweeper:
    params:
      n: range(10,51,2)
      seed: range(5)

# How the DVC pipeline runs these groups (CONTRIBUTING.md, "Run groups"); not run config.
pipeline:
  episodes: true   # export every run's training episodes (bsuite's scoring, pipelines/episodes.py)
