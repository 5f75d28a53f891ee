"""``python -m adapt.train env=<env> n=<size> algorithm=<alg> ...``: one run, tracked in MLflow.

The command line of :mod:`adapt.run.cli` (Hydra's ``@hydra.main`` on ``adapt/conf/train.yaml``).
"""

from adapt.run.cli import cli

if __name__ == "__main__":
    cli()
