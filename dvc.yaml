# `dvc repro`: run the experiments behind every thesis figure, export them to tidy tables, draw
# the figures and write reports/claims.md. README, "Figures and claims (DVC)".
#   run@<group>    python -m adapt.train --multirun experiment=<group> ... (pipelines/run.py), then
#                  export the group's MLflow runs to results/<group>/curves.csv.gz. Resumable:
#                  finished runs are not re-run.
#   tables@<group> from curves.csv.gz (no MLflow): results/<group>/curves.csv (the same table
#                  unpacked, git-ignored), runs.csv and summary.csv.
#   plot@<figure>  figures/<figure>.png/.pdf from results/<group>/curves.csv only; also logged to
#                  MLflow (experiment `figures`) with the ids of the runs drawn.
#   report         reports/claims.md from every results/<group>/curves.csv.
# curves.csv.gz (gzip'd: 0.1–1.3 MB a group), runs.csv and summary.csv are committed (`cache: false`),
# so a fresh clone's `dvc repro` finds the run stages up to date, unpacks the tables and draws
# nothing that is already drawn, running no experiment (README, "Figures and claims").
# The profile (smoke | full) and each group's sweeps are in params.yaml.
stages:
  run:
    foreach:
      - fig4_01
      - fig4_02
      - fig4_03
      - fig4_04
      - fig4_05
      - fig4_06
      - fig4_07
      - fig4_08
      - fig4_10
      - fig4_11
      - fig4_12
      - fig4_27
      - fig4_28
      - fig4_31
      - fig4_32
      - fig4_34
      - fig4_35
      - fig4_37
      - fig4_40
      - bsuite_deep_sea   # issue 14 (beyond the thesis): the episodes, bsuite and beyond stages
      - bsuite_deep_sea_adapt_bonus
      - bsuite_deep_sea_counting
      - bsuite_deep_sea_adapt
      - bsuite_deep_sea_ppo_n10_26
      - bsuite_deep_sea_ppo_1000
      - bsuite_deep_sea_n100   # N = 100, beyond bsuite's sweep: found by bsuite, in no score
    do:
      cmd: sh pipelines/py -m pipelines.run ${item}
      deps:   # the code that decides results (pipelines/run.py: RESULT_CODE), then the configs
        - adapt/envs
        - adapt/features
        - adapt/algorithms
        - adapt/data.py
        - adapt/evaluation.py
        - adapt/exploration.py
        - adapt/objectives.py
        - adapt/policies.py
        - adapt/runner.py
        - adapt/sparse.py
        - adapt/tabular.py
        - pyproject.toml
        - adapt/conf/train.yaml
        - adapt/conf/algorithm
        - adapt/conf/env
        - adapt/conf/features
        - adapt/conf/optimizer
        - adapt/conf/protocol
        - adapt/conf/protocol_env
        - adapt/conf/protocol_algorithm
        - adapt/conf/experiment/${item}.yaml
        - pipelines/py
        - pipelines/spec.py
        - pipelines/run.py
        - pipelines/export.py
        - pipelines/stats.py
      params:
        - profile
        - sweeps.${item}
        - ${profile}.${item}
      outs:
        - results/${item}/curves.csv.gz:
            cache: false

  tables:
    foreach:
      - fig4_01
      - fig4_02
      - fig4_03
      - fig4_04
      - fig4_05
      - fig4_06
      - fig4_07
      - fig4_08
      - fig4_10
      - fig4_11
      - fig4_12
      - fig4_27
      - fig4_28
      - fig4_31
      - fig4_32
      - fig4_34
      - fig4_35
      - fig4_37
      - fig4_40
    do:
      cmd: sh pipelines/py -m pipelines.export ${item}
      deps:
        - results/${item}/curves.csv.gz
        - pipelines/py
        - pipelines/export.py
        - pipelines/stats.py
        - adapt/names.py
      outs:
        - results/${item}/curves.csv:
            cache: false
        - results/${item}/runs.csv:
            cache: false
        - results/${item}/summary.csv:
            cache: false

  plot:
    foreach:   # figure: the run group it is drawn from
      fig4_01: fig4_01
      fig4_02: fig4_02
      fig4_03: fig4_03
      fig4_04: fig4_04
      fig4_05: fig4_05
      fig4_06: fig4_06
      fig4_07: fig4_07
      fig4_08: fig4_08
      fig4_10: fig4_10
      fig4_11: fig4_11
      fig4_12: fig4_12
      fig4_27: fig4_27
      fig4_28: fig4_28
      fig4_31: fig4_31
      fig4_32: fig4_32
      fig4_34: fig4_34
      fig4_35: fig4_35
      fig4_36: fig4_35
      fig4_37: fig4_37
      fig4_38: fig4_37
      fig4_40: fig4_40
    do:
      cmd: sh pipelines/py -m pipelines.plot ${key}
      deps:
        - results/${item}/curves.csv
        - pipelines/py
        - pipelines/plot.py
        - pipelines/export.py
        - pipelines/spec.py
        - pipelines/stats.py
        - adapt/names.py          # legends and titles come from the configs' names
        - adapt/conf/algorithm
        - adapt/conf/env
        - adapt/conf/protocol
      params:
        - profile
      outs:
        - figures/${key}.png:
            cache: false
        - figures/${key}.pdf:
            cache: false

  # The Optuna contour figures (issue 3's sweeps: hydra_plugins/adapt_sweeper, adapt/contour.py).
  # sweep@<figure>: the studies of the preset's panels (both ADAPT objectives; for Deep Sea also
  # Counting and ADAPT-printed under protocol=thesis_code), then every trial into
  # results/<figure>/trials.csv (committed). contour@<figure>: the figure from that table only.
  # a, b: the presets of the figure's two panels (Counting, ADAPT; one preset for 4.9, 4.29, 4.30,
  # 4.39); env selects the profile's overrides <profile>.contour_<env> in params.yaml.
  sweep:
    foreach:
      fig4_09: {a: fig4_09, b: fig4_09, env: frozenlake}
      fig4_14: {a: fig4_14, b: fig4_15, env: deepsea}
      fig4_15: {a: fig4_14, b: fig4_15, env: deepsea}
      fig4_16: {a: fig4_16, b: fig4_17, env: deepsea}
      fig4_17: {a: fig4_16, b: fig4_17, env: deepsea}
      fig4_18: {a: fig4_18, b: fig4_22, env: deepsea}
      fig4_19: {a: fig4_19, b: fig4_23, env: deepsea}
      fig4_20: {a: fig4_20, b: fig4_24, env: deepsea}
      fig4_21: {a: fig4_21, b: fig4_25, env: deepsea}
      fig4_22: {a: fig4_18, b: fig4_22, env: deepsea}
      fig4_23: {a: fig4_19, b: fig4_23, env: deepsea}
      fig4_24: {a: fig4_20, b: fig4_24, env: deepsea}
      fig4_25: {a: fig4_21, b: fig4_25, env: deepsea}
      fig4_29: {a: fig4_29, b: fig4_29, env: deepsea}
      fig4_30: {a: fig4_30, b: fig4_30, env: deepsea}
      fig4_39: {a: fig4_39, b: fig4_39, env: temperature}
    do:
      cmd: sh pipelines/py -m pipelines.contour ${key} --table-only
      deps:
        - adapt
        - hydra_plugins
        - adapt/conf/train.yaml
        - adapt/conf/algorithm
        - adapt/conf/env
        - adapt/conf/features
        - adapt/conf/optimizer
        - adapt/conf/protocol
        - adapt/conf/protocol_env
        - adapt/conf/protocol_algorithm
        - adapt/conf/experiment/_sweep.yaml
        - adapt/conf/experiment/${item.a}.yaml
        - adapt/conf/experiment/${item.b}.yaml
        - pipelines/py
        - pipelines/contour.py
        - pipelines/export.py
        - pipelines/plot.py
        - pipelines/run.py
        - pipelines/spec.py
        - pipelines/stats.py
        - pyproject.toml
      params:
        - profile
        - ${profile}.contour_${item.env}
      outs:
        - results/${key}/trials.csv:
            cache: false

  contour:
    foreach:
      fig4_09: {a: fig4_09, b: fig4_09, env: frozenlake}
      fig4_14: {a: fig4_14, b: fig4_15, env: deepsea}
      fig4_15: {a: fig4_14, b: fig4_15, env: deepsea}
      fig4_16: {a: fig4_16, b: fig4_17, env: deepsea}
      fig4_17: {a: fig4_16, b: fig4_17, env: deepsea}
      fig4_18: {a: fig4_18, b: fig4_22, env: deepsea}
      fig4_19: {a: fig4_19, b: fig4_23, env: deepsea}
      fig4_20: {a: fig4_20, b: fig4_24, env: deepsea}
      fig4_21: {a: fig4_21, b: fig4_25, env: deepsea}
      fig4_22: {a: fig4_18, b: fig4_22, env: deepsea}
      fig4_23: {a: fig4_19, b: fig4_23, env: deepsea}
      fig4_24: {a: fig4_20, b: fig4_24, env: deepsea}
      fig4_25: {a: fig4_21, b: fig4_25, env: deepsea}
      fig4_29: {a: fig4_29, b: fig4_29, env: deepsea}
      fig4_30: {a: fig4_30, b: fig4_30, env: deepsea}
      fig4_39: {a: fig4_39, b: fig4_39, env: temperature}
    do:
      cmd: sh pipelines/py -m pipelines.contour ${key} --from-table
      deps:
        - results/${key}/trials.csv
        - pipelines/py
        - pipelines/contour.py
        - pipelines/export.py
        - pipelines/plot.py
        - pipelines/run.py
        - pipelines/spec.py
        - pipelines/stats.py
        - adapt/names.py
        - adapt/conf/algorithm
        - adapt/conf/env
        - adapt/conf/protocol
      params:
        - profile
      outs:
        - figures/${key}.png:
            cache: false
        - figures/${key}.pdf:
            cache: false

  # Issue 14, beyond the thesis: bsuite's own deep_sea analysis (score, find_solution) of the
  # bsuite run groups and of rlberry's peers, from committed episode tables only.
  # episodes@<group>: right after run@<group>, the training episodes of its runs (their
  # episodes.csv artifacts in the MLflow store) into results/<group>/episodes.csv.gz (run-length
  # encoded, committed; pipelines/episodes.py). bsuite: the scores from those tables and rlberry's
  # (pipelines/rlberry_peers.py, a venv of its own); beyond: the figures and reports/beyond.md.
  episodes:
    foreach:
      - bsuite_deep_sea
      - bsuite_deep_sea_adapt_bonus
      - bsuite_deep_sea_counting
      - bsuite_deep_sea_adapt
      - bsuite_deep_sea_ppo_n10_26
      - bsuite_deep_sea_ppo_1000
      - bsuite_deep_sea_n100
    do:
      cmd: sh pipelines/py -m pipelines.episodes ${item}
      deps:
        - results/${item}/curves.csv.gz   # run@<group>: the runs this reads from the store
        - pipelines/py
        - pipelines/episodes.py
        - pipelines/export.py
        - pipelines/stats.py
      outs:
        - results/${item}/episodes.csv.gz:
            cache: false

  bsuite:
    # every episode table of deps (the shell's globs; deps names each, so none can be missing)
    cmd: >-
      sh pipelines/py -m pipelines.bsuite results/bsuite_deep_sea*/episodes.csv.gz
      results/bsuite_deep_sea/rlberry_*.csv.gz
    deps:
      - results/bsuite_deep_sea/episodes.csv.gz
      - results/bsuite_deep_sea_adapt_bonus/episodes.csv.gz
      - results/bsuite_deep_sea_counting/episodes.csv.gz
      - results/bsuite_deep_sea_adapt/episodes.csv.gz
      - results/bsuite_deep_sea_ppo_n10_26/episodes.csv.gz
      - results/bsuite_deep_sea_ppo_1000/episodes.csv.gz
      - results/bsuite_deep_sea_n100/episodes.csv.gz
      - results/bsuite_deep_sea/rlberry_ucbvi.csv.gz
      - results/bsuite_deep_sea/rlberry_psrl.csv.gz
      - results/bsuite_deep_sea/rlberry_ucbvi_1000.csv.gz
      - results/bsuite_deep_sea/rlberry_psrl_1000.csv.gz
      - adapt/envs/deepsea.py
      - pipelines/py
      - pipelines/bsuite.py
      - pipelines/episodes.py
      - pipelines/export.py
      - pipelines/stats.py
    outs:
      - results/bsuite_deep_sea/solutions.csv:
          cache: false
      - results/bsuite_deep_sea/scores.csv:
          cache: false
      - results/bsuite_deep_sea/solutions_unscored.csv:   # sizes outside bsuite's sweep (N = 100)
          cache: false

  beyond:
    cmd: sh pipelines/py -m pipelines.beyond
    deps:
      - results/bsuite_deep_sea/solutions.csv
      - results/bsuite_deep_sea/scores.csv
      - results/bsuite_deep_sea/solutions_unscored.csv
      - pipelines/py
      - pipelines/beyond.py
      - pipelines/bsuite.py
      - pipelines/episodes.py
      - pipelines/plot.py
      - pipelines/export.py
      - pipelines/spec.py
      - pipelines/stats.py
    outs:
      - figures/bsuite_deep_sea_episodes.png:
          cache: false
      - figures/bsuite_deep_sea_episodes.pdf:
          cache: false
      - figures/bsuite_deep_sea_time.png:
          cache: false
      - figures/bsuite_deep_sea_time.pdf:
          cache: false
      - reports/beyond.md:
          cache: false

  report:
    cmd: sh pipelines/py -m pipelines.report
    deps:
      - results/fig4_01/curves.csv
      - results/fig4_02/curves.csv
      - results/fig4_03/curves.csv
      - results/fig4_04/curves.csv
      - results/fig4_05/curves.csv
      - results/fig4_06/curves.csv
      - results/fig4_07/curves.csv
      - results/fig4_08/curves.csv
      - results/fig4_10/curves.csv
      - results/fig4_11/curves.csv
      - results/fig4_12/curves.csv
      - results/fig4_27/curves.csv
      - results/fig4_28/curves.csv
      - results/fig4_31/curves.csv
      - results/fig4_32/curves.csv
      - results/fig4_34/curves.csv
      - results/fig4_35/curves.csv
      - results/fig4_37/curves.csv
      - results/fig4_40/curves.csv
      - results/fig4_09/trials.csv
      - results/fig4_14/trials.csv
      - results/fig4_15/trials.csv
      - results/fig4_16/trials.csv
      - results/fig4_17/trials.csv
      - results/fig4_18/trials.csv
      - results/fig4_19/trials.csv
      - results/fig4_20/trials.csv
      - results/fig4_21/trials.csv
      - results/fig4_22/trials.csv
      - results/fig4_23/trials.csv
      - results/fig4_24/trials.csv
      - results/fig4_25/trials.csv
      - results/fig4_29/trials.csv
      - results/fig4_30/trials.csv
      - results/fig4_39/trials.csv
      - results/bsuite_deep_sea/solutions.csv
      - results/bsuite_deep_sea/scores.csv
      - results/bsuite_deep_sea/solutions_unscored.csv
      - pipelines/beyond.py
      - pipelines/bsuite.py
      - pipelines/episodes.py
      - pipelines/plot.py
      - pipelines/py
      - pipelines/claims.py
      - pipelines/rules.py
      - pipelines/report.py
      - pipelines/export.py
      - pipelines/spec.py
      - pipelines/stats.py
      - adapt/names.py
      - adapt/conf/algorithm
      - adapt/conf/env
      - adapt/conf/protocol
    params:
      - profile
      - sweeps
      - ${profile}
    outs:
      - reports/claims.md:
          cache: false
