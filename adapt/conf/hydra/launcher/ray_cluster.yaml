# Ray on an existing cluster (extra `cluster`; `ray start --head` and workers, README "Several
# machines"). `hydra/launcher=ray` (the plugin's own config) starts a Ray on this machine instead.
#   RAY_ADDRESS=<head>:6379 python -m adapt.train --multirun experiment=<contour preset> \
#     hydra/launcher=ray_cluster hydra.sweeper.n_jobs=<trials per batch> \
#     hydra.sweeper.storage=postgresql://<role>@<db host>/<db>
# with MLFLOW_TRACKING_URI=http://<mlflow server> exported and the cluster's token in
# ~/.ray/auth_token (or $RAY_AUTH_TOKEN_PATH). Every node runs this checkout's environment.
# Each trial is a Ray task with one CPU; Ray reuses its worker processes across trials.
defaults:
  - ray

ray:
  init:
    address: ${oc.env:RAY_ADDRESS,auto}
    # hydra-ray-launcher 1.2.2 passes object_store_memory unless set; ray.init refuses it when
    # joining an existing cluster (Hydra issue 2893): null keeps the cluster's own setting
    object_store_memory: null
    # Ray workers take their environment from `ray start`, not from the sweep: the sweep's
    # MLflow store and default-store folder go with the job. Credentials never pass through
    # Ray: each node reads MLFLOW_TRACKING_USERNAME/PASSWORD from its own environment.
    runtime_env:
      env_vars:
        MLFLOW_TRACKING_URI: ${adapt.tracking_uri:}
        ADAPT_HOME: ${oc.env:ADAPT_HOME,""}
        MLFLOW_DISABLE_TELEMETRY: "true"
        OMP_NUM_THREADS: "1"
        # the driver's AVX2 kernels (adapt/cpu_dispatch.py): a Ray worker loads numpy itself,
        # before any task imports adapt, so the pins must be in its environment from the start
        ATEN_CPU_CAPABILITY: ${adapt.cpu_pin:ATEN_CPU_CAPABILITY}
        NPY_DISABLE_CPU_FEATURES: ${adapt.cpu_pin:NPY_DISABLE_CPU_FEATURES}
        OPENBLAS_CORETYPE: ${adapt.cpu_pin:OPENBLAS_CORETYPE}
  remote:
    num_cpus: 1   # a trial is single-threaded (root key threads=1)
