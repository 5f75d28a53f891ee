# The method as the thesis writes it (README, "Protocols"): Algorithms 5 and 6 (all data so far,
# plain counts, terminal states absorbing, episodes at the env's own time limit) on bsuite's Deep Sea.
name: text
title: text
caption: text (bsuite Deep Sea, Algorithms 5/6)
