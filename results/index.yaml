# Written by `python -m pipelines.index` (the `index` stage of dvc.yaml) from the presets
# adapt/conf/experiment/*.yaml and adapt/version.py: do not edit. dvc.yaml reads it (vars).
for_profile: full
run_groups:
- bsuite_deep_sea
- bsuite_deep_sea_adapt
- bsuite_deep_sea_adapt_bonus
- bsuite_deep_sea_counting
- bsuite_deep_sea_counting_bonus
- bsuite_deep_sea_counting_bonus_n100
- bsuite_deep_sea_n100
- bsuite_deep_sea_ppo_1000
- bsuite_deep_sea_ppo_n10_26
- bsuite_deep_sea_stochastic
- bsuite_deep_sea_stochastic_adapt
- bsuite_deep_sea_stochastic_ppo_1000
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
table_groups:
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
episode_groups:
- bsuite_deep_sea
- bsuite_deep_sea_adapt
- bsuite_deep_sea_adapt_bonus
- bsuite_deep_sea_counting
- bsuite_deep_sea_counting_bonus
- bsuite_deep_sea_counting_bonus_n100
- bsuite_deep_sea_n100
- bsuite_deep_sea_ppo_1000
- bsuite_deep_sea_ppo_n10_26
- bsuite_deep_sea_stochastic
- bsuite_deep_sea_stochastic_adapt
- bsuite_deep_sea_stochastic_ppo_1000
bsuite_experiments:
  deep_sea:
  - bsuite_deep_sea
  - bsuite_deep_sea_adapt
  - bsuite_deep_sea_adapt_bonus
  - bsuite_deep_sea_counting
  - bsuite_deep_sea_counting_bonus
  - bsuite_deep_sea_counting_bonus_n100
  - bsuite_deep_sea_n100
  - bsuite_deep_sea_ppo_1000
  - bsuite_deep_sea_ppo_n10_26
  deep_sea_stochastic:
  - bsuite_deep_sea_stochastic
  - bsuite_deep_sea_stochastic_adapt
  - bsuite_deep_sea_stochastic_ppo_1000
figures:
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
contours:
  fig4_09:
    a: fig4_09
    b: fig4_09
    panels:
    - fig4_09
  fig4_14:
    a: fig4_14
    b: fig4_15
    panels:
    - fig4_14
    - fig4_15
  fig4_15:
    a: fig4_14
    b: fig4_15
    panels:
    - fig4_14
    - fig4_15
  fig4_16:
    a: fig4_16
    b: fig4_17
    panels:
    - fig4_16
    - fig4_17
  fig4_17:
    a: fig4_16
    b: fig4_17
    panels:
    - fig4_16
    - fig4_17
  fig4_18:
    a: fig4_18
    b: fig4_22
    panels:
    - fig4_18
    - fig4_22
  fig4_19:
    a: fig4_19
    b: fig4_23
    panels:
    - fig4_19
    - fig4_23
  fig4_20:
    a: fig4_20
    b: fig4_24
    panels:
    - fig4_20
    - fig4_24
  fig4_21:
    a: fig4_21
    b: fig4_25
    panels:
    - fig4_21
    - fig4_25
  fig4_22:
    a: fig4_18
    b: fig4_22
    panels:
    - fig4_18
    - fig4_22
  fig4_23:
    a: fig4_19
    b: fig4_23
    panels:
    - fig4_19
    - fig4_23
  fig4_24:
    a: fig4_20
    b: fig4_24
    panels:
    - fig4_20
    - fig4_24
  fig4_25:
    a: fig4_21
    b: fig4_25
    panels:
    - fig4_21
    - fig4_25
  fig4_29:
    a: fig4_29
    b: fig4_29
    panels:
    - fig4_29
  fig4_30:
    a: fig4_30
    b: fig4_30
    panels:
    - fig4_30
  fig4_39:
    a: fig4_39
    b: fig4_39
    panels:
    - fig4_39
run:
  bsuite_deep_sea:
    jobs: c86cd10903ed4a4b
    count: 105
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.envs.deepsea.BsuiteSolved
    - adapt.core.exploration.Bonus
    - adapt.core.features.onehot.OneHotFeatures
    - torch.optim.Adam
  bsuite_deep_sea_adapt:
    jobs: 2d8c24ee08668173
    count: 105
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.envs.deepsea.BsuiteSolved
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - torch.optim.Adam
  bsuite_deep_sea_adapt_bonus:
    jobs: 2d0dad21fbe110a4
    count: 105
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.envs.deepsea.BsuiteSolved
    - adapt.core.exploration.Bonus
    - adapt.core.features.onehot.OneHotFeatures
    - torch.optim.Adam
  bsuite_deep_sea_counting:
    jobs: af722920dbc4cad7
    count: 105
    version: '1'
    components:
    - adapt.core.algorithms.counting.Counting
    - adapt.core.envs.deepsea.BsuiteSolved
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - torch.optim.Adam
  bsuite_deep_sea_counting_bonus:
    jobs: f323481551e99473
    count: 210
    version: '1'
    components:
    - adapt.core.algorithms.counting.Counting
    - adapt.core.envs.deepsea.BsuiteSolved
    - adapt.core.exploration.Bonus
    - adapt.core.features.onehot.OneHotFeatures
    - torch.optim.Adam
  bsuite_deep_sea_counting_bonus_n100:
    jobs: 04b034d3d8aa59f1
    count: 5
    version: '1'
    components:
    - adapt.core.algorithms.counting.Counting
    - adapt.core.envs.deepsea.BsuiteSolved
    - adapt.core.exploration.Bonus
    - adapt.core.features.onehot.OneHotFeatures
    - torch.optim.Adam
  bsuite_deep_sea_n100:
    jobs: a38966ccba61884d
    count: 5
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.envs.deepsea.BsuiteSolved
    - adapt.core.exploration.Bonus
    - adapt.core.features.onehot.OneHotFeatures
    - torch.optim.Adam
  bsuite_deep_sea_ppo_1000:
    jobs: 24988a45e91abaeb
    count: 60
    version: '1'
    components:
    - adapt.core.algorithms.sb3.StableBaselinesAgent
    - adapt.core.envs.deepsea.BsuiteSolved
    - adapt.core.features.onehot.OneHotFeatures
    - stable_baselines3.PPO
    - torch.optim.Adam
  bsuite_deep_sea_ppo_n10_26:
    jobs: ee1059d7a5629ea1
    count: 45
    version: '1'
    components:
    - adapt.core.algorithms.sb3.StableBaselinesAgent
    - adapt.core.envs.deepsea.BsuiteSolved
    - adapt.core.features.onehot.OneHotFeatures
    - stable_baselines3.PPO
    - torch.optim.Adam
  bsuite_deep_sea_stochastic:
    jobs: 562e8e6476d2ec2a
    count: 105
    version: '1'
    components:
    - adapt.core.algorithms.counting.Counting
    - adapt.core.envs.deepsea.BsuiteSolved
    - adapt.core.exploration.Bonus
    - adapt.core.features.onehot.OneHotFeatures
    - torch.optim.Adam
  bsuite_deep_sea_stochastic_adapt:
    jobs: 6df98d68ea5ae362
    count: 105
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.envs.deepsea.BsuiteSolved
    - adapt.core.exploration.Bonus
    - adapt.core.features.onehot.OneHotFeatures
    - torch.optim.Adam
  bsuite_deep_sea_stochastic_ppo_1000:
    jobs: 80f1883cd44aefa6
    count: 105
    version: '1'
    components:
    - adapt.core.algorithms.sb3.StableBaselinesAgent
    - adapt.core.envs.deepsea.BsuiteSolved
    - adapt.core.features.onehot.OneHotFeatures
    - stable_baselines3.PPO
    - torch.optim.Adam
  fig4_01:
    jobs: ea531fcd856e1794
    count: 120
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - torch.optim.Adam
    - torch.optim.SGD
  fig4_02:
    jobs: 83534eff18a8463a
    count: 90
    version: '1'
    components:
    - adapt.core.algorithms.counting.Counting
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - torch.optim.Adam
    - torch.optim.SGD
  fig4_03:
    jobs: 7d009428c3e90d15
    count: 150
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - torch.optim.Adam
  fig4_04:
    jobs: b7d7277ca1c24684
    count: 120
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - torch.optim.Adam
  fig4_05:
    jobs: 831bdc04322f02c7
    count: 60
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - torch.optim.Adam
  fig4_06:
    jobs: ae2e9fa284cb1949
    count: 120
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - torch.optim.Adam
  fig4_07:
    jobs: 42a0c41d79b1823e
    count: 120
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - torch.optim.Adam
  fig4_08:
    jobs: 3a3eef597302cd9c
    count: 120
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - torch.optim.Adam
  fig4_10:
    jobs: 7f700d529f6fe065
    count: 60
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.algorithms.reinforce.Reinforce
    - adapt.core.algorithms.sb3.StableBaselinesAgent
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - stable_baselines3.A2C
    - stable_baselines3.PPO
    - torch.optim.Adam
  fig4_11:
    jobs: b4f0fdd6f856c0b9
    count: 60
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.algorithms.reinforce.Reinforce
    - adapt.core.algorithms.sb3.StableBaselinesAgent
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - stable_baselines3.A2C
    - stable_baselines3.PPO
    - torch.optim.Adam
  fig4_12:
    jobs: 4a67d8e10d269f22
    count: 60
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.algorithms.reinforce.Reinforce
    - adapt.core.algorithms.sb3.StableBaselinesAgent
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - stable_baselines3.A2C
    - stable_baselines3.PPO
    - torch.optim.Adam
  fig4_27:
    jobs: 5e4e50a826fb297f
    count: 120
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.algorithms.reinforce.Reinforce
    - adapt.core.algorithms.sb3.StableBaselinesAgent
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - stable_baselines3.A2C
    - stable_baselines3.PPO
    - torch.optim.Adam
  fig4_28:
    jobs: 909f8c3e575be491
    count: 120
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.algorithms.reinforce.Reinforce
    - adapt.core.algorithms.sb3.StableBaselinesAgent
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - stable_baselines3.A2C
    - stable_baselines3.PPO
    - torch.optim.Adam
  fig4_31:
    jobs: 0d46339f011a696e
    count: 120
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.algorithms.reinforce.Reinforce
    - adapt.core.algorithms.sb3.StableBaselinesAgent
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - stable_baselines3.A2C
    - stable_baselines3.PPO
    - torch.optim.Adam
  fig4_32:
    jobs: 304bac3a2449231f
    count: 120
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.algorithms.reinforce.Reinforce
    - adapt.core.algorithms.sb3.StableBaselinesAgent
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - stable_baselines3.A2C
    - stable_baselines3.PPO
    - torch.optim.Adam
  fig4_34:
    jobs: 89f804055809259f
    count: 30
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.algorithms.reinforce.Reinforce
    - adapt.core.algorithms.sb3.StableBaselinesAgent
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - stable_baselines3.A2C
    - stable_baselines3.PPO
    - torch.optim.Adam
  fig4_35:
    jobs: 2221bf0cb53fcd02
    count: 120
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.exploration.NoExploration
    - adapt.core.features.rff.RandomFourierFeatures
    - torch.optim.Adam
  fig4_37:
    jobs: 4a16b2abf4b10b9a
    count: 40
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.exploration.NoExploration
    - adapt.core.features.rff.RandomFourierFeatures
    - torch.optim.Adam
  fig4_40:
    jobs: 02bfe820d0242d46
    count: 40
    version: '1'
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.sb3.StableBaselinesAgent
    - adapt.core.exploration.NoExploration
    - adapt.core.features.rff.RandomFourierFeatures
    - stable_baselines3.A2C
    - stable_baselines3.PPO
    - torch.optim.Adam
sweep:
  fig4_09:
    studies: a7e0f6e2bdeb4b05
    count: 3
    version: 1+hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper=2
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper
    - torch.optim.Adam
  fig4_14: &id001
    studies: f0fd068a9a049fcd
    count: 5
    version: 1+hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper=2
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper
    - torch.optim.Adam
  fig4_15: *id001
  fig4_16: &id002
    studies: 0e6bc66aa5904331
    count: 5
    version: 1+hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper=2
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper
    - torch.optim.Adam
  fig4_17: *id002
  fig4_18: &id003
    studies: f21e18f52655c974
    count: 5
    version: 1+hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper=2
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper
    - torch.optim.Adam
  fig4_19: &id004
    studies: 663e1fdc1c7f08f1
    count: 5
    version: 1+hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper=2
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper
    - torch.optim.Adam
  fig4_20: &id005
    studies: f8429bc2948dcfee
    count: 5
    version: 1+hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper=2
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper
    - torch.optim.Adam
  fig4_21: &id006
    studies: 7750bc261e6210e3
    count: 5
    version: 1+hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper=2
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.algorithms.counting.Counting
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper
    - torch.optim.Adam
  fig4_22: *id003
  fig4_23: *id004
  fig4_24: *id005
  fig4_25: *id006
  fig4_29:
    studies: b20b973b7ccb45d9
    count: 3
    version: 1+hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper=2
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper
    - torch.optim.Adam
  fig4_30:
    studies: bba235f5503aea68
    count: 3
    version: 1+hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper=2
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.exploration.NoExploration
    - adapt.core.features.onehot.OneHotFeatures
    - hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper
    - torch.optim.Adam
  fig4_39:
    studies: ebfa226f95dd98be
    count: 2
    version: 1+hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper=2
    components:
    - adapt.core.algorithms.adapt.ADAPT
    - adapt.core.exploration.NoExploration
    - adapt.core.features.rff.RandomFourierFeatures
    - hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper
    - torch.optim.Adam
specs:
  fig4_01:
    title: 'Figure 4.1: ADAPT: SGD versus Adam (exploitation-only)'
    panels:
    - env.id
    curves:
    - label
    - optimizer._target_
    xlabel: Epochs
  fig4_02:
    title: 'Figure 4.2: Counting Algorithm: SGD versus Adam (exploitation-only)'
    panels:
    - env.id
    curves:
    - label
    - optimizer._target_
    xlabel: Epochs
  fig4_03:
    title: 'Figure 4.3: Frozen Lake sample efficiency'
    panels:
    - total_timesteps
    xlabel: Epochs
  fig4_04:
    title: 'Figure 4.4: Cliff Walking sample efficiency'
    panels:
    - total_timesteps
    xlabel: Epochs
  fig4_05:
    title: 'Figure 4.5: Taxi sample efficiency'
    panels:
    - total_timesteps
    xlabel: Epochs
  fig4_06:
    title: 'Figure 4.6: Frozen Lake (learning rates)'
    panels:
    - label
    curves:
    - optimizer.lr
    xlabel: Epochs
  fig4_07:
    title: 'Figure 4.7: Cliff Walking (learning rates)'
    panels:
    - label
    curves:
    - optimizer.lr
    xlabel: Epochs
  fig4_08:
    title: 'Figure 4.8: Taxi (learning rates)'
    panels:
    - label
    curves:
    - optimizer.lr
    xlabel: Epochs
  fig4_09:
    contour: true
    title: 'Figure 4.9: Contour plots of the counting (LHS) and ADAPT (RHS) algorithms'
  fig4_10:
    title: 'Figure 4.10: Frozen Lake Comparison'
  fig4_11:
    title: 'Figure 4.11: Cliff Walking Comparison'
  fig4_12:
    title: 'Figure 4.12: Taxi sample efficiency'
  fig4_14:
    contour: true
    title: 'Figure 4.14: Counting (N=5) (lr=0.01)'
  fig4_15:
    contour: true
    title: 'Figure 4.15: ADAPT (N=5) (lr=0.01)'
  fig4_16:
    contour: true
    title: 'Figure 4.16: Counting (N=6) (lr=0.01)'
  fig4_17:
    contour: true
    title: 'Figure 4.17: ADAPT (N=6) (lr=0.01)'
  fig4_18:
    contour: true
    title: 'Figure 4.18: Counting (N=7) (lr=0.01)'
  fig4_19:
    contour: true
    title: 'Figure 4.19: Counting (N=8) (lr=0.01)'
  fig4_20:
    contour: true
    title: 'Figure 4.20: Counting (N=9) (lr=0.01)'
  fig4_21:
    contour: true
    title: 'Figure 4.21: Counting (N=10) (lr=0.0015)'
  fig4_22:
    contour: true
    title: 'Figure 4.22: ADAPT (N=7) (lr=0.01)'
  fig4_23:
    contour: true
    title: 'Figure 4.23: ADAPT (N=8) (lr=0.01)'
  fig4_24:
    contour: true
    title: 'Figure 4.24: ADAPT (N=9) (lr=0.01)'
  fig4_25:
    contour: true
    title: 'Figure 4.25: ADAPT (N=10) (lr=0.0015)'
  fig4_27:
    title: 'Figure 4.27: Average Reward Comparison (N=9)'
    panels:
    - protocol.name
    xlabel: Episodes
    per_episode: true
    success: true
  fig4_28:
    title: 'Figure 4.28: Average Reward Comparison (N=10)'
    panels:
    - protocol.name
    xlabel: Episodes
    per_episode: true
    success: true
  fig4_29:
    contour: true
    title: 'Figure 4.29: ADAPT (N=11) (lr=0.0012)'
  fig4_30:
    contour: true
    title: 'Figure 4.30: ADAPT (N=12) (lr=0.001)'
  fig4_31:
    title: 'Figure 4.31: Average Performance Comparison (N=11)'
    panels:
    - protocol.name
    xlabel: Episodes
    per_episode: true
    success: true
  fig4_32:
    title: 'Figure 4.32: Average Performance Comparison (N=12)'
    panels:
    - protocol.name
    xlabel: Episodes
    per_episode: true
    success: true
  fig4_34:
    title: 'Figure 4.34: River Swim'
    success: true
  fig4_35:
    title: 'Figure 4.35: Average J versus number of epochs (lr=0.01)'
    panels:
    - label
    curves:
    - features.kernel
    - features.sine
    metric: train/objective
    xlabel: Epochs
    ylabel: Average J
    optimum: false
    curve_name: kernel
  fig4_36:
    title: 'Figure 4.36: Average Reward versus number of epochs (lr=0.01)'
    panels:
    - label
    curves:
    - features.kernel
    - features.sine
    metric: eval/return
    xlabel: Epochs
    curve_name: kernel
  fig4_37:
    title: 'Figure 4.37: Average J versus number of epochs (gaussian2)'
    panels:
    - label
    curves:
    - optimizer.lr
    metric: train/objective
    xlabel: Epochs
    ylabel: Average J
    optimum: false
  fig4_38:
    title: 'Figure 4.38: Average Reward versus number of epochs (gaussian2)'
    panels:
    - label
    curves:
    - optimizer.lr
    metric: eval/return
    xlabel: Epochs
  fig4_39:
    contour: true
    title: 'Figure 4.39: Temperature Control Environment: Contour Plot'
  fig4_40:
    title: 'Figure 4.40: Temperature Control: Performance Comparison'
benchmark_kinds:
  one-hot-offline-adapt: fig4_07
  one-hot-offline-counting: fig4_08
  deep-sea-comparison: fig4_28
  river-swim: fig4_34
  rff-offline: fig4_35
  rff-online: fig4_40
claims:
  fig4_01:
    claims:
      1: true
    env: adapt/DeepSea-v0
    n: 10
    algorithm: adapt
  fig4_02:
    claims:
      1: true
    env: adapt/DeepSea-v0
    n: 10
    algorithm: counting
  fig4_03:
    claims:
      2: true
    env: FrozenLake-v1
    n: 4
    algorithm: adapt
  fig4_04:
    claims:
      2: true
    env: CliffWalking-v1
    n: null
    algorithm: adapt
  fig4_05:
    claims:
      2: true
    env: Taxi-v4
    n: null
    algorithm: adapt
  fig4_06:
    claims:
      3: true
    env: FrozenLake-v1
    n: 4
    algorithm: adapt
  fig4_07:
    claims:
      3: true
    env: CliffWalking-v1
    n: null
    algorithm: adapt
  fig4_08:
    claims:
      3: true
    env: Taxi-v4
    n: null
    algorithm: adapt
  fig4_09:
    claims:
      4: true
    env: FrozenLake-v1
    n: 4
    algorithm: adapt
  fig4_10:
    claims:
      5: true
    env: FrozenLake-v1
    n: 4
    algorithm: adapt
  fig4_11:
    claims:
      5: true
    env: CliffWalking-v1
    n: null
    algorithm: adapt
  fig4_12:
    claims:
      5: true
    env: Taxi-v4
    n: null
    algorithm: adapt
  fig4_14:
    claims:
      6: true
    env: adapt/DeepSea-v0
    n: 5
    algorithm: counting
  fig4_15:
    claims:
      6: true
    env: adapt/DeepSea-v0
    n: 5
    algorithm: adapt
  fig4_16:
    claims:
      6: true
    env: adapt/DeepSea-v0
    n: 6
    algorithm: counting
  fig4_17:
    claims:
      6: true
    env: adapt/DeepSea-v0
    n: 6
    algorithm: adapt
  fig4_18:
    claims:
      6: true
    env: adapt/DeepSea-v0
    n: 7
    algorithm: counting
  fig4_19:
    claims:
      6: true
    env: adapt/DeepSea-v0
    n: 8
    algorithm: counting
  fig4_20:
    claims:
      6: true
    env: adapt/DeepSea-v0
    n: 9
    algorithm: counting
  fig4_21:
    claims:
      6: true
    env: adapt/DeepSea-v0
    n: 10
    algorithm: counting
  fig4_22:
    claims:
      6: true
    env: adapt/DeepSea-v0
    n: 7
    algorithm: adapt
  fig4_23:
    claims:
      6: true
    env: adapt/DeepSea-v0
    n: 8
    algorithm: adapt
  fig4_24:
    claims:
      6: true
    env: adapt/DeepSea-v0
    n: 9
    algorithm: adapt
  fig4_25:
    claims:
      6: true
    env: adapt/DeepSea-v0
    n: 10
    algorithm: adapt
  fig4_27:
    claims:
      7: true
      13: true
      14: true
    env: adapt/DeepSea-v0
    n: 9
    algorithm: adapt
  fig4_28:
    claims:
      7: true
      13: true
      14: true
    env: adapt/DeepSea-v0
    n: 10
    algorithm: adapt
  fig4_31:
    claims:
      8: true
      13: true
      14: true
    env: adapt/DeepSea-v0
    n: 11
    algorithm: adapt
  fig4_32:
    claims:
      8: true
      13: true
      14: true
    env: adapt/DeepSea-v0
    n: 12
    algorithm: adapt
  fig4_34:
    claims:
      9: true
    env: adapt/RiverSwim-v0
    n: 6
    algorithm: adapt
  fig4_35:
    claims:
      10: rff variants
    env: adapt/TemperatureControl-v0
    n: null
    algorithm: adapt
  fig4_37:
    claims:
      10: learning rates
    env: adapt/TemperatureControl-v0
    n: null
    algorithm: adapt
  fig4_39:
    claims:
      11: true
    env: adapt/TemperatureControl-v0
    n: null
    algorithm: adapt
  fig4_40:
    claims:
      12: true
    env: adapt/TemperatureControl-v0
    n: null
    algorithm: adapt
