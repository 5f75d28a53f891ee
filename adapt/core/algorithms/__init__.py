"""The agents: ADAPT, Counting, REINFORCE-squaremax and stable-baselines3's PPO/A2C, each a
class that a config names by ``_target_`` (``adapt/conf/algorithm/<name>.yaml``) implementing
the ``Agent`` interface of :mod:`adapt.core.algorithms.base`."""
