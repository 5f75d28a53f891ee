# Golden run rff_online_printed (pipelines/goldens.py): the run of results/fig4_40/curves.csv.gz where the columns equal `where`,
# re-run for its first `checkpoints` evaluation points. Written by `python -m pipelines.goldens record`.
group: fig4_40
where:
  label: adapt-printed
  seed: '0'
checkpoints: 3
results_version: '1'
values:
  eval/optimal_return:
    0: -12.6
  eval/return:
    0: -55.0
    4000: -10.3
    8000: -10.3
  train/episode_return:
    4000: -78.05882352941177
    8000: -65.5
  train/objective:
    0: -228.9679162127956
    1: -222.96781027449487
    2: -217.19953781922072
    3: -211.66175236044035
    4: -206.35187091118877
    5: -201.26586740689572
    6: -196.3981808682982
    7: -191.74179948599874
    8: -187.2885498629974
    9: -183.02954794905665
    10: -178.95568847207068
    11: -175.05802275493832
    12: -171.32793237563214
    13: -167.7571060163818
    14: -164.3373974928979
    15: -161.06065452323895
    16: -157.918578564727
    17: -154.90263947407965
    18: -152.00404292253006
    19: -149.21373625864794
    20: -146.52243611672347
    21: -143.92066334098723
    22: -141.39877444989884
    23: -138.94698275809918
    24: -136.55536497917296
    25: -134.2138510175481
    26: -131.9121958329498
    27: -129.63993245362724
    28: -127.38630524833633
    29: -125.14018155237603
    30: -122.88993858374981
    31: -120.62332027506179
    32: -118.32725552214822
    33: -115.98762498038434
    34: -113.58895686408624
    35: -111.11402287230126
    36: -108.54329143408512
    37: -105.85417431933703
    38: -103.01997010467619
    39: -100.00835608454588
    40: -96.77919545819164
    41: -93.2812839322037
    42: -89.44741112428196
    43: -85.18666259354652
    44: -80.37204094221451
    45: -75.70902186727949
    46: -63.9574261544274
    47: -48.696137539813975
    48: -27.816872829697417
    49: 2.957651967878137
    50: 53.521047668334575
    51: 153.06681609929348
    52: 422.2683413881945
    53: 2515.409215929396
    54: -1560.399260427735
    55: -652.2749389866515
    56: -458.07636857179534
    57: -374.68699438982765
    58: -328.60559943211786
    59: -299.4968816533999
    60: -279.5140435684786
    61: -264.99470109249495
    62: -254.00166531716087
    63: -245.41476669375334
    64: -238.54144242674187
    65: -232.93056366066446
    66: -228.27569970117622
    67: -224.36142637277976
    68: -221.03188352457155
    69: -218.17152381522862
    70: -215.69287352891422
    71: -213.52849754432557
    72: -211.62557546121428
    73: -209.94214919455487
    74: -208.44447173547104
    75: -207.10509657425422
    76: -205.9014779511353
    77: -204.8149289913755
    78: -203.82983540259693
    79: -202.93305444508272
    80: -202.11345014522448
    81: -201.3615298401933
    82: -200.669157386516
    83: -200.02932461518571
    84: -199.43596751496412
    85: -198.8838173450671
    86: -198.3682793696831
    87: -197.88533292431947
    88: -197.43144867660823
    89: -197.00351992415733
config:
  seed: 0
  n: null
  env_sized: false
  names:
    size: n
    objective: printed
    env: temperature
    env_title: Temperature Control
    exploration: none
    algorithm: adapt
    algorithm_title: ADAPT
    features: rff
    optimizer: adam
  total_timesteps: 20000
  experiment_name: fig4_40
  threads: 1
  progress: false
  eval:
    every: 2000
    episodes: 10
    max_steps: 500
    every_epochs: 10
    seed: 1000000
    stop_when: null
  env:
    _target_: gymnasium.make
    id: adapt/TemperatureControl-v0
    low: 15.0
    high: 30.0
    target: 22.5
    tolerance: 0.5
    step_size: 0.25
  algorithm:
    exploration:
      _target_: adapt.core.exploration.NoExploration
    _target_: adapt.core.algorithms.adapt.ADAPT
    objective: printed
    batch_size: 4000
    epochs: 45
    gamma: 0.99
    temperature: 1.0
    ridge: 0.01
    buffer_size: null
    offline: false
    n_envs: 64
    buffer_trim_excess: false
    max_episode_steps: null
    absorbing_terminal: true
    reset_optimizer: false
  features:
    _target_: adapt.core.features.rff.RandomFourierFeatures
    num_features: 30
    kernel: gaussian
    sine: true
    bandwidth: 2.0
    seed: 0
    max_transitions: 100000
  optimizer:
    _target_: torch.optim.Adam
    _partial_: true
    lr: 0.01
  protocol:
    name: text
    title: text
    caption: text (bsuite Deep Sea, Algorithms 5/6)
