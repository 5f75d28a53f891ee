# What the thesis' published code does (README, "Protocols"): its Deep Sea (N-1 steps, +1 on
# entering the bottom-right cell, action 1 = right), Counting's pseudo-count of 1 per batch summed
# over batches, ADAPT's twice-trimmed 10,000 deque and printed J, episodes capped at 200 steps with
# the env's truncation ignored, and no terminal state in the model. The specialisations are
# conf/protocol_env/thesis_code_<env>.yaml and conf/protocol_algorithm/thesis_code_<algorithm>.yaml.
name: thesis_code
title: thesis code
caption: thesis code (its Deep Sea and algorithms)
