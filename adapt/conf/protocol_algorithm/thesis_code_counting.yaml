# @package _global_
# The thesis code's Counting ("Code/Counting/Counting Algorithm.ipynb", sample_steps): each batch's
# counts start at 1 for every (s, a, s') and are summed over batches; 200-step episodes.
algorithm:
  pseudo_count: 1.0
  pseudo_count_per_batch: true
  max_episode_steps: 200
  absorbing_terminal: false
