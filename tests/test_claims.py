"""The claims (pipelines/claims/): every rule and every claim can come out each way, on small
synthetic tables; each claim reads the groups whose presets declare it."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pipelines import export, report
from pipelines.claims import rules, thesis
from pipelines.claims.rules import INCONCLUSIVE, NOT_REPRODUCED, NOT_RUN, REPRODUCED, verdict
from pipelines.claims.statistics import objective_differences
from pipelines.claims.tables import Runs, Study, Tables, protocols
from pipelines.claims.verdicts import Decided, Result
from pipelines.index import load_index
from pipelines.spec import load_group_files
from pipelines.stats import Estimate, binomial_ci
from tests.synthetic import (
    contour_trials,
    deep_sea_record,
    history,
    record,
    river_swim_tables,
    trial,
)

#: the groups the claims read, as their presets declare them (pipeline.claims, via the index)
ENV_OF = {number: thesis.envs_of(number) for number in (2, 3, 5)}
DEEP_SEA = {m.group: m.n for m in thesis.members(13)}  # the Deep Sea run groups: their N
DEEP_SEA_CONTOURS = [m.group for m in thesis.members(6)]

# --- which groups each claim reads ------------------------------------------------------------


def _read(checks) -> set[tuple[str, ...]]:
    """The groups (runs) and figures (trials) the checks read."""
    sources = [s for check in checks for s in check.statistic.sources()]
    return {(s.group,) for s in sources if isinstance(s, Runs)} | {
        s.figures for s in sources if isinstance(s, Study)
    }


def _fig(*numbers: int) -> list[str]:
    return [f"fig4_{n:02d}" for n in numbers]


def test_each_claim_reads_the_groups_it_read_when_they_were_named_in_its_code() -> None:
    """The presets' ``pipeline.claims`` and their env, N and algorithm give each claim the groups
    (and the same roles) the claims code named before the presets declared them."""
    read = {c.number: sorted({g for key in _read(c.checks) for g in key}) for c in thesis.CLAIMS}
    deep_sea = _fig(27, 28, 31, 32)
    assert read == {
        1: _fig(1, 2), 2: _fig(3, 4, 5), 3: _fig(6, 7, 8), 4: _fig(9), 5: _fig(10, 11, 12),
        6: _fig(*range(14, 26)), 7: _fig(27, 28), 8: _fig(31, 32), 9: _fig(34),
        10: _fig(35, 37), 11: _fig(39), 12: _fig(40), 13: deep_sea, 14: deep_sea,
    }  # fmt: skip
    assert ENV_OF == {
        2: dict(zip(_fig(3, 4, 5), thesis.ENVS, strict=True)),
        3: dict(zip(_fig(6, 7, 8), thesis.ENVS, strict=True)),
        5: dict(zip(_fig(10, 11, 12), thesis.ENVS, strict=True)),
    }
    assert DEEP_SEA == dict(zip(deep_sea, (9, 10, 11, 12), strict=True))
    optimizers = {(s.group, s.label) for c in thesis.claim(1).checks for s in c.statistic.sources()}
    assert optimizers == {("fig4_01", "adapt-printed"), ("fig4_01", "adapt-consistent")} | {
        ("fig4_02", "counting")
    }
    at_10 = [c for c in thesis.claim(6).checks if c.question.startswith("N=10")]
    assert _read(at_10) == {("fig4_21",), ("fig4_25",)}  # Counting's and ADAPT's N = 10 figure
    rates = [c for c in thesis.claim(10).checks if c.question.startswith("lr ")]
    assert _read(rates) == {("fig4_37",)}
    assert _read(c for c in thesis.claim(10).checks if c not in rates) == {("fig4_35",)}


def test_the_index_carries_what_the_presets_declare() -> None:
    files = load_group_files(["fig4_14", "fig4_27", "fig4_35"])
    declared = load_index()["claims"]
    assert {name: declared[name] for name in files} == {
        name: {"claims": f.claims, "env": f.env_id, "n": f.n, "algorithm": f.algorithm}
        for name, f in files.items()
    }
    assert files["fig4_27"].claims == {7: True, 13: True, 14: True}
    assert files["fig4_35"].claims == {10: "rff variants"}


# --- claim rules: each can come out every way -------------------------------------------------


def _e(low, high, value=None, n=10):
    return Estimate((low + high) / 2 if value is None else value, low, high, n)


def test_better_rule() -> None:
    assert rules.ABOVE_ZERO.decide(_e(0.1, 0.5)) is True
    assert rules.ABOVE_ZERO.decide(_e(-0.5, -0.1)) is False
    assert rules.ABOVE_ZERO.decide(_e(0.0, 0.0)) is False  # equal is not better
    assert rules.ABOVE_ZERO.decide(_e(-0.1, 0.3)) is None
    assert rules.ABOVE_ZERO.decide(Estimate(1.0, np.nan, np.nan, 1)) is None
    assert rules.BELOW_ZERO.decide(_e(-0.5, -0.1)) is True
    assert rules.BELOW_ZERO.decide(_e(0.1, 0.5)) is False
    assert rules.BELOW_ZERO.decide(_e(0.0, 0.0)) is False  # equal is not worse
    assert rules.BELOW_ZERO.decide(_e(-0.1, 0.3)) is None
    assert rules.BELOW_ZERO.decide(Estimate(-1.0, np.nan, np.nan, 1)) is None


def test_near_optimal_rule() -> None:
    assert rules.NEAR_OPTIMUM.decide(_e(0.9, 0.99), 0.99) is True
    assert rules.NEAR_OPTIMUM.decide(_e(0.1, 0.5), 0.99) is False
    assert rules.NEAR_OPTIMUM.decide(_e(0.5, 0.95), 0.99) is None
    assert rules.NEAR_OPTIMUM.decide(_e(-14.0, -13.0), -13.0) is True  # negative optimum
    assert thesis.FAILS.decide(_e(0.0, 0.1), 1.0) is True
    assert thesis.FAILS.decide(_e(0.95, 1.0), 1.0) is False
    assert thesis.FAILS.decide(_e(0.4, 0.95), 1.0) is None


@pytest.mark.parametrize(
    ("k", "n", "mostly", "sometimes_60", "rarely"),
    [
        (10, 10, True, False, False),
        (9, 10, True, None, False),
        (8, 10, None, None, False),
        (6, 10, False, True, False),
        (3, 10, False, True, None),
        (1, 10, False, False, True),
        (0, 10, False, False, True),
        (2, 2, None, None, False),
        (0, 2, False, None, None),
    ],
)
def test_success_count_rules(k, n, mostly, sometimes_60, rarely) -> None:
    rate = binomial_ci(k, n)
    assert thesis.MOSTLY.decide(rate) is mostly
    assert thesis.sometimes(0.6).decide(rate) is sometimes_60
    assert thesis.RARELY.decide(rate) is rarely


def test_share_rules_for_contour_trials() -> None:
    assert rules.ABOVE_OTHER.decide(binomial_ci(45, 50), binomial_ci(5, 50)) is True
    assert rules.ABOVE_OTHER.decide(binomial_ci(5, 50), binomial_ci(45, 50)) is False
    assert rules.ABOVE_OTHER.decide(binomial_ci(0, 3), binomial_ci(0, 3)) is None
    assert thesis.MAJORITY.decide(binomial_ci(40, 50)) is True
    assert thesis.MAJORITY.decide(binomial_ci(10, 50)) is False
    assert thesis.MAJORITY.decide(binomial_ci(2, 3)) is None


def test_contour_claim_from_a_trials_table(tmp_path: Path) -> None:
    (tmp_path / "fig4_09").mkdir()
    contour_trials().to_csv(tmp_path / "fig4_09" / "trials.csv", index=False)
    result = thesis.claim(4).evaluate(Tables(tmp_path))
    assert result.verdicts() == {"printed J": "not reproduced", "consistent J": "reproduced"}
    assert result.trials == "20 complete trials × 3 seed(s) per study"


def _temperature_trials(root: Path, small_batches_worse: bool) -> Tables:
    """Claim 11's studies: 40 trials per objective, batches 500 … 4,790 (23 under 3,000)."""
    rows = []
    for objective in ("consistent J", "printed J"):
        for number in range(40):
            batch = 500 + 110 * number
            small = batch < 3000
            low = small if small_batches_worse else not small
            value = (-30.0 if low else -15.0) + 0.1 * (number % 3)
            panel, study = f"ADAPT, {objective} (x)", f"fig4_39/{objective}"
            rows.append(trial("fig4_39", panel, objective, study, number, batch, 50, value, -12.6))
    (root / "fig4_39").mkdir(parents=True)
    pd.DataFrame(rows).to_csv(root / "fig4_39" / "trials.csv", index=False)
    return Tables(root)


@pytest.mark.parametrize("small_batches_worse", [True, False])
def test_temperature_batch_claim_follows_the_sign(tmp_path: Path, small_batches_worse) -> None:
    """Claim 11: trials with batches under 3,000 doing worse than the rest support it."""
    result = thesis.claim(11).evaluate(_temperature_trials(tmp_path, small_batches_worse))
    expected = REPRODUCED if small_batches_worse else NOT_REPRODUCED
    assert result.verdicts() == {"printed J": expected, "consistent J": expected}


def test_verdicts_per_objective_and_protocol() -> None:
    assert verdict([True, True]) == REPRODUCED
    assert verdict([True, False, None]) == NOT_REPRODUCED
    assert verdict([True, None]) == INCONCLUSIVE
    assert verdict([]) == INCONCLUSIVE
    result = Result(
        [
            Decided("shared", True),
            Decided("p", False, "printed", "thesis code"),
            Decided("p", True, "printed", "text"),
            Decided("c", True, "consistent"),
        ]
    )
    assert result.verdicts() == {"printed J": "not reproduced", "consistent J": "reproduced"}
    by_protocol = result.verdicts(by_protocol=True)
    assert by_protocol["text, printed J"] == "reproduced"
    assert by_protocol["thesis code, printed J"] == "not reproduced"
    assert by_protocol["thesis code, consistent J"] == "reproduced"
    assert result.verdicts(by_protocol=True, by_objective=False) == {
        "text": "reproduced",
        "thesis code": "not reproduced",
    }
    assert result.verdicts(by_objective=False) == {"all": "not reproduced"}


def test_a_protocol_without_checks_is_not_run_not_a_changed_verdict() -> None:
    """A protocol no check used has no verdict to change."""
    result = Result()
    result.add("a sweep check", False, "all", "text")
    verdicts = result.verdicts(by_protocol=True)
    assert verdicts["text, consistent J"] == NOT_REPRODUCED
    assert verdicts["thesis code, consistent J"] == NOT_RUN
    assert result.verdicts() == {
        "printed J": NOT_REPRODUCED,
        "consistent J": "not reproduced",
    }
    rows = report.protocol_section({c.number: result for c in thesis.CLAIMS})
    row = next(r for r in rows if r.startswith("| 6 | consistent J"))
    assert row.endswith("| not reproduced | not run | — (not run with both) |")


def test_an_objective_one_protocol_has_no_check_of_is_not_run() -> None:
    """Claim 6: the thesis code has no consistent-J sweep; its Counting checks alone must not
    decide a 'thesis code, consistent J' verdict."""
    result = Result()
    result.add("text, Counting", True, "all", "text")
    result.add("text, ADAPT-consistent", True, "consistent", "text")
    result.add("text, ADAPT-printed", True, "printed", "text")
    result.add("thesis code, Counting", True, "all", "thesis code")
    result.add("thesis code, ADAPT-printed", False, "printed", "thesis code")
    verdicts = result.verdicts(by_protocol=True)
    assert verdicts["thesis code, consistent J"] == NOT_RUN
    assert verdicts["thesis code, printed J"] == NOT_REPRODUCED
    assert verdicts["text, consistent J"] == verdicts["text, printed J"] == REPRODUCED


def test_river_swim_claim_can_be_reproduced_or_not(tmp_path: Path) -> None:
    good = thesis.claim(9).evaluate(river_swim_tables(tmp_path / "good", adapt_final=1.0))
    assert good.verdicts() == {"printed J": "reproduced", "consistent J": "reproduced"}
    bad = thesis.claim(9).evaluate(river_swim_tables(tmp_path / "bad", adapt_final=0.2))
    assert bad.verdicts() == {"printed J": "not reproduced", "consistent J": "not reproduced"}
    assert good.seeds == {0, 1, 2, 3, 4}
    missing = thesis.claim(9).evaluate(Tables(tmp_path / "none"))
    assert missing.verdicts() == {"printed J": "inconclusive", "consistent J": "inconclusive"}


@pytest.mark.parametrize(
    ("k", "n", "expected"),
    [(0, 10, False), (1, 10, None), (3, 10, True), (5, 10, True), (9, 10, None), (10, 10, False)],
)
def test_inconsistently_rule(k, n, expected) -> None:
    """ "Learns, albeit inconsistently": neither every run nor none; 0/n and n/n contradict it."""
    assert thesis.INCONSISTENTLY.decide(binomial_ci(k, n)) is expected
    assert thesis.INCONSISTENTLY.decide(binomial_ci(0, 0)) is None


#: the thesis' Deep Sea success counts out of 10 (§4.2.1; unstated ones: 5)
THESIS_WINS = {
    "fig4_27": {"adapt-printed": 10, "adapt-consistent": 10, "ppo": 10},
    "fig4_28": {"adapt-printed": 10, "adapt-consistent": 10, "counting": 0},
    "fig4_31": {"a2c": 0, "reinforce": 0, "counting": 0},
    "fig4_32": {"adapt-printed": 6, "adapt-consistent": 6, "ppo": 4, "a2c": 0, "reinforce": 0}
    | {"counting": 0},
}
DEEP_SEA_LABELS = ("adapt-printed", "adapt-consistent", "counting", "ppo", "a2c", "reinforce")


def _deep_sea_tables(root: Path, wins) -> Tables:
    """Runs tables of the four Deep Sea groups, 10 seeds per label × protocol; ``wins(group,
    label, protocol)`` runs of each end at the optimum, the others at 0."""
    for group, n in DEEP_SEA.items():
        records, histories = [], {}
        for protocol in protocols():
            optimum = 0.99 if protocol == "text" else 1 - (n - 1) * 0.01 / n
            for label in DEEP_SEA_LABELS:
                k = wins(group, label, protocol)
                for seed in range(10):
                    run_id = f"{label}-{protocol}-{seed}"
                    records.append(deep_sea_record(run_id, seed, label, protocol, n))
                    final = optimum if seed < k else 0.0
                    histories[run_id] = history([0.0, final / 2, final], optimum, False)
        curves = export.curves_table(group, records, histories)
        export.write_tables(curves, root / group)
    return Tables(root)


def _thesis(group: str, label: str, protocol: str) -> int:
    if protocol == "thesis_code" and label == "adapt-printed" and group == "fig4_31":
        return 5  # "albeit inconsistently" (claim 14)
    return THESIS_WINS[group].get(label, 5)


def test_deep_sea_claims_are_decided_per_protocol(tmp_path: Path) -> None:
    """Claims 7 and 8 reproduced under both protocols when the runs do what the thesis says;
    claim 14 (its code) too; claim 13 (the printed J cannot learn) then fails under both."""
    tables = _deep_sea_tables(tmp_path, _thesis)
    scopes = ("text, printed J", "text, consistent J", "thesis code, printed J")
    for number in (7, 8):
        claim = next(c for c in thesis.CLAIMS if c.number == number)
        verdicts = claim.verdicts(claim.evaluate(tables))
        assert verdicts == {s: REPRODUCED for s in (*scopes, "thesis code, consistent J")}
    objectives = thesis.claim(13).evaluate(tables)
    assert objectives.verdicts(by_protocol=True, by_objective=False) == {
        "text": NOT_REPRODUCED,
        "thesis code": NOT_REPRODUCED,
    }
    code = thesis.claim(14).evaluate(tables)
    assert code.verdicts(by_objective=False) == {"all": REPRODUCED}
    assert [c.text.split(":")[0] for c in code.checks] == [
        f"N={n}, thesis code" for n in (9, 10, 11, 12)
    ]
    assert "N=11, thesis code: ADAPT-printed ends optimal, albeit inconsistently? 5/10 end " in (
        code.checks[2].text
    )
    assert code.seeds == set(range(10))


def test_deep_sea_claims_fail_where_the_runs_do(tmp_path: Path) -> None:
    """The printed J never learns (claim 13 holds, claims 7, 8 and 14 fail for it); the thesis
    code's Counting learns N = 10 (claim 7 fails under thesis code only)."""

    def wins(group: str, label: str, protocol: str) -> int:
        if label == "adapt-printed":
            return 0
        if (group, label, protocol) == ("fig4_28", "counting", "thesis_code"):
            return 10
        return _thesis(group, label, protocol)

    tables = _deep_sea_tables(tmp_path, wins)
    claim7 = thesis.claim(7).evaluate(tables).verdicts(by_protocol=True)
    assert claim7 == {
        "text, printed J": NOT_REPRODUCED,
        "text, consistent J": REPRODUCED,
        "thesis code, printed J": NOT_REPRODUCED,
        "thesis code, consistent J": NOT_REPRODUCED,
    }
    claim8 = thesis.claim(8).evaluate(tables).verdicts(by_protocol=True)
    assert claim8["text, printed J"] == NOT_REPRODUCED
    assert claim8["thesis code, consistent J"] == REPRODUCED
    objectives = thesis.claim(13).evaluate(tables)
    assert set(objectives.verdicts(by_protocol=True, by_objective=False).values()) == {
        REPRODUCED
    }
    code = thesis.claim(14).evaluate(tables)
    assert code.verdicts(by_objective=False) == {"all": NOT_REPRODUCED}
    assert all(c.outcome is False for c in code.checks)  # 0/10 contradicts every one of them
    results = {c.number: Result() for c in thesis.CLAIMS}
    results[7] = thesis.claim(7).evaluate(tables)
    rows = report.protocol_section(results)
    assert "| 7 | consistent J | reproduced | not reproduced | yes |" in rows
    assert "| 7 | printed J | not reproduced | not reproduced | no |" in rows


def test_objective_differences_name_the_protocol_not_what_follows_it(tmp_path: Path) -> None:
    """Deep Sea conditions are the protocols; their env id and budget add nothing."""
    tables = _deep_sea_tables(tmp_path, _thesis)
    diffs = objective_differences(tables, ["fig4_27", "fig4_31"])
    assert diffs["condition"].tolist() == ["protocol.name=text", "protocol.name=thesis_code"] * 2
    assert not diffs["differ"].any()  # both objectives' runs end alike here


def test_thesis_code_claim_needs_all_four_groups(tmp_path: Path) -> None:
    tables = _deep_sea_tables(tmp_path, _thesis)
    shutil.rmtree(tmp_path / "fig4_31")
    code = thesis.claim(14).evaluate(Tables(tmp_path))
    assert code.verdicts(by_objective=False) == {"all": INCONCLUSIVE}
    assert code.missing == ["no table results/fig4_31/"]
    assert tables.runs("fig4_27") is not None


@pytest.mark.parametrize("holds", [True, False])
def test_deep_sea_contour_claim_per_protocol(tmp_path: Path, holds: bool) -> None:
    """Claim 6 on text and thesis-code studies; the thesis code has no consistent-J study."""
    result = thesis.claim(6).evaluate(_contour_deep_sea_tables(tmp_path, holds))
    expected = REPRODUCED if holds else NOT_REPRODUCED
    assert result.verdicts(by_protocol=True) == {
        "text, printed J": expected,
        "text, consistent J": expected,
        "thesis code, printed J": expected,
        "thesis code, consistent J": NOT_RUN,
    }
    assert {c.protocol for c in result.checks} == {"text", "thesis code"}
    assert len(result.checks) == 3 * 2 + 1 + 2 + (2 * 2 + 1 + 1)
    assert result.trials == "40 complete trials × 3 seed(s) per study"


def test_deep_sea_contour_claim_reads_tables_without_a_protocol_column(tmp_path: Path) -> None:
    """Trials tables written before the protocol column are the text protocol's."""
    trials = _deep_sea_trials(True)
    trials = trials[trials["protocol"] == "text"].drop(columns="protocol")
    for figure in DEEP_SEA_CONTOURS:
        (tmp_path / figure).mkdir()
        trials.to_csv(tmp_path / figure / "trials.csv", index=False)
    result = thesis.claim(6).evaluate(Tables(tmp_path))
    verdicts = result.verdicts(by_protocol=True)
    assert verdicts["text, consistent J"] == verdicts["text, printed J"] == REPRODUCED
    assert verdicts["thesis code, printed J"] == NOT_RUN  # no thesis-code studies
    assert result.missing == ["no thesis code runs or studies in the tables"]


# --- every claim both ways: one synthetic table where it holds, its mirror where it fails ----

ADAPT_LABELS = (("adapt", "printed"), ("adapt", "consistent"))


Level = float | tuple[float, ...]


def _level_tables(tmp_path: Path, groups: dict[str, list[tuple[str, str, dict, Level]]]):
    """results/<group>/ tables: per (algorithm, objective, params, level) five seeds whose
    curve rises to ``level`` (area under the curve ordered as the levels), or follows the
    tuple ``level``; seed s ends 0.01·s lower (eval/exact_return = eval/return, J = 2×)."""
    for group, conditions in groups.items():
        records, histories = [], {}
        for i, (algorithm, objective, params, level) in enumerate(conditions):
            shape = list(level) if isinstance(level, tuple) else [0.0, level / 2, level]
            for seed in range(5):
                run_id = f"{group}-{i}-{seed}"
                records.append(record(run_id, seed, algorithm, objective, **params))
                values = [*shape[:-1], shape[-1] - 0.01 * seed]
                histories[run_id] = history(values)
                histories[run_id]["eval/return"] = histories[run_id]["eval/exact_return"]
        export.write_tables(export.curves_table(group, records, histories), tmp_path / group)
    return Tables(tmp_path)


def _optimizer_tables(tmp_path: Path, holds: bool) -> Tables:
    """Adam beats SGD, except for Counting on Cliff Walking (claim 1); mirrored if not ``holds``."""
    high, low = (0.9, 0.3) if holds else (0.3, 0.9)
    groups: dict[str, list] = {"fig4_01": [], "fig4_02": []}
    for env in thesis.ENVS:
        for group, algorithms in (("fig4_01", ADAPT_LABELS), ("fig4_02", (("counting", "None"),))):
            exception = group == "fig4_02" and env == "CliffWalking-v1"
            for optimizer, level in (("Adam", high), ("SGD", low)):
                level = (high + low - level) if exception else level
                params = {"env.id": env, "optimizer._target_": f"torch.optim.{optimizer}"}
                groups[group] += [(a, o, params, level) for a, o in algorithms]
    return _level_tables(tmp_path, groups)


def _learning_rate_tables(tmp_path: Path, holds: bool) -> Tables:
    """Rates ≥ 0.1 best on Frozen Lake and Cliff Walking, lr 1.0 hurts on Taxi (claim 3)."""
    groups: dict[str, list] = {}
    for group, env in ENV_OF[3].items():
        groups[group] = []
        for lr in ("0.001", "0.01", "0.1", "1.0"):
            good = lr != "1.0" if env == "Taxi-v4" else float(lr) >= 0.1
            level = 0.9 if good == holds else 0.3
            params = {"env.id": env, "optimizer.lr": lr}
            groups[group] += [
                (a, o, params, level) for a, o in (*ADAPT_LABELS, ("counting", "None"))
            ]
    return _level_tables(tmp_path, groups)


FAST, SLOW = (0.0, 0.95, 0.95), (0.0, 0.2, 0.4)  # near-optimal early / never (optimum 1)
RISING, FALLING = (0.0, 0.5, 0.9), (0.9, 0.5, 0.1)


def _sample_efficiency_tables(tmp_path: Path, holds: bool) -> Tables:
    """ADAPT improves faster than Counting at every size, near-optimal on Frozen Lake (claim 2)."""
    adapt, counting = (FAST, SLOW) if holds else (SLOW, FAST)
    groups = {
        group: [
            (a, o, {"env.id": env, "total_timesteps": size}, adapt if a == "adapt" else counting)
            for size in ("1000", "5000")
            for a, o in (*ADAPT_LABELS, ("counting", "None"))
        ]
        for group, env in ENV_OF[2].items()
    }
    return _level_tables(tmp_path, groups)


def _online_tables(tmp_path: Path, holds: bool) -> Tables:
    """ADAPT most sample-efficient, A2C ends near-optimal, PPO does not (claim 5)."""
    late = (0.0, 0.2, 0.95)  # near-optimal at the end only
    levels = {"adapt": FAST, "a2c": late, "ppo": SLOW, "counting": SLOW, "reinforce": SLOW}
    if not holds:
        levels = {**levels, "adapt": SLOW, "a2c": SLOW, "ppo": FAST}
    conditions = [
        (a, o, {"offline": False}, levels[a])
        for a, o in (*ADAPT_LABELS, *((b, "None") for b in thesis.OTHERS))
    ]
    groups = {
        group: [(a, o, {**p, "env.id": env}, v) for a, o, p, v in conditions]
        for group, env in ENV_OF[5].items()
    }
    return _level_tables(tmp_path, groups)


def _temperature_offline_tables(tmp_path: Path, holds: bool) -> Tables:
    """J and reward improve for every RFF variant; lr 0.001/0.01 stable, 0.1/1.0 worse."""
    up, down = (RISING, FALLING) if holds else (FALLING, RISING)
    variants = [
        (a, o, {"features.kernel": k, "features.sine": s}, up)
        for a, o in ADAPT_LABELS
        for k in ("gaussian", "laplace", "cauchy")
        for s in ("False", "True")
    ]
    rates = [
        (a, o, {"optimizer.lr": lr}, up if float(lr) < 0.1 else (0.0, 0.2, 0.3) if holds else down)
        for a, o in ADAPT_LABELS
        for lr in ("0.001", "0.01", "0.1", "1.0")
    ]
    return _level_tables(tmp_path, {"fig4_35": variants, "fig4_37": rates})


def _temperature_online_tables(tmp_path: Path, holds: bool) -> Tables:
    """ADAPT near the optimum within 10,000 steps, PPO and A2C not (claim 12)."""
    adapt, baselines = (FAST, SLOW) if holds else (SLOW, FAST)
    conditions = [(a, o, {"offline": False}, adapt) for a, o in ADAPT_LABELS]
    conditions += [(b, "None", {"offline": False}, baselines) for b in ("ppo", "a2c")]
    return _level_tables(tmp_path, {"fig4_40": conditions})


def _frozenlake_trials(root: Path, holds: bool) -> Tables:
    """Claim 4: ADAPT near-optimal in 18 of 20 trials and Counting in 2 (the mirror: swapped)."""
    adapt, counting = (18, 2) if holds else (2, 18)
    rows = []
    for panel, objective, good in (
        ("Counting (x)", "-", counting),
        ("ADAPT, consistent J (x)", "consistent J", adapt),
        ("ADAPT, printed J (x)", "printed J", adapt),
    ):
        for number in range(20):
            value = 0.74 if number < good else 0.1
            row = (panel, objective, panel, number, 100 + 37 * (number % 5), 1 + number, value)
            rows.append(trial("fig4_09", *row, 0.744))
    (root / "fig4_09").mkdir(parents=True)
    pd.DataFrame(rows).to_csv(root / "fig4_09" / "trials.csv", index=False)
    return Tables(root)


def _deep_sea_trials(holds: bool) -> pd.DataFrame:
    """Claim 6's studies (text: Counting, ADAPT both J; thesis code: Counting, ADAPT printed),
    40 trials each. Holds: more epochs and batches of 3,000–4,000 do
    better, Counting is near-optimal in 8/40 trials (both, inside and many epochs), ADAPT in
    28/40 (either). Mirror: fewer epochs and other batches do better, Counting is near-optimal
    in every trial, ADAPT in none."""
    rows = []
    for protocol, studies in thesis.CONTOUR_STUDIES.items():
        optimum = 0.99 if protocol == "text" else 0.991
        for panel, objective in studies:
            for number in range(40):
                batch = (1000, 2000, 3200, 3800, 4800)[number % 5]
                epochs = (10, 30, 60, 90)[number // 5 % 4]
                inside, many = 3000 <= batch <= 4000, epochs >= 60
                if holds:
                    good = (inside and many) if panel == "Counting" else (inside or many)
                    value = optimum if good else 0.3 + 0.001 * epochs
                elif panel == "Counting":  # near-optimal everywhere, less so with epochs
                    value = optimum - 0.0005 * epochs - 0.01 * inside
                else:
                    value = 0.3 - 0.001 * epochs - 0.1 * inside
                title = f"{panel}, {objective} (x)" if panel == "ADAPT" else panel
                row = (title, objective, f"{protocol}/{panel}/{objective}", number, batch, epochs)
                rows.append(trial("fig4_21", *row, value, optimum, protocol=protocol))
    return pd.DataFrame(rows)


def _contour_deep_sea_tables(root: Path, holds: bool) -> Tables:
    """:func:`_deep_sea_trials` as the trials table of every Deep Sea contour figure."""
    for figure in DEEP_SEA_CONTOURS:
        (root / figure).mkdir(parents=True)
        _deep_sea_trials(holds).to_csv(root / figure / "trials.csv", index=False)
    return Tables(root)


def _success_tables(thesis: dict[tuple[str, str], int], mirror: dict[tuple[str, str], int]):
    """The Deep Sea tables of a success-count claim: the thesis' counts where it holds, the
    ``mirror`` counts (each contradicting its rule) where it fails."""

    def tables(root: Path, holds: bool) -> Tables:
        counts = thesis if holds else mirror
        return _deep_sea_tables(root, lambda group, label, protocol: counts.get((group, label), 5))

    return tables


ADAPTS = ("adapt-printed", "adapt-consistent")
SMALL_HOLDS = {("fig4_27", a): 10 for a in (*ADAPTS, "ppo")} | {("fig4_28", a): 10 for a in ADAPTS}
SMALL_HOLDS |= {("fig4_28", "counting"): 0}
SMALL_MIRROR = {k: 10 - v for k, v in SMALL_HOLDS.items()}
FAILING = ("a2c", "reinforce", "counting")
LARGE_HOLDS = {(g, b): 0 for g in ("fig4_31", "fig4_32") for b in FAILING}
LARGE_HOLDS |= {("fig4_32", a): 6 for a in ADAPTS} | {("fig4_32", "ppo"): 4}
LARGE_MIRROR = {k: 10 if k[1] in FAILING else 0 for k in LARGE_HOLDS}
PRINTED_NEVER = {(g, "adapt-printed"): 0 for g in DEEP_SEA}
PRINTED_ALWAYS = {k: 10 for k in PRINTED_NEVER}


def _thesis_code_tables(root: Path, holds: bool) -> Tables:
    """Claim 14: the thesis code's ADAPT-printed ends optimal 10, 10, 5, 6 of 10 times at
    N = 9–12; the mirror: never."""
    counts = dict(zip(DEEP_SEA, (10, 10, 5, 6) if holds else (0,) * 4, strict=True))
    return _deep_sea_tables(
        root,
        lambda group, label, protocol: (
            counts[group] if (label, protocol) == ("adapt-printed", "thesis_code") else 5
        ),
    )


def _river_swim_claim_tables(root: Path, holds: bool) -> Tables:
    """Claim 9: ADAPT and Counting converge, PPO does not, REINFORCE fails; mirrored."""
    finals = {"adapt": 1.0, "counting": 1.0, "ppo": 0.3, "reinforce": 0.05}
    if not holds:
        finals = {"adapt": 0.2, "counting": 0.2, "ppo": 1.0, "reinforce": 1.0}
    return river_swim_tables(root, finals=finals)


@pytest.mark.parametrize(
    ("number", "tables"),
    [
        (1, _optimizer_tables),
        (2, _sample_efficiency_tables),
        (3, _learning_rate_tables),
        (4, _frozenlake_trials),
        (5, _online_tables),
        (6, _contour_deep_sea_tables),
        (7, _success_tables(SMALL_HOLDS, SMALL_MIRROR)),
        (8, _success_tables(LARGE_HOLDS, LARGE_MIRROR)),
        (9, _river_swim_claim_tables),
        (10, _temperature_offline_tables),
        (11, _temperature_trials),
        (12, _temperature_online_tables),
        (13, _success_tables(PRINTED_NEVER, PRINTED_ALWAYS)),
        (14, _thesis_code_tables),
    ],
    ids=lambda value: f"claim{value}" if isinstance(value, int) else "",
)
def test_claim_holds_on_its_table_and_fails_on_the_mirror(number, tables, tmp_path: Path) -> None:
    """Every claim's every check: True on a table built for it, False on the same builder's
    mirror; so every check of every claim can be decided both ways."""
    claim = thesis.claim(number)
    holds = claim.evaluate(tables(tmp_path / "holds", True))
    fails = claim.evaluate(tables(tmp_path / "fails", False))
    assert not holds.missing and not fails.missing
    assert holds.checks and all(c.outcome is True for c in holds.checks), holds.checks
    assert len(fails.checks) == len(holds.checks)
    assert all(c.outcome is False for c in fails.checks), fails.checks
    assert set(claim.verdicts(holds).values()) - {NOT_RUN} == {REPRODUCED}
    assert set(claim.verdicts(fails).values()) - {NOT_RUN} == {NOT_REPRODUCED}
