"""How a claim is decided: its checks (:class:`Check`: a question, a statistic, a rule), their
outcomes (:class:`Decided`), and the verdicts per scope (:class:`Result`: per ADAPT objective
and, where a claim asks for it, per protocol). :class:`Claim` is a thesis claim's words with its
checks; the claims themselves are in :mod:`pipelines.claims.thesis`."""

from __future__ import annotations

import textwrap
from dataclasses import dataclass, field

from pipelines.claims.rules import (
    INCONCLUSIVE,
    NOT_RUN,
    Between,
    Bound,
    Outcome,
    Rule,
    verdict,
)
from pipelines.claims.statistics import Statistic
from pipelines.claims.tables import OBJECTIVES, Runs, Study, Tables, objective_of, protocols


@dataclass(frozen=True)
class Check:
    """``question``, answered by ``rule`` on ``statistic``; with ``each``, one check per value
    of that config key in the runs' table (``{each}`` in the question: the value)."""

    question: str
    statistic: Statistic
    rule: Rule
    each: str | None = None

    def expand(self, tables: Tables) -> list[Check]:
        if self.each is None:
            return [self]
        source = self.statistic.sources()[0]
        values = sorted(set(tables.runs(source.group)[self.each].astype(str)), key=float)
        return [
            Check(
                self.question.replace("{each}", f"{int(float(v)):,}"),
                self.statistic.but({self.each: v}),
                self.rule,
            )
            for v in values
        ]

    @property
    def objective(self) -> str:
        found = {objective_of(s.label) for s in self.statistic.sources()} - {"all"}
        return found.pop() if len(found) == 1 else "all"

    @property
    def protocol(self) -> str:
        found = {s.protocol for s in self.statistic.sources()} - {"all"}
        return protocols()[found.pop()] if len(found) == 1 else "all"

    def decide(self, tables: Tables) -> Decided:
        measured = self.statistic.measure(tables)
        against = self.rule.against(measured.reference)
        text = f"{self.question}? {measured.text}" + (f" {against}" if against else "")
        outcome = self.rule.decide(measured.estimate, measured.reference)
        return Decided(text, outcome, self.objective, self.protocol)


@dataclass
class Decided:
    """A check's text and outcome, and the verdict scopes it counts in."""

    text: str
    outcome: Outcome
    objective: str = "all"  # printed | consistent | all
    protocol: str = "all"  # Deep Sea: a protocol title | all


def scope_name(protocol: str = "all", objective: str = "all") -> str:
    """A verdict's key: "text, printed J", "printed J", "thesis code" or "all"."""
    parts = [protocol] if protocol != "all" else []
    parts += [f"{objective} J"] if objective != "all" else []
    return ", ".join(parts) or "all"


@dataclass
class Result:
    checks: list[Decided] = field(default_factory=list)
    seeds: set[int] = field(default_factory=set)
    trials: str = ""  # contour claims: "<k> trials × <s> seed(s) per study"
    missing: list[str] = field(default_factory=list)

    def add(self, text: str, outcome: Outcome, objective: str = "all", protocol: str = "all"):
        self.checks.append(Decided(text, outcome, objective, protocol))

    def verdicts(self, by_protocol: bool = False, by_objective: bool = True) -> dict[str, str]:
        """Verdict per scope (:func:`scope_name`): per objective by default, e.g. {"printed J":
        ..., "consistent J": ...}; per protocol × objective for Deep Sea."""
        scopes = list(protocols().values()) if by_protocol else ["all"]
        objectives = list(OBJECTIVES) if by_objective else ["all"]
        return {scope_name(p, o): self._verdict(p, o) for p in scopes for o in objectives}

    def _verdict(self, protocol: str, objective: str) -> str:
        def under(check: Decided) -> bool:
            return protocol == "all" or check.protocol in (protocol, "all")

        if protocol != "all" and self.checks:
            if not any(under(c) for c in self.checks):
                return NOT_RUN  # no check under this protocol
            own = [c for c in self.checks if c.objective == objective]
            if own and not any(under(c) for c in own):
                return NOT_RUN  # e.g. claim 6: the thesis code has no consistent-J sweep
        outcomes = [
            c.outcome
            for c in self.checks
            if under(c) and (objective == "all" or c.objective in (objective, "all"))
        ]
        return INCONCLUSIVE if self.missing and not outcomes else verdict(outcomes)


def _spans(values: set[int]) -> str:
    return "–".join(str(v) for v in sorted({min(values), max(values)}))


@dataclass(frozen=True)
class Claim:
    """A thesis claim: its words, the thesis' quote, and its checks. ``note`` adds to the rule
    column what no rule says (budgets, scopes); the thresholds come from the checks' rules."""

    number: int
    figures: str
    words: str
    quote: str
    checks: tuple[Check, ...]
    note: str = ""
    by_protocol: bool = False  # Deep Sea: a verdict per protocol
    by_objective: bool = True  # a verdict per ADAPT objective

    @property
    def rule(self) -> str:
        """The rule column: each (statistic, rule) pair once, then the note."""
        seen: dict[str, None] = {}
        for check in self.checks:
            seen.setdefault(f"{check.statistic.what}: {check.rule.condition}")
        return "; ".join([*seen, *([self.note] if self.note else [])]) + "."

    def verdicts(self, result: Result) -> dict[str, str]:
        return result.verdicts(self.by_protocol, self.by_objective)

    def evaluate(self, tables: Tables) -> Result:
        """Every check decided, if every table it reads exists (else the missing ones named);
        a protocol with no runs or studies at all in those tables is not run."""
        result = Result()
        sources = [s for c in self.checks for s in c.statistic.sources()]
        groups = sorted({s.group for s in sources if isinstance(s, Runs)})
        figures = sorted({f for s in sources if isinstance(s, Study) for f in s.figures})
        result.missing = [f"no table results/{g}/" for g in groups if tables.runs(g) is None]
        result.missing += [
            f"no table results/{f}/trials.csv" for f in figures if tables.trials(f) is None
        ]
        if result.missing:
            return result
        for group in groups:
            result.seeds |= {int(s) for s in tables.runs(group)["seed"]}
        if figures:
            trials = [tables.trials(f) for f in figures]
            counts = {n for t in trials for n in t.groupby("study").size()}
            seeds = {int(s) for t in trials for s in t["seeds"]}
            if counts:
                result.trials = (
                    f"{_spans(counts)} complete trials × {_spans(seeds)} seed(s) per study"
                )
        absent = set(protocols()) - self._protocols_present(tables, groups, figures)
        for check in self.checks:
            skipped = sorted({s.protocol for s in check.statistic.sources()} & absent)
            for name in skipped:
                text = f"no {protocols()[name]} runs or studies in the tables"
                result.missing += [] if text in result.missing else [text]
            if not skipped:
                result.checks += [c.decide(tables) for c in check.expand(tables)]
        return result

    @staticmethod
    def _protocols_present(tables: Tables, groups: list[str], figures: list[str]) -> set[str]:
        found = {p for f in figures for p in tables.trials(f)["protocol"].astype(str)}
        for group in groups:
            runs = tables.runs(group)
            found |= set(runs["protocol.name"].astype(str)) if "protocol.name" in runs else set()
        return found



def rules_text(claims: list[Claim]) -> str:
    """Every rule the claims use, once, as it states itself, with the claims that use it."""
    used: dict[Rule, list[int]] = {}
    for c in claims:
        for check in c.checks:
            numbers = used.setdefault(check.rule, [])
            numbers += [] if c.number in numbers else [c.number]
    lines = []
    for rule, numbers in used.items():
        asks = f"{rule.claim}: " if isinstance(rule, (Bound, Between)) else ""
        which = f"claim{'s' if len(numbers) > 1 else ''} {', '.join(map(str, numbers))}"
        lines.append(f"* {asks}{rule.condition} ({which})")
    return "\n".join(textwrap.fill(line, 96, subsequent_indent="  ") for line in lines)

