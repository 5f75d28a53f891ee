# SLURM through submitit (extra `slurm`: pip install -e '.[slurm]'); one trial per array task.
# python -m adapt.train --multirun experiment=<contour preset> hydra/launcher=slurm \
#   hydra.sweeper.n_jobs=32 hydra.launcher.partition=<partition> \
#   hydra.sweeper.storage=postgresql://... (or sqlite on a shared disk; see README, "Sweeps")
# with MLFLOW_TRACKING_URI=http://<mlflow server> exported.
defaults:
  - submitit_slurm

timeout_min: 120
cpus_per_task: 1     # a trial is single-threaded (root key threads=1)
tasks_per_node: 1
mem_gb: 4
nodes: 1
array_parallelism: 64
setup:
  - export MLFLOW_DISABLE_TELEMETRY=true
