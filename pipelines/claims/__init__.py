"""The claims of ``reports/claims.md``: a generic engine, and the thesis' claims written in it.

The engine knows no thesis figure:

* :mod:`~pipelines.claims.tables`: which runs a check reads (:class:`~.tables.Runs`,
  :class:`~.tables.Study`) from the tables under ``results/`` (:class:`~.tables.Tables`), and
  which value of each (:class:`~.tables.Value`);
* :mod:`~pipelines.claims.statistics`: what it computes from them (an estimate with its 95%
  interval);
* :mod:`~pipelines.claims.rules`: how an estimate is decided (supported, contradicted,
  undecided), each rule stating itself from its thresholds;
* :mod:`~pipelines.claims.verdicts`: checks, claims and their verdicts per scope.

:mod:`~pipelines.claims.thesis` holds the thesis' claims: their words and quotes, the checks
each makes and the thresholds of their rules. The groups a claim reads are not named there:
each preset says which claims it takes part in (``pipeline.claims``), and the checks are built
from what the index (``results/index.yaml``) says of those presets (env, N, algorithm).
"""
