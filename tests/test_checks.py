"""Config checks come from whoever takes the value: constructors' annotations, structured keys."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import pytest

from adapt.core.checks import Annotated, integer, number, rule, rules_of
from adapt.run.config import ConfigError, validate
from hydra_plugins.adapt_sweeper.config import validate_sweeper
from tests.helpers import compose_train


class _Base:
    def __init__(self, rate: Annotated[float, number(0.0, 1.0)], flag: bool = False) -> None:
        pass


class _Child(_Base):
    def __init__(self, *args, mode: Literal["a", "b"] = "a", size: int | None = None, **kw):
        super().__init__(*args, **kw)


@dataclass
class _Keys:
    count: int = field(default=1, metadata=rule(integer(2)))
    limit: Annotated[int, integer(1)] | None = None


def test_rules_come_from_annotations_bases_literals_and_fields() -> None:
    rules = rules_of(_Child)
    assert {k: r.allowed for k, r in rules.items()} == {
        "mode": "one of a, b",
        "rate": "a number in [0, 1)",
        "flag": "true or false",
    }  # size: a plain int states no rule
    assert rules["rate"].check(0.5) and not rules["rate"].check(1.0)
    keys = rules_of(_Keys)
    assert keys["count"].allowed == "an integer >= 2"
    assert keys["limit"].check(None) and not keys["limit"].check(0)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["algorithm=reinforce", "algorithm.gamma=1.5"], "algorithm.gamma=1.5: must be a number"),
        (["algorithm=counting", "algorithm.pseudo_count=-1"], "algorithm.pseudo_count=-1: must"),
        (["algorithm=ppo", "algorithm.eval_every=0"], "algorithm.eval_every=0: must be an integer"),
        (
            ["env=temperature", "features=rff", "features.bandwidth=0"],
            "features.bandwidth=0: must be a number in (0, inf)",
        ),
        (["eval.episodes=0"], "eval.episodes=0: must be an integer >= 1"),
        (["algorithm.buffer_size=0"], "algorithm.buffer_size=0: must be an integer >= 1 or null"),
    ],
)
def test_each_constructor_checks_its_own_parameters(overrides, message) -> None:
    with pytest.raises(ConfigError, match="^" + message.replace("(", r"\(").replace(")", r"\)")):
        validate(compose_train(*overrides))


def test_sweeper_options_are_checked_by_their_fields_rules() -> None:
    from omegaconf import OmegaConf

    with pytest.raises(ConfigError, match=r"^hydra.sweeper.grace_period=0: must be an integer"):
        validate_sweeper(OmegaConf.create({"grace_period": 0}))
    with pytest.raises(ConfigError, match=r"^hydra.sweeper.max_failure_rate=2: must be a number"):
        validate_sweeper(OmegaConf.create({"max_failure_rate": 2}))
    validate_sweeper(OmegaConf.create({"n_trials": 3, "n_jobs": None, "direction": "minimize"}))
