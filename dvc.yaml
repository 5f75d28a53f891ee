# `dvc repro`: run the experiments behind every thesis figure, export them to tidy tables, draw
# the figures and write reports/claims.md (CONTRIBUTING.md, "Run groups" and "The results
# version"). Every list below comes from results/index.yaml, which the `index` stage derives
# from the presets (adapt/conf/experiment/<group>.yaml, each group's `pipeline` block):
#   index          results/index.yaml: the run groups, figures and contour figures, and what each
#                  experiment stage depends on (its jobs' resolved configs and results version).
#   run@<group>    python -m adapt.train --multirun experiment=<group> ... (pipelines/run.py), then
#                  the group's MLflow runs into results/<group>/curves.csv.gz. Resumable.
#   tables@<group> runs.csv and summary.csv from curves.csv.gz (no MLflow).
#   plot@<figure>  figures/<figure>.png/.pdf from its group's curves.csv.gz only.
#   sweep@<figure> the Optuna studies of a contour figure's panels, into results/<figure>/trials.csv;
#   contour@<figure> the figure from that table only.
#   episodes@<group>, bsuite, beyond: bsuite's deep_sea and deep_sea_stochastic analyses (issues 14, 33).
#   report         reports/claims.md from every table.
# The experiment stages (run, sweep, episodes) depend on their entries of the index, never on the
# text of the code: a change that keeps the golden runs' numbers re-runs nothing.
# curves.csv.gz, runs.csv, summary.csv, trials.csv and the figures are committed (`cache: false`),
# so a fresh clone's `dvc status` is clean and `dvc repro` runs nothing.
vars:
  - results/index.yaml

stages:
  index:
    cmd: sh pipelines/py -m pipelines.index
    deps:
      - adapt/conf
      - adapt/version.py
      - adapt/run
      - adapt/sweeps
      - hydra_plugins
      - pipelines/py
      - pipelines/index.py
      - pipelines/spec.py
      - pipelines/contour.py
      - pipelines/run.py            # imported by contour.py
    params:
      - profile
    outs:
      - results/index.yaml:
          cache: false
          persist: true   # rewritten in place: dvc.yaml reads it (vars) before any stage runs

  run:
    foreach: ${run_groups}
    do:
      cmd: sh pipelines/py -m pipelines.run ${item}
      params:
        - results/index.yaml:
            - run.${item}
      outs:
        - results/${item}/curves.csv.gz:
            cache: false

  tables:
    foreach: ${table_groups}
    do:
      cmd: sh pipelines/py -m pipelines.export ${item}
      deps:
        - results/${item}/curves.csv.gz
        - pipelines/py
        - pipelines/export.py
        - pipelines/stats.py
        - adapt/run/names.py
      outs:
        - results/${item}/runs.csv:
            cache: false
        - results/${item}/summary.csv:
            cache: false

  plot:
    foreach: ${figures}   # figure: the run group it is drawn from
    do:
      cmd: sh pipelines/py -m pipelines.plot ${key}
      deps:
        - results/${item}/curves.csv.gz
        - pipelines/py
        - pipelines/plot.py
        - pipelines/export.py
        - pipelines/stats.py
        - pipelines/index.py          # reads the figure's spec
        - pipelines/spec.py
        - adapt/run/names.py          # legends and titles come from the configs' names
        - adapt/conf/algorithm
        - adapt/conf/env
        - adapt/conf/protocol
      params:
        - profile
        - results/index.yaml:
            - specs.${key}
      outs:
        - figures/${key}.png:
            cache: false
        - figures/${key}.pdf:
            cache: false

  sweep:
    foreach: ${contours}   # figure: {a, b}, the presets of its panels (Counting, ADAPT)
    do:
      cmd: sh pipelines/py -m pipelines.contour ${key} --table-only
      params:
        - results/index.yaml:
            - sweep.${key}
      outs:
        - results/${key}/trials.csv:
            cache: false

  contour:
    foreach: ${contours}
    do:
      cmd: sh pipelines/py -m pipelines.contour ${key} --from-table
      deps:
        - results/${key}/trials.csv
        - pipelines/py
        - pipelines/contour.py
        - pipelines/plot.py
        - pipelines/stats.py
        - pipelines/export.py
        - pipelines/index.py
        - pipelines/run.py
        - pipelines/spec.py
        - adapt/run/names.py
        - adapt/conf/protocol
      params:
        - profile
        - results/index.yaml:
            - specs.${key}
      outs:
        - figures/${key}.png:
            cache: false
        - figures/${key}.pdf:
            cache: false

  # episodes@<group>: right after run@<group>, the training episodes of its runs (their
  # episodes.csv artifacts in the MLflow store) into results/episodes/<group>.csv.gz (run-length
  # encoded, committed; pipelines/episodes.py). bsuite: the scores from those tables and rlberry's
  # (pipelines/rlberry_peers.py, a venv of its own); beyond: the figures and reports/beyond.md.
  episodes:
    foreach: ${episode_groups}
    do:
      cmd: sh pipelines/py -m pipelines.episodes ${item}
      deps:
        - results/${item}/curves.csv.gz   # run@<group>: the runs this reads from the store
      outs:
        - results/episodes/${item}.csv.gz:
            cache: false

  bsuite:   # each bsuite experiment of the index scores its groups: deep_sea, deep_sea_stochastic
    cmd: sh pipelines/py -m pipelines.bsuite
    params:
      - results/index.yaml:
          - bsuite_experiments
    deps:
      - results/episodes
      - results/bsuite/rlberry_ucbvi.csv.gz
      - results/bsuite/rlberry_psrl.csv.gz
      - results/bsuite/rlberry_ucbvi_1000.csv.gz
      - results/bsuite/rlberry_psrl_1000.csv.gz
      - results/bsuite/rlberry_ucbvi_tuned.csv.gz   # the scan's choice (benchmarks/exploration.md, phase 7)
      - results/bsuite/deep_sea_stochastic/rlberry_ucbvi_tuned.csv.gz   # the same, on deep_sea_stochastic
      - adapt/core/envs/deepsea.py
      - pipelines/py
      - pipelines/bsuite.py
      - pipelines/episodes.py
      - pipelines/export.py
      - pipelines/stats.py
    outs:
      - results/bsuite/solutions.csv:
          cache: false
      - results/bsuite/scores.csv:
          cache: false
      - results/bsuite/solutions_unscored.csv:   # sizes outside bsuite's sweep (N = 100)
          cache: false
      - results/bsuite/deep_sea_stochastic/solutions.csv:
          cache: false
      - results/bsuite/deep_sea_stochastic/scores.csv:
          cache: false
      - results/bsuite/deep_sea_stochastic/solutions_unscored.csv:
          cache: false

  beyond:
    cmd: sh pipelines/py -m pipelines.beyond
    deps:
      - results/bsuite/solutions.csv
      - results/bsuite/scores.csv
      - results/bsuite/solutions_unscored.csv
      - results/bsuite/deep_sea_stochastic/solutions.csv
      - results/bsuite/deep_sea_stochastic/scores.csv
      - results/bsuite/deep_sea_stochastic/solutions_unscored.csv
      - pipelines/py
      - pipelines/beyond.py
      - pipelines/bsuite.py
      - pipelines/episodes.py
      - pipelines/plot.py
      - pipelines/export.py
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
      - figures/bsuite_deep_sea_stochastic_episodes.png:
          cache: false
      - figures/bsuite_deep_sea_stochastic_episodes.pdf:
          cache: false
      - figures/bsuite_deep_sea_stochastic_time.png:
          cache: false
      - figures/bsuite_deep_sea_stochastic_time.pdf:
          cache: false
      - reports/beyond.md:
          cache: false

  report:
    cmd: sh pipelines/py -m pipelines.report
    deps:
      - results   # every table (curves, trials, bsuite's) and the index
      - pipelines/py
      - pipelines/claims/rules.py
      - pipelines/claims/statistics.py
      - pipelines/claims/tables.py
      - pipelines/claims/thesis.py
      - pipelines/claims/verdicts.py
      - pipelines/report.py
      - pipelines/index.py      # the claims' groups, the run groups (and, imported, contour and run)
      - pipelines/contour.py
      - pipelines/run.py
      - pipelines/beyond.py
      - pipelines/bsuite.py
      - pipelines/episodes.py
      - pipelines/plot.py
      - pipelines/export.py
      - pipelines/spec.py
      - pipelines/stats.py
      - adapt/run/names.py
      - adapt/conf
    params:
      - profile
    outs:
      - reports/claims.md:
          cache: false
