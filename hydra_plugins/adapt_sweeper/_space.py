"""Hydra's sweep syntax as Optuna distributions: ``int(interval(a, b))``, ``interval(a, b)``,
``tag(log, interval(a, b))``, ``range(a, b[, step])`` and ``choice(...)`` (as the Optuna sweeper
plugin reads them), parsed with Hydra's public :class:`OverridesParser`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import optuna
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Override, Transformer
from optuna.distributions import (
    BaseDistribution,
    CategoricalDistribution,
    FloatDistribution,
    IntDistribution,
)


def _choices(override: Override) -> CategoricalDistribution:
    values = list(override.sweep_iterator(transformer=Transformer.encode))
    for value in values:
        if not isinstance(value, str | int | float | bool | type(None)):
            raise ValueError(f"{override.input_line}: a choice must be str, int, float, bool, null")
    return CategoricalDistribution(values)


def distribution(override: Override) -> BaseDistribution:
    """The Optuna distribution of one sweep override."""
    value = override.value()
    if override.is_choice_sweep():
        return _choices(override)
    if override.is_range_sweep():
        if value.shuffle:
            return _choices(override)
        if any(isinstance(v, float) for v in (value.start, value.stop, value.step)):
            return FloatDistribution(value.start, value.stop, step=value.step)
        return IntDistribution(int(value.start), int(value.stop), step=int(value.step))
    if override.is_interval_sweep():
        integers = isinstance(value.start, int) and isinstance(value.end, int)
        log = "log" in value.tags
        if integers:
            return IntDistribution(value.start, value.end, log=log)
        return FloatDistribution(value.start, value.end, log=log)
    raise ValueError(f"{override.input_line}: not a sweep Optuna can search")


def parse(arguments: Sequence[str]) -> tuple[dict[str, BaseDistribution], dict[str, str]]:
    """The search space and the fixed overrides of ``key=value`` arguments (a fixed value of a
    key removes it from the search space)."""
    space: dict[str, BaseDistribution] = {}
    fixed: dict[str, str] = {}
    for override in OverridesParser.create().parse_overrides(list(arguments)):
        key = override.get_key_element()
        if override.is_sweep_override():
            space[key] = distribution(override)
        else:
            fixed[key] = override.get_value_element_as_str()
    for key in fixed:
        space.pop(key, None)
    return space, fixed


def suggest(trial: optuna.Trial, name: str, dist: BaseDistribution) -> Any:
    """``trial.suggest_*`` for ``dist`` (the public way to draw a parameter)."""
    if isinstance(dist, CategoricalDistribution):
        return trial.suggest_categorical(name, dist.choices)
    if isinstance(dist, IntDistribution):
        if dist.log:
            return trial.suggest_int(name, dist.low, dist.high, log=True)
        return trial.suggest_int(name, dist.low, dist.high, step=dist.step)
    if isinstance(dist, FloatDistribution):
        return trial.suggest_float(name, dist.low, dist.high, step=dist.step, log=dist.log)
    raise TypeError(f"{name}: unsupported distribution {dist}")


def extremes(dist: BaseDistribution) -> list[Any]:
    """The values a trial may take at the edges of ``dist`` (checked before any trial)."""
    if isinstance(dist, CategoricalDistribution):
        return list(dist.choices)
    return [dist.low, dist.high]


def describe(dist: BaseDistribution) -> str:
    """A distribution as sweep syntax, e.g. ``int(interval(100, 5000))``."""
    if isinstance(dist, CategoricalDistribution):
        return "choice(" + ", ".join(str(c) for c in dist.choices) + ")"
    step = getattr(dist, "step", None)
    kind = "int" if isinstance(dist, IntDistribution) else "float"
    text = f"{kind}(interval({dist.low}, {dist.high}))"
    if step not in (None, 1):
        text = f"range({dist.low}, {dist.high}, step={step})"
    return f"tag(log, {text})" if getattr(dist, "log", False) else text
