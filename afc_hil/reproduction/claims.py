"""The engine of the claims: checks over the metrics of named runs, their verdicts, and the
claims and rules read from data files (``experiments/claims/*.toml``, docs/reproduction.md).

Each claim is a small declarative expression over the metrics of named runs, written once in
a claims file and printed in the report as it is evaluated, with the numbers behind it. A
claim whose runs were not made (or whose metric is missing) is "not measured"; a claim that
the bench contradicts is reported as "fails", never hidden.

A run is named by :class:`Run` (controller id, conditions, disturbance, variant), in a file
as ``controller/conditions/disturbance[/variant]``. The checks are :class:`Threshold`
(``metric(run) op value``), :class:`Ratio` (``metric(a) op factor · metric(b)``),
:class:`AllOf`, :class:`AnyOf` and :class:`Not`; named rules (``rules.toml``: balanced,
fails, keeps balance, base bounded, ... each with its thresholds and their provenance, see
docs/review.md "The claims and their rules") are templates of checks with parameters, which
the claims (``papers.toml``) and a user's own claims files use. :func:`load_claims` reads a
claims folder, :data:`CLAIMS` are the project's, :func:`evaluate` gives a :class:`Verdict`.

NaN means "never" for ``settling_time`` and ``time_to_first_saturation`` and "never caught" for
``falls`` (compared as +∞, ``NAN_AS_INF``).

Seeds: a run may carry its metrics under several seeds (the pendulum's disturbed runs: the
experiment's seed and n - 1 derived from it). Every check is evaluated seed by seed, the
combinators (all of, any of, not) too, so a claim is decided under each seed as a whole; it
**holds only if it holds under every seed** and its verdict says under how many it held
(``Verdict.seed_count``, e.g. "2/3"); each check line ends with ``[k/n seeds]``.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from afc_hil.reproduction.data_files import (PROJECT_CLAIMS_DIR, ClaimsData, Entry, check_keys, get_typed,
                                             read_claims_data)

#: Disturbance names as the experiment files spell them.
NOMINAL, BOLTS, WATER, PUMP = "nominal", "bolts", "water", "pump"
IDEAL, IMPL = "ideal", "implementation"

#: Metrics whose NaN is compared as +inf, and how the report prints it: "never happened" (a
#: settling or a first saturation), or for ``falls`` "never caught" (a pendulum the swing-up never
#: handed over has not kept balance: as many falls as one likes).
NAN_AS_INF: Mapping[str, str] = MappingProxyType({"settling_time": "never", "time_to_first_saturation": "never",
                                                  "falls": "never caught"})
NAN_IS_NEVER = frozenset(NAN_AS_INF)

_OPS: dict[str, Callable[[float, float], bool]] = {
    "<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge, "==": operator.eq,
}


@dataclass(frozen=True)
class Run:
    """One run of the reproduction: controller, conditions, disturbance, variant."""

    controller: str
    conditions: str = IMPL
    disturbance: str = NOMINAL
    variant: str = ""

    def __str__(self) -> str:
        parts = [self.controller, self.conditions, self.disturbance] + ([self.variant] if self.variant else [])
        return "/".join(parts)


#: The metrics of each run: one mapping (one seed), or a sequence of them (one per seed, in
#: the order of :func:`~afc_hil.reproduction.sweep.replicate_seeds`: the file's seed first).
Results = Mapping[Run, "Mapping[str, float] | Sequence[Mapping[str, float]]"]


class NotMeasured(Exception):
    """A run or a metric a claim needs is missing."""


def _seeds(results: Results, run: Run) -> tuple[Mapping[str, float], ...]:
    if run not in results:
        raise NotMeasured(f"run {run} was not made")
    entry = results[run]
    seeds = (entry,) if isinstance(entry, Mapping) else tuple(entry)
    if not seeds:
        raise NotMeasured(f"run {run} has no seed that finished")
    return seeds


def _one(metrics: Mapping[str, float], run: Run, metric: str, absolute: bool) -> float:
    if metric not in metrics:
        raise NotMeasured(f"run {run} has no metric {metric!r}")
    v = float(metrics[metric])
    if math.isnan(v):
        if metric in NAN_IS_NEVER:
            return math.inf
        raise NotMeasured(f"{metric} of {run} is NaN")
    return abs(v) if absolute else v


def _values(results: Results, run: Run, metric: str, absolute: bool = False) -> tuple[float, ...]:
    """The metric of ``run`` under each of its seeds."""
    return tuple(_one(m, run, metric, absolute) for m in _seeds(results, run))


def _broadcast(*per_seed: tuple) -> list[tuple]:
    """Tuples of per-seed items to one length (a single seed stands for every seed)."""
    n = max(len(p) for p in per_seed)
    bad = sorted({len(p) for p in per_seed} - {1, n})
    if bad:
        raise NotMeasured(f"runs with different numbers of seeds ({sorted({len(p) for p in per_seed})}) "
                          "cannot be compared seed by seed")
    return [p * n if len(p) == 1 else p for p in per_seed]


@dataclass(frozen=True)
class Line:
    """One evaluated check: its text with the numbers, and whether it held under each seed.

    ``passed`` is True when it held under every seed (``per_seed``), False otherwise.
    """

    text: str
    passed: bool | None
    per_seed: tuple[bool, ...] = ()

    @classmethod
    def of(cls, text: str, per_seed: tuple[bool, ...]) -> "Line":
        """A line whose text ends, when there are several seeds, with how many it held under."""
        suffix = f" [{sum(per_seed)}/{len(per_seed)} seeds]" if len(per_seed) > 1 else ""
        return cls(text + suffix, all(per_seed), tuple(per_seed))


# ----------------------------------------------------------------------------- checks


#: The comparison operators in words, as the report prints a rule ("want at least 1.3 × ...").
_WORDS: dict[str, str] = {"<": "below", "<=": "at most", ">": "above", ">=": "at least", "==": ""}

#: Metrics that are yes/no (``all_finite`` is stored as 1.0 / 0.0).
BOOLEAN_METRICS = frozenset({"balanced", "all_finite"})


def _show(metric: str, value: float) -> str:
    """A metric's value as the report prints it: yes/no for booleans, 4 significant digits."""
    if metric in BOOLEAN_METRICS:
        return "yes" if value else "no"
    return NAN_AS_INF[metric] if math.isinf(value) and metric in NAN_AS_INF else f"{value:.4g}"


def _show_seeds(metric: str, values: tuple[float, ...]) -> str:
    """One value, or the values under each seed (``yes, yes, no``) when they differ."""
    shown = [_show(metric, v) for v in values]
    return shown[0] if len(set(shown)) == 1 else ", ".join(shown)


def _want(op: str, target: str) -> str:
    return f"want {(_WORDS[op] + ' ') if _WORDS[op] else ''}{target}"


@dataclass(frozen=True)
class Threshold:
    """``metric(run) op value`` (``absolute``: compare ``|metric|``), under each of the run's seeds.

    Printed as ``metric[run] = <value> (want <op in words> <value>)``, booleans as yes/no:
    ``balanced[rip_lqr/implementation/bolts] = yes (want no)``; with several seeds, the values
    under each (once if alike) and ``[k/n seeds]``, the number of seeds the check held under.
    """

    run: Run
    metric: str
    op: str
    value: float
    absolute: bool = False

    def evaluate(self, results: Results) -> list[Line]:
        vs = _values(results, self.run, self.metric, self.absolute)
        name = f"|{self.metric}|" if self.absolute else self.metric
        oks = tuple(_OPS[self.op](v, self.value) for v in vs)
        target = _show(self.metric, self.value) if self.metric in BOOLEAN_METRICS or math.isinf(self.value) \
            else f"{self.value:g}"
        return [Line.of(f"{name}[{self.run}] = {_show_seeds(self.metric, vs)} ({_want(self.op, target)})", oks)]


@dataclass(frozen=True)
class Ratio:
    """``metric(a) op factor · metric(b)`` (and ``metric(a) != metric(b)`` when ``strict``),
    seed by seed (seed i of ``a`` against seed i of ``b``; a single-seed run against each).

    Printed as ``metric[a] = <va> (want at most 0.9 × metric[b] = 0.9 × <vb> = <product>)``.
    """

    a: Run
    b: Run
    metric: str
    op: str
    factor: float
    strict: bool = True

    def _holds(self, va: float, vb: float) -> bool:
        if math.isinf(va) and math.isinf(vb):
            return False  # "never" against "never" is no improvement and no degradation
        return _OPS[self.op](va, self.factor * vb) and (va != vb or not self.strict)

    def evaluate(self, results: Results) -> list[Line]:
        vas, vbs = _broadcast(_values(results, self.a, self.metric), _values(results, self.b, self.metric))
        oks = tuple(self._holds(va, vb) for va, vb in zip(vas, vbs))
        products = tuple(self.factor * vb for vb in vbs)
        target = (f"{self.factor:g} × {self.metric}[{self.b}] = {self.factor:g} × {_show_seeds(self.metric, vbs)}"
                  f" = {_show_seeds(self.metric, products)}" + (", and a change" if self.strict else ""))
        return [Line.of(f"{self.metric}[{self.a}] = {_show_seeds(self.metric, vas)} ({_want(self.op, target)})", oks)]


@dataclass(frozen=True)
class AllOf:
    """Every part holds."""

    parts: tuple
    label: str = ""

    def evaluate(self, results: Results) -> list[Line]:
        return _combine(self, results, all, "all of")


@dataclass(frozen=True)
class AnyOf:
    """At least one part holds."""

    parts: tuple
    label: str = ""

    def evaluate(self, results: Results) -> list[Line]:
        return _combine(self, results, any, "any of")


@dataclass(frozen=True)
class Not:
    """The part does not hold."""

    part: object
    label: str = ""

    def evaluate(self, results: Results) -> list[Line]:
        lines = self.part.evaluate(results)
        inner = [_indent(ln) for ln in lines]
        return [Line.of(f"not ({self.label or 'the following'})", tuple(not ok for ok in lines[0].per_seed))] + inner


def _indent(line: Line) -> Line:
    return Line("  " + line.text, line.passed, line.per_seed)


def _combine(node, results: Results, how, word: str) -> list[Line]:
    """``how`` (all, any) of the parts, seed by seed."""
    evaluated = [p.evaluate(results) for p in node.parts]
    per_part = _broadcast(*(lines[0].per_seed for lines in evaluated))
    oks = tuple(how(seed) for seed in zip(*per_part))
    body = [_indent(ln) for lines in evaluated for ln in lines]
    return [Line.of(f"{node.label or word}", oks)] + body


# ----------------------------------------------------------------------------- rules and claims from data


@dataclass(frozen=True)
class Claim:
    """A paper's claim (or a user's): its id, its text and the rule its verdict is computed by.

    ``source`` is the claims file it was read from (not part of the claim's identity).
    """

    id: str
    paper: str
    text: str
    rule: object
    source: str = field(default="", compare=False)


#: Parameters of a rule that name runs: their values are normalized to ``controller/conditions/
#: disturbance[/variant]`` before they are put into the rule's strings (its labels included).
RUN_PARAMS = ("run", "a", "b")

_CHECK_KEYS = {"threshold": ("metric", "op", "value", "run", "abs", "source"),
               "ratio": ("metric", "op", "factor", "a", "b", "strict", "source")}
_RULE_KEYS = ("doc", "params", "source")


def parse_run(text: str) -> Run:
    """``controller[/conditions[/disturbance[/variant]]]`` (defaults implementation, nominal, none)."""
    parts = text.split("/")
    if not 1 <= len(parts) <= 4 or not all(parts[:3]):
        raise ValueError(f"a run is controller[/conditions[/disturbance[/variant]]], got {text!r}")
    return Run(*parts)


@dataclass(frozen=True)
class RuleBook:
    """The named rules (templates of checks) claims are built from, each with its file.

    A rule is a node (a check, ``all_of``, ``any_of``, ``not``, or another rule's use) whose
    strings may hold ``{param}`` placeholders, filled in where the rule is used.
    """

    rules: Mapping[str, Entry]

    def instantiate(self, name: str, params: Mapping[str, str], where: Entry, key: str, depth: int = 0):
        """The node of rule ``name`` with ``params`` filled in (errors name ``where`` at ``key``)."""
        if name not in self.rules:
            raise where.error(f"unknown rule {name!r} (known: {', '.join(sorted(self.rules))})", key)
        if depth > 20:
            raise where.error(f"rule {name!r} uses itself", key)
        entry = self.rules[name]
        declared = get_typed(entry, entry.value, "params", list, default=[]) if isinstance(entry.value, dict) else []
        if sorted(params) != sorted(declared):
            raise where.error(f"rule {name!r} takes the parameters {declared}, got {sorted(params)}", key)
        filled = {p: str(parse_run(v)) if p in RUN_PARAMS else v for p, v in params.items()}
        body = {k: v for k, v in entry.value.items() if k not in _RULE_KEYS}
        return build_node(_fill(body, filled, entry), entry, "", self, depth + 1)


def _fill(value, params: Mapping[str, str], entry: Entry):
    """``value`` with every ``{param}`` of its strings replaced by the parameter's value."""
    if isinstance(value, str):
        try:
            return value.format_map(params)
        except (KeyError, ValueError, IndexError) as exc:
            raise entry.error(f"placeholder {exc} in {value!r} is not one of its params {sorted(params)}") from None
    if isinstance(value, dict):
        return {k: _fill(v, params, entry) for k, v in value.items()}
    if isinstance(value, list):
        return [_fill(v, params, entry) for v in value]
    return value


def _run_at(entry: Entry, table, key: str, subkey: str) -> Run:
    try:
        return parse_run(get_typed(entry, table, key, str, subkey=subkey))
    except ValueError as exc:
        raise entry.error(str(exc), f"{subkey}.{key}") from None


def _op_at(entry: Entry, table, subkey: str) -> str:
    op = get_typed(entry, table, "op", str, subkey=subkey)
    if op not in _OPS:
        raise entry.error(f"unknown operator {op!r} (known: {', '.join(_OPS)})", f"{subkey}.op")
    return op


def _threshold(entry: Entry, table, subkey: str) -> Threshold:
    check_keys(entry, table, _CHECK_KEYS["threshold"], ("metric", "op", "value", "run"), subkey)
    value = get_typed(entry, table, "value", (bool, int, float), subkey=subkey)
    return Threshold(_run_at(entry, table, "run", subkey), get_typed(entry, table, "metric", str, subkey=subkey),
                     _op_at(entry, table, subkey), value if isinstance(value, bool) else float(value),
                     get_typed(entry, table, "abs", bool, default=False, subkey=subkey))


def _ratio(entry: Entry, table, subkey: str) -> Ratio:
    check_keys(entry, table, _CHECK_KEYS["ratio"], ("metric", "op", "factor", "a", "b"), subkey)
    return Ratio(_run_at(entry, table, "a", subkey), _run_at(entry, table, "b", subkey),
                 get_typed(entry, table, "metric", str, subkey=subkey), _op_at(entry, table, subkey),
                 float(get_typed(entry, table, "factor", (int, float), subkey=subkey)),
                 get_typed(entry, table, "strict", bool, default=True, subkey=subkey))


def _combinator(kind, word: str):
    def build(entry: Entry, table, subkey: str, book: RuleBook, depth: int):
        check_keys(entry, table, (word, "label", "source"), (word,), subkey)
        parts = get_typed(entry, table, word, list, subkey=subkey)
        if not parts:
            raise entry.error("needs at least one part", f"{subkey}.{word}")
        return kind(tuple(build_node(p, entry, f"{subkey}.{word}[{i}]", book, depth) for i, p in enumerate(parts)),
                    get_typed(entry, table, "label", str, default="", subkey=subkey))
    return build


def _not(entry: Entry, table, subkey: str, book: RuleBook, depth: int) -> Not:
    check_keys(entry, table, ("not", "label", "source"), ("not",), subkey)
    return Not(build_node(table["not"], entry, f"{subkey}.not", book, depth),
               get_typed(entry, table, "label", str, default="", subkey=subkey))


def _use(entry: Entry, table, subkey: str, book: RuleBook, depth: int):
    name = get_typed(entry, table, "rule", str, subkey=subkey)
    params = {k: v for k, v in table.items() if k != "rule"}
    bad = next((k for k, v in params.items() if not isinstance(v, str)), None)
    if bad is not None:
        raise entry.error(f"a rule's parameter is a string, got {params[bad]!r}", f"{subkey}.{bad}")
    return book.instantiate(name, params, entry, subkey, depth)


#: How a node is built, by the key that says what it is.
_NODE_KINDS: Mapping[str, Callable] = {"all_of": _combinator(AllOf, "all_of"), "any_of": _combinator(AnyOf, "any_of"),
                                       "not": _not, "rule": _use}


def build_node(table, entry: Entry, subkey: str, book: RuleBook, depth: int = 0):
    """The check tree of one node of a claims file: ``{metric, op, value, run}`` (a
    :class:`Threshold`), ``{metric, op, factor, a, b}`` (a :class:`Ratio`), ``{all_of = [...]}``,
    ``{any_of = [...]}``, ``{not = {...}}`` (each with an optional ``label``) or ``{rule = "name",
    <param> = "..."}`` (a named rule's use)."""
    if not isinstance(table, dict):
        raise entry.error(f"a check must be a table, got {table!r}", subkey)
    kind = next((k for k in _NODE_KINDS if k in table), None)
    if kind is not None:
        return _NODE_KINDS[kind](entry, table, subkey, book, depth)
    if "factor" in table:
        return _ratio(entry, table, subkey)
    if "value" in table:
        return _threshold(entry, table, subkey)
    raise entry.error("a check needs 'value' (a threshold), 'factor' (a ratio), 'all_of', 'any_of', 'not' or "
                      f"'rule'; got the keys {sorted(table)}", subkey)


def _claim(entry: Entry, book: RuleBook) -> Claim:
    table = check_keys(entry, entry.value, ("id", "paper", "text", "rule"), ("id", "paper", "text", "rule"))
    return Claim(get_typed(entry, table, "id", str), get_typed(entry, table, "paper", str),
                 get_typed(entry, table, "text", str), build_node(table["rule"], entry, ".rule", book), str(entry.file))


def rule_book(data: ClaimsData) -> RuleBook:
    """The named rules of the claims files (``[rules.<name>]``)."""
    for entry in data.table("rules").values():
        check_keys(entry, entry.value, (*_RULE_KEYS, *_NODE_KINDS, *_CHECK_KEYS["threshold"], *_CHECK_KEYS["ratio"],
                                        "label"))
    return RuleBook(data.table("rules"))


def claims_of(data: ClaimsData) -> tuple[Claim, ...]:
    """The claims of the claims files (``[[claims]]``), in file order; an id given twice is an error."""
    book = rule_book(data)
    claims, seen = [], {}
    for entry in data.array("claims"):
        claim = _claim(entry, book)
        if claim.id in seen:
            raise entry.error(f"claim id {claim.id!r} given twice (first in {seen[claim.id]})", ".id")
        seen[claim.id] = entry.file
        claims.append(claim)
    return tuple(claims)


def load_claims(folder: Path | str | None = None) -> tuple[Claim, ...]:
    """The claims of a claims folder, built with the project's rules and the folder's own.

    ``folder`` None: the project's claims (``experiments/claims/``). A user's folder (e.g.
    ``my_experiments/claims/``) may use every rule of the project's ``rules.toml`` and define
    its own; its claims are only its own.
    """
    if folder is None or Path(folder).resolve() == PROJECT_CLAIMS_DIR:
        return claims_of(read_claims_data([PROJECT_CLAIMS_DIR]))
    merged = read_claims_data([PROJECT_CLAIMS_DIR, folder])
    own = read_claims_data([folder]).array("claims")
    return claims_of(ClaimsData(merged.tables, {**merged.arrays, "claims": own}))


def claims_for(experiments_dir: Path | str) -> tuple[Claim, ...]:
    """The claims about the experiments of ``experiments_dir``: its ``claims/`` folder's, or
    the project's when it has none."""
    folder = Path(experiments_dir) / "claims"
    return load_claims(folder if folder.is_dir() else None)


def rule(name: str, **params: str):
    """The project's rule ``name`` with its parameters, e.g. ``rule("keeps_balance", run="rip_lqr")``."""
    data = read_claims_data([PROJECT_CLAIMS_DIR])
    where = Entry({}, PROJECT_CLAIMS_DIR, f"rule({name!r})")
    return rule_book(data).instantiate(name, params, where, "")


#: The project's claims, read from ``experiments/claims/`` (P97-1 … P97-9, H13, H13-printed).
CLAIMS: tuple[Claim, ...] = load_claims()

#: The rule "keeps balance" on one run, as the sweeps' cells and the seed tables apply it.
_KEEPS_BALANCE = rule("keeps_balance", run="cell")


def keeps_balance_metrics(metrics: Mapping[str, float]) -> bool:
    """The rule ``keeps_balance`` of ``rules.toml`` on one run's metrics (the sweeps' cells):
    balanced, saturated ≤ 5 %; a missing metric counts as not keeping balance."""
    try:
        return _KEEPS_BALANCE.evaluate({parse_run("cell"): metrics})[0].passed is True
    except NotMeasured:
        return False


@dataclass(frozen=True)
class Verdict:
    """A claim's verdict: "holds", "fails" or "not measured", with the evaluated rule.

    ``seeds`` is the number of seeds the rule was evaluated under (1 when no run it reads was
    repeated), ``seeds_holding`` under how many of them it held. The claim holds only if it
    holds under every seed.
    """

    claim: Claim
    verdict: str
    lines: tuple[Line, ...]
    reason: str = ""
    seeds: int = 0
    seeds_holding: int = 0

    @property
    def seed_count(self) -> str:
        """``k/n``: under how many of the seeds the claim held ("—" if not measured)."""
        return f"{self.seeds_holding}/{self.seeds}" if self.seeds else "—"


def evaluate(claim: Claim, results: Results) -> Verdict:
    """The claim's verdict from the measured metrics (its rule evaluated, line by line).

    Runs with several seeds are compared seed by seed: under seed i every repeated run takes
    its i-th seed's metrics (a run made once stands for every seed). The verdict is "holds"
    only if the rule holds under every seed, "fails" otherwise, and says under how many it
    held (``seeds_holding`` of ``seeds``).
    """
    try:
        lines = claim.rule.evaluate(results)
    except NotMeasured as exc:
        return Verdict(claim, "not measured", (), str(exc))
    per_seed = lines[0].per_seed
    return Verdict(claim, "holds" if all(per_seed) else "fails", tuple(lines),
                   seeds=len(per_seed), seeds_holding=sum(per_seed))


def evaluate_all(results: Results, claims: Sequence[Claim] = CLAIMS) -> list[Verdict]:
    """Every claim's verdict."""
    return [evaluate(c, results) for c in claims]


def runs_needed(claims: Sequence[Claim] = CLAIMS) -> set[Run]:
    """The runs the claims' rules read (what the reproduction must make)."""
    found: set[Run] = set()

    def walk(node) -> None:
        for attr in ("run", "a", "b"):
            if isinstance(getattr(node, attr, None), Run):
                found.add(getattr(node, attr))
        for part in getattr(node, "parts", ()):
            walk(part)
        if hasattr(node, "part"):
            walk(node.part)

    for c in claims:
        walk(c.rule)
    return found
