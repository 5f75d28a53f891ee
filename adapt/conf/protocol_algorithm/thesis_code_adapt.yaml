# @package _global_
# The thesis code's ADAPT ("Code/ADAPT/ADAPT Tabular.py"): the printed J (M = C^-1 D) fitted on a
# deque of 10,000 transitions trimmed by maxlen and then by the excess of the running total;
# 200-step episodes.
algorithm:
  objective: printed
  buffer_size: 10000
  buffer_trim_excess: true
  max_episode_steps: 200
  absorbing_terminal: false
