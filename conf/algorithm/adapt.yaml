# ADAPT (thesis Algorithm 6, §3.2.1)
_target_: adapt.algorithms.adapt.ADAPT
objective: consistent   # consistent | printed (the thesis' formula)
batch_size: 4000
epochs: 62
gamma: 0.99
temperature: 1.0
ridge: 0.01
buffer_size: null       # null: all data (Algorithm 6); 10000: the thesis code
offline: false          # true: exploitation-only (§4.1), one dataset of total_timesteps steps
n_envs: 64              # episodes stepped together over the env table (1: env.step one by one)
