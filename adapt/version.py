"""The results version: what the committed results (``results/``) were computed by.

A job's results are keyed by its resolved config and by this version, never by the text of the
code: a change of the code that keeps every golden run's numbers (``tests/goldens/``,
CONTRIBUTING.md) keeps every result, and one that changes them must bump a version here.

``"*"`` is the version of the whole core. A change that touches one component only (a class the
configs name as a ``_target_`` or ``algorithm_class``, such as
``adapt.core.features.rff.RandomFourierFeatures``) bumps that component's own entry instead (add
it, at 2), so that only the jobs whose configs name it are re-run. :func:`job_version` is the
version of one job; ``python -m pipelines.index --stale`` lists the stages a bump makes stale.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping

#: component → version ("*": everything; the DVC stages and MLflow job matching read this)
RESULTS_VERSION: dict[str, int] = {
    "*": 1,
    # 2: Optuna 2.10.1 -> 4.9.0 (issue 36). The same seeds propose the same 10 random start-up
    # trials of a study; TPE's proposals from trial 10 on differ, so every study's trials do.
    "hydra_plugins.adapt_sweeper.sweeper.AdaptOptunaSweeper": 2,
}


#: config keys added after results were computed, each with the (flattened) value at which it
#: reproduces them: a job's identity (:func:`job_key`, the index's study configs)
#: leaves such a key out at that value, so adding it with that default stales no result. A
#: key's entry is added with the key; ``tests/test_goldens.py`` re-runs, with the key set to
#: it, every golden recorded without the key (the class's default must be that value).
NEUTRAL_VALUES: dict[str, str] = {}

#: as :data:`NEUTRAL_VALUES`, for a key added later to one component's config only (a class or
#: an env id the configs name, as in :data:`RESULTS_VERSION`), e.g. while another component's
#: jobs already had it: left out at its neutral value of the jobs that name the component only.
COMPONENT_NEUTRAL_VALUES: dict[str, dict[str, str]] = {
    # ADAPT's natural steps (issue 33; Counting's since issue 14): null, the optimizer's steps
    "adapt.core.algorithms.adapt.ADAPT": {"algorithm.natural_step": "None"},
    # Deep Sea's stochastic mode (bsuite's deep_sea_stochastic, issue 33); the thesis code's
    # variant (protocol=thesis_code) inherits the key and has the deterministic mode only
    "adapt/DeepSea-v0": {"env.deterministic": "True"},
    "adapt/DeepSeaThesisCode-v0": {"env.deterministic": "True"},
}


def identity(
    params: Mapping[str, str],
    neutral: Mapping[str, str] = NEUTRAL_VALUES,
    component_neutral: Mapping[str, Mapping[str, str]] = COMPONENT_NEUTRAL_VALUES,
) -> dict:
    """A flattened resolved config without the keys at their neutral value (:data:`NEUTRAL_VALUES`,
    and :data:`COMPONENT_NEUTRAL_VALUES` of the components it names): what decides a job's
    results, beside its results version."""
    used = {str(value) for value in params.values()}
    left_out = dict(neutral)
    for component, values in component_neutral.items():
        if component in used:
            left_out.update(values)
    return {key: value for key, value in params.items() if left_out.get(key) != value}


def job_version(params: Mapping[str, str], versions: Mapping[str, int] = RESULTS_VERSION) -> str:
    """The results version of a job from its flattened resolved config: ``"1"``, or with the
    components it uses that have their own entry, ``"1+adapt.core.features.rff.…=2"``."""
    used = {str(value) for value in params.values()}
    own = sorted(f"{name}={versions[name]}" for name in versions if name != "*" and name in used)
    return "+".join([str(versions["*"]), *own])


def job_key(params: Mapping[str, str]) -> str:
    """A short stable id of a resolved, flattened config (without its keys at their neutral value,
    :func:`identity`): the pipeline's job, and a run's tag ``job.key``."""
    blob = json.dumps(identity(params), sort_keys=True, separators=(",", ":"))
    return hashlib.sha1(blob.encode()).hexdigest()[:16]
