"""The thesis' claims as data (``reports/claims.md``).

A claim is a list of *checks*. A check names which runs it reads (:class:`Runs`: a run group,
a label, config values; :class:`Study`: Optuna trials), which statistic it computes from them
(:class:`Difference`, :class:`Mean`, :class:`Successes`, …: an estimate with its 95% interval)
and which rule decides it (:mod:`pipelines.claims.rules`: each holds its threshold once and writes
its own sentence). Its outcome is supported (True), contradicted (False) or undecided (None).

A verdict is taken per ADAPT objective (printed / consistent J; checks whose runs are not
ADAPT's count for both) and, for Deep Sea, per protocol (``protocol.name``: *text*, Algorithms
5/6 on bsuite's Deep Sea; *thesis code*, the published code's Deep Sea and algorithms):
**reproduced** if every check is True, **not reproduced** if any is False, **inconclusive**
otherwise (also when data are missing); **not run** for a protocol no check used, and for an
objective none of a protocol's checks used while another protocol's did (claim 6: the thesis
code's ADAPT is the printed J, so it has no consistent-J sweep).
Thresholds are fixed in the rules, before looking at any result; none is tuned to a number.

The rules:

{rules}
"""

from __future__ import annotations

from dataclasses import dataclass

from pipelines.claims.rules import (
    ABOVE_OTHER,
    ABOVE_ZERO,
    BELOW_ZERO,
    NEAR_OPTIMUM,
    Between,
    Bound,
    FailsToLearn,
    Not,
    Rule,
)
from pipelines.claims.statistics import (
    Change,
    Difference,
    Mean,
    Share,
    Split,
    Successes,
    TrialDifference,
)
from pipelines.claims.tables import (
    ADAPT_LABELS,
    FINAL,
    OBJECTIVES,
    Best,
    OnCurve,
    Runs,
    Study,
    env_title,
    label_text,
    protocols,
)
from pipelines.claims.verdicts import Check, Claim, rules_text
from pipelines.index import load_index

# --- the thesis' rules: their thresholds ------------------------------------------------------

#: "fails to learn": the mean return's CI below half the optimum
FAILS = FailsToLearn(0.5)
#: the success-count rules of the Deep Sea claims (a run "ends optimal": near-optimal final)
MOSTLY = Bound("ends optimal in (nearly) all runs (thesis 10/10)", 0.5, 0.9)
RARELY = Bound("stays near zero (rarely ends optimal)", 0.5, 0.1, few=True)
#: "some runs, not all": a share's CI strictly inside (FLOOR, CEILING)
FLOOR, CEILING = 0.05, 0.95
INCONSISTENTLY = Between("ends optimal, albeit inconsistently", FLOOR, CEILING)
#: the contour claims' "broad region": most of the searched space
MAJORITY = Bound("near-optimal over a broad region (most trials)", 0.5, 0.5)


def sometimes(p: float) -> Between:
    """``sometimes`` with the thesis' share ``p`` (6/10: 0.6)."""
    return Between(f"ends optimal in some runs (thesis {p:.0%})", FLOOR, CEILING, p)


#: the thesis' "60% of the time" (ADAPT at N = 12) and PPO's 40%
SIXTY, FORTY = sometimes(0.6), sometimes(0.4)

# --- the groups each claim reads ----------------------------------------------------------------


@dataclass(frozen=True)
class Member:
    """A preset that takes part in a claim: its part (``pipeline.claims`` of the preset: claim
    number → ``true``, or the part's name where a claim reads its groups in parts) and what its
    config says of the env, N and algorithm, from which the claim's checks are built."""

    group: str
    env: str
    n: int | None
    algorithm: str
    part: str | bool


#: the presets that declare claims (``results/index.yaml``, key ``claims``)
DECLARED = load_index()["claims"]


def members(number: int) -> list[Member]:
    """The presets that take part in claim ``number``, by name."""
    return [
        Member(group, p["env"], p["n"], p["algorithm"], p["claims"][number])
        for group, p in DECLARED.items()
        if number in p["claims"]
    ]


def envs_of(number: int) -> dict[str, str]:
    """Each group of claim ``number``, with its env."""
    return {m.group: m.env for m in members(number)}


def only(number: int, **facts: object) -> str:
    """The one group of claim ``number`` with these ``facts`` (e.g. ``part``, ``n``)."""
    groups = [m.group for m in members(number) if all(getattr(m, k) == v for k, v in facts.items())]
    if len(groups) != 1:
        raise ValueError(f"claim {number}: {len(groups)} presets with {facts}, not one")
    return groups[0]


#: the gymnasium envs of the thesis' baseline figures (their titles: :func:`env_title`)
ENVS = ("FrozenLake-v1", "CliffWalking-v1", "Taxi-v4")
OTHERS = ("counting", "ppo", "a2c", "reinforce")
#: the studies of each protocol's Deep Sea contour sweeps: (panel, objective); the thesis
#: code's ADAPT is the printed J, so it has no consistent-J study
CONTOUR_STUDIES = {
    "text": (("Counting", "-"), ("ADAPT", "printed J"), ("ADAPT", "consistent J")),
    "thesis_code": (("Counting", "-"), ("ADAPT", "printed J")),
}
FAILING = [(label, RARELY) for label in ("a2c", "reinforce", "counting")]
#: claims 7 and 8: the thesis' words on each algorithm at each N (§4.2.1), as success-count rules
AT_N = {
    9: [*((a, MOSTLY) for a in ADAPT_LABELS), ("ppo", MOSTLY)],  # "across all 10 runs"
    10: [*((a, MOSTLY) for a in ADAPT_LABELS), ("counting", RARELY)],  # "fails to learn at all"
    11: FAILING,  # "fail to show any meaningful improvement"
    12: [*((a, SIXTY) for a in ADAPT_LABELS), ("ppo", FORTY), *FAILING],  # "60% … 40%"
}
#: claim 14: the thesis' words on ADAPT at each N (§4.2.1), as success-count rules
THESIS_CODE_AT_N = {
    9: MOSTLY,  # "consistently converge … across all 10 runs"
    10: MOSTLY,  # "This consistency holds true for ADAPT even when N … 10"
    11: INCONSISTENTLY,  # "learn the optimal policy, albeit inconsistently"
    12: SIXTY,  # "60% of the time"
}

# --- the checks -------------------------------------------------------------------------------


def _optimizer_checks() -> list[Check]:
    checks = []
    for member in members(1):
        labels = ADAPT_LABELS if member.algorithm == "adapt" else (member.algorithm,)
        for env in ENVS:
            for label in labels:
                runs = Runs(member.group, label, (("env.id", env),))
                adam = runs.but({"optimizer._target_": "torch.optim.Adam"}, "Adam")
                sgd = runs.but({"optimizer._target_": "torch.optim.SGD"}, "SGD")
                exception = label == "counting" and env == "CliffWalking-v1"
                question = "Adam does not beat SGD" if exception else "Adam beats SGD"
                checks.append(
                    Check(
                        f"{label_text(label)}, {env_title(env)}: {question}",
                        Difference(adam, sgd),
                        Not(ABOVE_ZERO) if exception else ABOVE_ZERO,
                    )
                )
    return checks


def _sample_efficiency_checks() -> list[Check]:
    checks = []
    early = OnCurve("mean reward over epochs 0–200", until=200, area=True)
    for group, env in envs_of(2).items():
        counting = Runs(group, "counting")
        for label in ADAPT_LABELS:
            adapt = Runs(group, label)
            where = f"{env_title(env)} {{each}} steps: {label_text(label)}"
            checks.append(
                Check(
                    f"{where} improves faster than Counting",
                    Difference(adapt, counting, early),
                    ABOVE_ZERO,
                    each="total_timesteps",
                )
            )
            if env == "FrozenLake-v1":
                checks.append(
                    Check(
                        f"{where} near-optimal at epoch 200",
                        Mean(adapt, OnCurve("reward at epoch 200", until=200)),
                        NEAR_OPTIMUM,
                        each="total_timesteps",
                    )
                )
    return checks


def _learning_rate_checks() -> list[Check]:
    checks = []
    for group, env in envs_of(3).items():
        for label in (*ADAPT_LABELS, "counting"):
            where = f"{env_title(env)}, {label_text(label)}"
            if env == "Taxi-v4":
                near_one = Runs(group, label, best=Best("optimizer.lr", largest=True))
                others = Runs(group, label, best=Best("optimizer.lr", others=True))
                checks.append(
                    Check(
                        f"{where}: the rate near 1 hurts", Difference(near_one, others), BELOW_ZERO
                    )
                )
            else:
                large = Runs(group, label, best=Best("optimizer.lr", at_least=0.1))
                small = Runs(group, label, best=Best("optimizer.lr", below=0.1))
                checks.append(
                    Check(f"{where}: large rates best", Difference(large, small), ABOVE_ZERO)
                )
    return checks


def _online_checks() -> list[Check]:
    checks = []
    for group, env in envs_of(5).items():
        best_other = Runs(group, best=Best("label", among=OTHERS), name="best other")
        for label in ADAPT_LABELS:
            checks.append(
                Check(
                    f"{env_title(env)}: {label_text(label)} most sample-efficient",
                    Difference(Runs(group, label), best_other),
                    ABOVE_ZERO,
                )
            )
        checks.append(
            Check(
                f"{env_title(env)}: A2C ends near-optimal", Mean(Runs(group, "a2c")), NEAR_OPTIMUM
            )
        )
        checks.append(
            Check(
                f"{env_title(env)}: PPO not optimal in the budget",
                Mean(Runs(group, "ppo")),
                Not(NEAR_OPTIMUM),
            )
        )
    return checks


def _contour_frozenlake_checks() -> list[Check]:
    figure = only(4)
    counting = Study((figure,), "Counting")
    checks = []
    for objective in OBJECTIVES:
        adapt = Study((figure,), "ADAPT", f"{objective} J")
        checks.append(
            Check(
                f"{env_title('FrozenLake-v1')}, 1,000 steps: {adapt.title} {MAJORITY.claim}",
                Share(adapt),
                MAJORITY,
            )
        )
        checks.append(
            Check(
                f"{adapt.title} near-optimal in a larger share of the space than Counting",
                Share(adapt, counting),
                ABOVE_OTHER,
            )
        )
    return checks


def _contour_deep_sea_checks() -> list[Check]:
    pooled = tuple(m.group for m in members(6))
    # "By N=10, it reaches a critical point": N = 10's Counting and ADAPT figures on their own
    counting_at_10 = only(6, n=10, algorithm="counting")
    adapt_at_10 = only(6, n=10, algorithm="adapt")
    checks = []
    for protocol, studies in CONTOUR_STUDIES.items():
        name = protocols()[protocol]
        for panel, objective in studies:
            study = Study(pooled, panel, objective, protocol)
            epochs = Split(
                "algorithm.epochs", median=True, name="epochs above − below the study's median"
            )
            batches = Split("algorithm.batch_size", 3000, 4000, name="batch 3,000–4,000 − others")
            checks += [
                Check(
                    f"N=5–10, {name}, {study.title}: more epochs per batch help",
                    TrialDifference(study, epochs),
                    ABOVE_ZERO,
                ),
                Check(
                    f"N=5–10, {name}, {study.title}: batches of 3,000–4,000 preferred",
                    TrialDifference(study, batches),
                    ABOVE_ZERO,
                ),
            ]
        counting10 = Study((counting_at_10,), "Counting", protocol=protocol)
        checks.append(
            Check(f"N=10, {name}: Counting has no good setting", Share(counting10), RARELY)
        )
        for panel, objective in studies[1:]:
            adapt10 = Study((adapt_at_10,), panel, objective, protocol)
            checks.append(
                Check(
                    f"N=10, {name}: {adapt10.title} declines more gradually (keeps a larger share "
                    "of good settings than Counting)",
                    Share(adapt10, counting10),
                    ABOVE_OTHER,
                )
            )
    return checks


def _deep_sea_checks(
    member: Member, rules: list[tuple[str, Rule]], protocol_names: tuple[str, ...] | None = None
) -> list[Check]:
    """One check per protocol × (label, rule) on the runs of a Deep Sea group."""
    return [
        Check(
            f"N={member.n}, {protocols()[protocol]}: {label_text(label)} {rule.claim}",
            Successes(Runs(member.group, label, (("protocol.name", protocol),))),
            rule,
        )
        for protocol in protocol_names or tuple(protocols())
        for label, rule in rules
    ]


def _river_swim_checks() -> list[Check]:
    group = only(9)
    asks = {
        label: ("converges to the optimum", NEAR_OPTIMUM) for label in (*ADAPT_LABELS, "counting")
    }
    asks |= {"ppo": ("does not converge", Not(NEAR_OPTIMUM)), "reinforce": ("fails", FAILS)}
    return [
        Check(f"{label_text(label)} {question}", Mean(Runs(group, label)), rule)
        for label, (question, rule) in asks.items()
    ]


def _temperature_offline_checks() -> list[Check]:
    variants, rates = only(10, part="rff variants"), only(10, part="learning rates")
    checks = []
    for label in ADAPT_LABELS:
        for kernel in ("gaussian", "laplace", "cauchy"):
            for sine, suffix in (("False", "1"), ("True", "2")):
                runs = Runs(variants, label, (("features.kernel", kernel), ("features.sine", sine)))
                for metric, what in (("train/objective", "J"), ("eval/return", "reward")):
                    checks.append(
                        Check(
                            f"{kernel}{suffix}, {label_text(label)}: {what} improves",
                            Change(runs, metric, what),
                            ABOVE_ZERO,
                        )
                    )
        base = Runs(rates, label, (("optimizer.lr", "0.01"),), name="lr 0.01")
        for lr in ("0.001", "0.01"):
            checks.append(
                Check(
                    f"lr {lr}, {label_text(label)}: stable (reward improves)",
                    Change(base.but({"optimizer.lr": lr}), "eval/return", "reward"),
                    ABOVE_ZERO,
                )
            )
        for lr in ("0.1", "1.0"):
            other = base.but({"optimizer.lr": lr}, f"lr {lr}")
            checks.append(
                Check(
                    f"lr {lr}, {label_text(label)}: detrimental",
                    Difference(other, base, FINAL),
                    BELOW_ZERO,
                )
            )
    return checks


def _temperature_online_checks() -> list[Check]:
    group = only(12)
    within = OnCurve("reward at the last evaluation ≤ 10,000 steps", until=10_000)
    checks = [
        Check(
            f"{label_text(label)} near the optimum within 10,000 steps",
            Mean(Runs(group, label), within),
            NEAR_OPTIMUM,
        )
        for label in ADAPT_LABELS
    ]
    checks += [
        Check(
            f"{label_text(label)} not near the optimum at the end of its budget",
            Mean(Runs(group, label)),
            Not(NEAR_OPTIMUM),
        )
        for label in ("ppo", "a2c")
    ]
    return checks


def _temperature_contour_checks() -> list[Check]:
    small = Split("algorithm.batch_size", high=3000, name="batch < 3,000 − ≥ 3,000")
    return [
        Check(
            f"{label_text(f'adapt-{o}')}: batches under 3,000 hurt",
            TrialDifference(Study((only(11),), "ADAPT", f"{o} J"), small),
            BELOW_ZERO,  # small − large below 0: small batches hurt
        )
        for o in OBJECTIVES
    ]


CLAIMS: list[Claim] = [
    Claim(
        1,
        "4.1, 4.2",
        "Adam beats SGD for both algorithms on all three tasks, except Counting on CliffWalking.",
        "Across all tasks, Adam consistently performs significantly better than stochastic "
        "gradient descent (SGD) in each environment. The notable exception to this trend is the "
        "Counting Algorithm in the Cliff Walking environment.",
        tuple(_optimizer_checks()),
        "per algorithm × task; the exception: Counting on CliffWalking",
    ),
    Claim(
        2,
        "4.3–4.5",
        "ADAPT improves faster than Counting at every dataset size; on FrozenLake it is "
        "near-optimal within 200 iterations even from 800 steps.",
        "We observe a significantly faster rate of improvement in the ADAPT algorithm versus the "
        "Counting Algorithm. … ADAPT exhibits rapid convergence to near-optimal performance within "
        "200 iterations, even in short time horizons (800 to 10,000 timesteps)",
        tuple(_sample_efficiency_checks()),
        "per task × dataset size; near-optimal at epoch 200: FrozenLake",
    ),
    Claim(
        3,
        "4.6–4.8",
        "Large learning rates are best on FrozenLake and CliffWalking; rates near 1 hurt a little "
        "on Taxi.",
        "the use of large learning rates may be optimal in the simplest settings. Indeed, this is "
        "what we observe … for the Frozen Lake and Cliff Walking environments. … (such as Taxi) "
        "we observe that using learning rates close to 1 has a marginally detrimental impact",
        tuple(_learning_rate_checks()),
        "the first for FrozenLake and CliffWalking, the second for Taxi; for ADAPT (each "
        "objective) and Counting",
    ),
    Claim(
        4,
        "4.9",
        "On FrozenLake with 1,000 steps ADAPT is optimal over a broad region of batch size × "
        "epochs, Counting only in narrow ones.",
        "ADAPT demonstrates remarkable robustness, achieving optimal policy performance across a "
        "broad range of hyperparameter combinations. In contrast, the counting algorithm exhibits "
        "highly localized areas of high performance",
        tuple(_contour_frozenlake_checks()),
        "Optuna trials (batch size × epochs), a trial's value being its mean final return",
    ),
    Claim(
        5,
        "4.10–4.12",
        "ADAPT is the most sample-efficient of the five on FrozenLake, CliffWalking and Taxi; A2C "
        "learns stably; PPO does not reach the optimum in the budget.",
        "ADAPT learns in the most sample efficient manner across each of the three tasks. … A2C "
        "learns the optimal policy in stable manner whilst PPO is unable to learn the optimal "
        "policy in the allocated time-frame.",
        tuple(_online_checks()),
        "per task; budgets (unstated in the thesis): FrozenLake 10,000, CliffWalking 20,000, "
        "Taxi 75,000 steps (full profile)",
    ),
    Claim(
        6,
        "4.14–4.25",
        "More epochs per batch help; Counting has no good setting at N = 10; ADAPT declines "
        "gradually with N; both prefer batches of 3,000–4,000.",
        "the model tends to perform better with a higher number of epochs per batch. … By N=10, "
        "it reaches a critical point where even increasing the batch size fails to yield good "
        "hyperparameters … ADAPT, while also affected, shows a more gradual decline.",
        tuple(_contour_deep_sea_checks()),
        "Optuna trials, N = 5–10 pooled per algorithm, and N = 10; per protocol (the thesis "
        "code's sweeps are Counting and ADAPT-printed)",
        by_protocol=True,
    ),
    Claim(
        7,
        "4.27, 4.28",
        "At N = 9 ADAPT and PPO end optimal in 10/10 runs; at N = 10 ADAPT still does and "
        "Counting fails.",
        "For N=9, both the ADAPT and PPO algorithms consistently converge to the optimal policy "
        "across all 10 runs … This consistency holds true for ADAPT even when N increases to 10. "
        "… the algorithm [Counting] fails to learn at all when N increases to 10",
        tuple(c for m in members(7) for c in _deep_sea_checks(m, AT_N[m.n])),
        "'all runs' at N = 9 and 10, 'fails' (Counting) at N = 10; per protocol",
        by_protocol=True,
    ),
    Claim(
        8,
        "4.31, 4.32",
        "At N = 12 ADAPT ends optimal in 6/10 runs and PPO in 4/10; A2C, REINFORCE and Counting "
        "stay near zero.",
        "for N=12 (over 10 runs), the ADAPT algorithm is able to learn the optimal policy 60% of "
        "the time by the end of training whereas PPO learns optimal policy 40% of the time. In "
        "contrast, A2C, REINFORCE, and Counting algorithms fail to show any meaningful improvement",
        tuple(c for m in members(8) for c in _deep_sea_checks(m, AT_N[m.n])),
        "'near zero' at N = 11 and 12; per protocol",
        by_protocol=True,
    ),
    Claim(
        9,
        "4.34",
        "ADAPT and Counting converge to River Swim's optimum in 200,000 steps; PPO does not; "
        "REINFORCE fails.",
        "Both the ADAPT and Counting algorithms converge to the average reward of the optimal "
        "policy. PPO demonstrates rapid improvement but fails to reach optimality within the given "
        "time frame. … REINFORCE consistently fails to learn",
        tuple(_river_swim_checks()),
        "converges: ADAPT and Counting; does not: PPO; fails: REINFORCE",
    ),
    Claim(
        10,
        "4.35–4.38",
        "Every RFF variant improves J and reward; learning rates 0.001–0.01 are stable, 0.1 and 1 "
        "are not.",
        "The resulting curves demonstrate stable learning trajectories across all algorithms, with "
        "consistent improvements over time. … learning rates of 0.001 and 0.01 yield stable "
        "performance, while larger rates of 0.1 and 1 prove detrimental to learning stability.",
        tuple(_temperature_offline_checks()),
        "per RFF variant (J and reward) and per learning rate",
    ),
    Claim(
        11,
        "4.39",
        "On Temperature Control, batches under 3,000 steps hurt.",
        "batch size significantly impacts performance, with a notable drop for batches below 3000 "
        "samples.",
        tuple(_temperature_contour_checks()),
        "Optuna trials",
    ),
    Claim(
        12,
        "4.40",
        "ADAPT is near the optimum (−12.7) within 10,000 steps; PPO and A2C are not by 20,000.",
        "Although these algorithms appear to be on a path toward convergence, ADAPT is able to "
        "achieve near-optimal performance within 10,000 steps.",
        tuple(_temperature_online_checks()),
        "the optimum computed exactly (README)",
    ),
    Claim(
        13,
        "ours",
        "The printed and the consistent ADAPT objectives: where they differ, and which of claims "
        "1–12 hold under each. Testable part: the printed J cannot learn Deep Sea.",
        "(README: on Deep Sea, where no transition returns to the start, the printed J depends "
        "only on the first action's reward.)",
        tuple(c for m in members(13) for c in _deep_sea_checks(m, [("adapt-printed", RARELY)])),
        "ADAPT-printed on Deep Sea, every N, per protocol (claim 14 states the thesis' opposite "
        "for its code); the per-objective verdicts of claims 1–12 and the per-condition "
        "differences are listed below",
        by_protocol=True,
        by_objective=False,
    ),
    Claim(
        14,
        "ours; 4.27, 4.28, 4.31, 4.32",
        "The thesis' published code — protocol thesis_code: its Deep Sea, its ADAPT with the "
        "printed J — on its own Deep Sea at N = 9–12: ADAPT ends optimal in all runs at N = 9 "
        "and 10, inconsistently at N = 11, in 60% of runs at N = 12.",
        "For N=9, both the ADAPT and PPO algorithms consistently converge to the optimal policy "
        "across all 10 runs … This consistency holds true for ADAPT even when N increases to 10. "
        "… ADAPT and PPO algorithms demonstrate the ability to learn the optimal policy, albeit "
        "inconsistently. … for N=12 (over 10 runs), the ADAPT algorithm is able to learn the "
        "optimal policy 60% of the time",
        tuple(
            c
            for m in members(14)
            for c in _deep_sea_checks(
                m, [("adapt-printed", THESIS_CODE_AT_N[m.n])], ("thesis_code",)
            )
        ),
        "ADAPT-printed runs with protocol.name = thesis_code (Appendix A.5/A.6 settings); "
        "N = 9, 10 'all runs', N = 11 'inconsistently', N = 12 '60%'",
        by_objective=False,
    ),
]


def claim(number: int) -> Claim:
    return next(c for c in CLAIMS if c.number == number)


__doc__ = (__doc__ or "").replace("{rules}", rules_text(CLAIMS))
