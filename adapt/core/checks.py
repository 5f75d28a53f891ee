"""What a config value must be, declared where the value is taken.

A constructor states its own rules on its parameters (``gamma: Annotated[float,
number(0, 1)]``; a ``Literal`` or ``bool`` parameter needs none: its type is the rule) and a
structured config on its fields (``field(metadata=rule(integer(1)))``); :func:`rules_of` reads
them back, so :mod:`adapt.run.config` checks a composed config before any compute without a second
list of keys.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import sys
import types
import typing
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Annotated, Any, Literal

__all__ = [
    "BOOLEAN",
    "Annotated",
    "Joint",
    "Rule",
    "integer",
    "joint_rules_of",
    "number",
    "one_of",
    "rule",
    "rules_of",
]


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


@dataclass(frozen=True)
class Rule:
    """``check(value)`` is true for an allowed value; ``allowed`` says which, as a sentence ends."""

    check: Callable[[Any], bool]
    allowed: str

    def or_null(self) -> Rule:
        return Rule(lambda v: v is None or self.check(v), f"{self.allowed} or null")


def integer(minimum: int, maximum: int | None = None, why: str = "") -> Rule:
    """An integer >= ``minimum`` (and <= ``maximum``); ``why``: the bound's reason, said after."""
    if maximum is None:
        return Rule(lambda v: _is_int(v) and v >= minimum, f"an integer >= {minimum}")
    allowed = f"an integer in [{minimum}, {maximum}]" + (f" ({why})" if why else "")
    return Rule(lambda v: _is_int(v) and minimum <= v <= maximum, allowed)


def number(
    low: float, high: float = math.inf, low_open: bool = False, high_open: bool = True
) -> Rule:
    def check(v: Any) -> bool:
        if not _is_number(v):
            return False
        above = v > low if low_open else v >= low
        below = v < high if high_open else v <= high
        return above and below

    left, right = "(" if low_open else "[", ")" if high_open else "]"
    high_text = "inf" if math.isinf(high) else f"{high:g}"
    return Rule(check, f"a number in {left}{low:g}, {high_text}{right}")


def one_of(options: Sequence[str]) -> Rule:
    return Rule(lambda v: v in options, "one of " + ", ".join(options))


BOOLEAN = Rule(lambda v: isinstance(v, bool), "true or false")


@dataclass(frozen=True)
class Joint:
    """A rule on several parameters together, declared by the class that takes them (its
    ``joint_rules``): ``check(**values)`` over ``keys``; a breach names the first key."""

    keys: tuple[str, ...]
    check: Callable[..., bool]
    allowed: str

    def breach(self, values: typing.Mapping[str, Any], prefix: str = "") -> str | None:
        """The one-line complaint (``features.num_features=7: must be even with
        features.sine=true``), or None when the rule holds or a key is absent."""
        if not all(k in values for k in self.keys):
            return None
        if self.check(**{k: values[k] for k in self.keys}):
            return None
        key = self.keys[0]
        return f"{prefix}{key}={values[key]}: must be {self.allowed.format(prefix=prefix)}"


def joint_rules_of(cls: type) -> tuple[Joint, ...]:
    """The class's rules on several parameters at once (none unless it declares them)."""
    return tuple(getattr(cls, "joint_rules", ()))


def check_joint(cls: type, prefix: str = "", **values: Any) -> None:
    """Raise ``ValueError`` with the first breached joint rule of ``cls``."""
    for joint in joint_rules_of(cls):
        complaint = joint.breach(values, prefix)
        if complaint:
            raise ValueError(complaint)


def rule(r: Rule) -> dict[str, Rule]:
    """The ``metadata`` of a dataclass field that must obey ``r``."""
    return {"rule": r}


def _from_type(hint: Any) -> Rule | None:
    """The rule a type states by itself: ``Annotated[T, rule]``, ``Literal[...]``, ``bool``;
    ``X | None`` allows null too."""
    args = typing.get_args(hint)
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType) and type(None) in args:
        inner = [a for a in args if a is not type(None)]
        found = _from_type(inner[0]) if len(inner) == 1 else None
        return found.or_null() if found else None
    if origin is Annotated:
        found = next((m for m in hint.__metadata__ if isinstance(m, Rule)), None)
        return found or _from_type(args[0])
    if origin is Literal:
        return one_of([str(a) for a in args])
    if hint is bool:
        return BOOLEAN
    return None


def _hint(annotation: Any, namespace: dict[str, Any]) -> Any:
    if not isinstance(annotation, str):
        return annotation
    try:
        return eval(annotation, namespace)  # noqa: S307  (a parameter annotation of our code)
    except NameError:  # a name imported for type checkers only: no rule from it
        return None


def parameters_of(cls: type) -> tuple[list[str], bool]:
    """The keyword parameters ``cls(...)`` takes, in order, over ``cls.__init__`` and the bases'
    it passes ``**kwargs`` on to; and whether it takes any other keyword too (a ``**kwargs``
    that no base's ``__init__`` takes up)."""
    names: list[str] = []
    named = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    for klass in cls.__mro__:
        init = klass.__dict__.get("__init__")
        if init is None or not inspect.isfunction(init):
            continue
        parameters = list(inspect.signature(init).parameters.values())[1:]  # after self
        names += [p.name for p in parameters if p.kind in named and p.name not in names]
        if not any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters):
            return names, False
    return names, True


def rules_of(cls: type) -> dict[str, Rule]:
    """Parameter (or field) name → rule, over ``cls.__init__`` and those of its bases (for
    constructors that pass ``**kwargs`` on); a dataclass field's ``metadata["rule"]`` first."""
    found: dict[str, Rule] = {}
    if dataclasses.is_dataclass(cls):
        fields = dataclasses.fields(cls)
        found |= {f.name: f.metadata["rule"] for f in fields if "rule" in f.metadata}
    for klass in cls.__mro__:
        init = klass.__dict__.get("__init__")
        if init is None or not inspect.isfunction(init):
            continue
        namespace = {**vars(sys.modules[klass.__module__]), "Annotated": Annotated}
        for name, parameter in inspect.signature(init).parameters.items():
            if name in found or parameter.annotation is inspect.Parameter.empty:
                continue
            checked = _from_type(_hint(parameter.annotation, namespace))
            if checked is not None:
                found[name] = checked
    return found
