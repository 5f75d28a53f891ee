# Ray (hydra-ray-launcher) on an existing Ray cluster. NOT installable with the pinned stack:
# hydra-ray-launcher 1.2.2 requires cloudpickle<3 while joblib 1.6 (hydra-joblib-launcher)
# requires cloudpickle>=3; see README, "Sweeps". Kept so the preset is ready once it installs.
defaults:
  - ray

ray:
  init:
    address: ${oc.env:RAY_ADDRESS,auto}
  remote:
    num_cpus: 1
