"""A sampler seeded per trial, which never proposes a taken parameter set (README, "Sweeps").

Each trial gets a fresh sampler built from the sampler config with a seed derived from
``sampler.seed`` and the trial's *slot*, so the k-th proposal is the same whether the study ran
in one go, resumed, in batches or shared; no private sampler state. A trial's slot is the
smallest not held by another trial (user attr ``slot``; a trial from before slots holds its
number): a trial cut off by an interruption (FAIL with ``fail_reason``, set by the sweeper's
settler, which gives a trial asked before slots its number as its slot) or skipped frees its
slot, so the trial asked after it is proposed as the cut-off one was, and a study continued
after a kill is the study an uninterrupted run gives (one job at a time). Trials take slots in
the order of their numbers (:func:`trials_with_slots`), so sweep processes sharing a study never
take one slot twice. A trial whose objective failed keeps its slot (its proposal would fail
again). The committed studies' FAIL trials, settled before slots, hold their numbers: they
replay as they were run.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from datetime import datetime
from typing import Any

import numpy as np
import optuna
from optuna.distributions import BaseDistribution
from optuna.samplers import BaseSampler, RandomSampler
from optuna.trial import FrozenTrial, TrialState

from adapt.sweeps.studies import SLOT_ATTR, free_slot

log = logging.getLogger(__name__)

#: builds a sampler from its config with the given seed (None: unseeded)
SamplerFactory = Callable[[int | None], BaseSampler]
TAKEN_STATES = (TrialState.COMPLETE, TrialState.PRUNED, TrialState.RUNNING, TrialState.WAITING)
#: the longest wait, in seconds, for a trial asked just before (by another sweep process) to
#: store its slot; a trial asked longer ago without one holds its number (:func:`held_slot`)
SLOT_WAIT = 10.0


def derived_seed(*parts: int) -> int:
    """A 32-bit seed from integers (numpy's SeedSequence)."""
    return int(np.random.SeedSequence([abs(int(p)) for p in parts]).generate_state(1)[0])


def trials_with_slots(
    study: optuna.Study, number: int, wait: float = SLOT_WAIT
) -> list[FrozenTrial]:
    """The study's trials once each RUNNING trial numbered below ``number`` and asked under
    ``wait`` seconds ago holds a slot (user attr ``slot``, stored right after it is asked): trials
    take their slots in the order of their numbers, so two sweep processes on one study never
    take the same freed slot. After ``wait`` seconds the trials as they are."""
    deadline = time.monotonic() + wait
    while True:
        trials = study.get_trials(deepcopy=False)
        now = datetime.now()
        pending = [
            t
            for t in trials
            if t.number < number
            and t.state == TrialState.RUNNING
            and SLOT_ATTR not in t.user_attrs
            and t.datetime_start is not None
            and (now - t.datetime_start).total_seconds() < wait
        ]
        if not pending or time.monotonic() >= deadline:
            return trials
        time.sleep(0.02)


class TrialSeededSampler(BaseSampler):
    """Delegates the trial in slot k (:func:`free_slot`) to ``factory(derived_seed(seed, k))``;
    a complete proposal equal to the parameters of a COMPLETE, PRUNED, RUNNING or WAITING trial
    is drawn again from a sampler with another derived seed (a random one after half of
    ``max_draws``). The sweep stores each trial's slot (:meth:`record_slot`) right after asking
    it."""

    def __init__(
        self,
        factory: SamplerFactory,
        names: Sequence[str],
        seed: int | None,
        max_draws: int = 50,
    ) -> None:
        self.factory = factory
        self.names = list(names)
        self.seed = seed
        self.max_draws = max_draws
        self.repeats_avoided = 0
        self._shared = factory(None) if seed is None else None
        self._by_trial: dict[int, BaseSampler] = {}
        self._slots: dict[int, int] = {}
        #: the delegate's class name (for the MLflow parent run's tags)
        self.kind = type(self._shared or factory(seed)).__name__

    def slot(self, study: optuna.Study, number: int) -> int:
        """Trial ``number``'s slot: chosen at its first proposal, fixed from then on."""
        if number not in self._slots:
            self._slots[number] = free_slot(trials_with_slots(study, number), number)
        return self._slots[number]

    def record_slot(self, study: optuna.Study, trial: optuna.Trial) -> None:
        """Store ``trial``'s slot in the study (user attr ``slot``), for the trials asked next."""
        trial.set_user_attr(SLOT_ATTR, self.slot(study, trial.number))

    def _for(self, study: optuna.Study, number: int) -> BaseSampler:
        if self._shared is not None:
            return self._shared
        if number not in self._by_trial:
            slot = self.slot(study, number)
            self._by_trial[number] = self.factory(derived_seed(self.seed or 0, slot))
        return self._by_trial[number]

    def _redraw(self, study: optuna.Study, number: int, draw: int) -> BaseSampler:
        seed = derived_seed(self.seed or 0, self.slot(study, number), draw + 1)
        if draw < self.max_draws // 2:
            return self.factory(seed)
        return RandomSampler(seed=seed)

    def _taken(self, study: optuna.Study, trial: FrozenTrial) -> set[tuple]:
        return {
            tuple(other.params[n] for n in self.names)
            for other in study.get_trials(deepcopy=False, states=TAKEN_STATES)
            if other.number != trial.number and all(n in other.params for n in self.names)
        }

    def infer_relative_search_space(
        self, study: optuna.Study, trial: FrozenTrial
    ) -> dict[str, BaseDistribution]:
        return self._for(study, trial.number).infer_relative_search_space(study, trial)

    def sample_relative(
        self, study: optuna.Study, trial: FrozenTrial, search_space: dict[str, BaseDistribution]
    ) -> dict[str, Any]:
        params = self._for(study, trial.number).sample_relative(study, trial, search_space)
        if not all(n in params for n in self.names):
            return params
        taken = self._taken(study, trial)
        for draw in range(self.max_draws):
            if tuple(params[n] for n in self.names) not in taken:
                break
            self.repeats_avoided += 1
            sampler = self._redraw(study, trial.number, draw)
            params = sampler.sample_relative(study, trial, search_space)
        return params

    def sample_independent(
        self,
        study: optuna.Study,
        trial: FrozenTrial,
        param_name: str,
        param_distribution: BaseDistribution,
    ) -> Any:
        sampler = self._for(study, trial.number)
        value = sampler.sample_independent(study, trial, param_name, param_distribution)
        others = [n for n in self.names if n != param_name]
        if param_name not in self.names or not all(n in trial.params for n in others):
            return value
        taken = self._taken(study, trial)

        def key(v: Any) -> tuple:
            return tuple(v if n == param_name else trial.params[n] for n in self.names)

        for draw in range(self.max_draws):
            if key(value) not in taken:
                return value
            self.repeats_avoided += 1
            sampler = self._redraw(study, trial.number, draw)
            value = sampler.sample_independent(study, trial, param_name, param_distribution)
        log.warning(
            "trial %d repeats %s: the search space looks exhausted", trial.number, key(value)
        )
        return value

    def after_trial(
        self,
        study: optuna.Study,
        trial: FrozenTrial,
        state: TrialState,
        values: Sequence[float] | None,
    ) -> None:
        """Passed to the trial's delegate, if this process built one (a trial of another
        process, told by the settler, has none here: none is built for it)."""
        delegate = self._shared or self._by_trial.pop(trial.number, None)
        if delegate is not None:
            delegate.after_trial(study, trial, state, values)
        self._slots.pop(trial.number, None)

    def reseed_rng(self) -> None:
        """Nothing to do: every trial's sampler is seeded from its slot."""
