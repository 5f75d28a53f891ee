# Parameters of the DVC pipeline (dvc.yaml; CONTRIBUTING.md, "Run groups").
#
# Each run group is one preset, adapt/conf/experiment/<group>.yaml: its config, and in its
# `pipeline` block its sweeps, what each profile adds to them and the figures drawn from it.
# The `index` stage derives results/index.yaml from the presets; dvc.yaml reads that.
#
# smoke: 2 seeds and small budgets (the whole pipeline in < 30 min on 2 cores; its verdicts are
# not evidence). full: the thesis' seeds, budgets and epochs (hours of CPU; run it stage by stage
# with `dvc repro run@<group>`; an interrupted stage resumes from the runs it already finished).
profile: full
