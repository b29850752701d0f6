"""The claims of [P97] and [H13], and their verdicts computed from measured metrics.

Each claim is a small declarative expression over the metrics of named runs, written once
here and printed in the report as it is evaluated, with the numbers behind it. A claim
whose runs were not made (or whose metric is missing) is "not measured"; a claim that the
bench contradicts is reported as "fails", never hidden.

A run is named by :class:`Run` (controller id, conditions, disturbance, variant). The rules
(docs/review.md, "Claims and their rules"):

========================  =================================================================
balanced                  ``balanced`` (wrapped angle < 0.1 rad over the last 2 s)
fails                     not balanced, or ``saturated_fraction`` > 5 % after the catch
base bounded              ``base_excursion_final`` < 0.5 rad (changed from ``base_drift``)
base keeps rotating       ``|base_rate_final|`` > 0.2 rad/s
input near zero           ``|mean_u|`` < 0.2 V
input settles non-zero    ``|mean_u|`` ≥ 0.2 V
input peaks above 5 V     ``max_abs_u_balance`` > 5 V (from the catch on: the catch transient)
no saturation             ``saturated_fraction`` ≤ 1 %
limit within 6 s          ``time_to_first_saturation`` ≤ 6 s
tracks better             ``iae`` lower by at least 10 %
about as well             ``iae`` at most 30 % higher
degrades                  ``iae`` or ``overshoot`` up by at least 30 %
cuts                      lower by at least 10 %
H13 tracks                ``max_abs_error_after_10s`` < 0.05 rad
H13 bounded               ``all_finite`` and ``max_abs_pole_angle`` < π/2
H13 estimates converge    ``estimation_error_max`` < 0.01 over the last 5 s
========================  =================================================================

NaN means "never" for ``settling_time`` and ``time_to_first_saturation`` (compared as +∞).

Seeds: a run may carry its metrics under several seeds (the pendulum's disturbed runs: the
experiment's seed and two derived from it). Every check is evaluated seed by seed, the
combinators (all of, any of, not) too, so a claim is decided under each seed as a whole; it
**holds only if it holds under every seed** and its verdict says under how many it held
(``Verdict.seed_count``, e.g. "2/3"); each check line ends with ``[k/n seeds]``.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

#: Disturbance names as the experiment files spell them.
NOMINAL, BOLTS, WATER, PUMP = "nominal", "bolts", "water", "pump"
IDEAL, IMPL = "ideal", "implementation"

#: Metrics whose NaN means "never happened" (compared as +inf).
NAN_IS_NEVER = frozenset({"settling_time", "time_to_first_saturation"})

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
    return "never" if math.isinf(value) and metric in NAN_IS_NEVER else f"{value:.4g}"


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


# ----------------------------------------------------------------------------- the rules


def balanced(run: Run):
    return Threshold(run, "balanced", "==", True)


#: "Keeps balance" allows at most this fraction of the window's ticks at the input limit.
KEEPS_BALANCE_MAX_SATURATION = 0.05


def fails(run: Run):
    return AnyOf((Threshold(run, "balanced", "==", False),
                  Threshold(run, "saturated_fraction", ">", KEEPS_BALANCE_MAX_SATURATION)), f"fails [{run}]")


def keeps_balance(run: Run):
    return AllOf((balanced(run), Threshold(run, "saturated_fraction", "<=", KEEPS_BALANCE_MAX_SATURATION)),
                 f"keeps balance [{run}]")


def keeps_balance_metrics(metrics: Mapping[str, float]) -> bool:
    """:func:`keeps_balance` on one run's metrics (the sweeps' cells): balanced, saturated ≤ 5 %."""
    return bool(metrics.get("balanced", False)) and metrics.get("saturated_fraction", 0.0) <= KEEPS_BALANCE_MAX_SATURATION


def base_bounded(run: Run):
    """Changed from the brief's ``base_drift`` < 0.5 rad: the LQR brings the base back to its
    start after the catch (1.26 rad at catch + 1 s, 0.00 from 4 s on), which ``base_drift``
    reads as drift; the excursion over the last 5 s is what "bounded, no drift" means."""
    return Threshold(run, "base_excursion_final", "<", 0.5)


def base_rotates(run: Run):
    return Threshold(run, "base_rate_final", ">", 0.2, absolute=True)


def input_near_zero(run: Run):
    return Threshold(run, "mean_u", "<", 0.2, absolute=True)


def input_nonzero(run: Run):
    return Threshold(run, "mean_u", ">=", 0.2, absolute=True)


def no_saturation(run: Run):
    return Threshold(run, "saturated_fraction", "<=", 0.01)


def limit_within_6s(run: Run):
    return Threshold(run, "time_to_first_saturation", "<=", 6.0)


def tracks_better(a: Run, b: Run):
    return Ratio(a, b, "iae", "<=", 0.9)


def about_as_well(a: Run, b: Run):
    return Ratio(a, b, "iae", "<=", 1.3, strict=False)


def degrades(a: Run, b: Run):
    """``a`` is worse than ``b``: iae or overshoot up by at least 30 %."""
    return AnyOf((Ratio(a, b, "iae", ">=", 1.3), Ratio(a, b, "overshoot", ">=", 1.3)), f"degrades [{a} vs {b}]")


def cuts(a: Run, b: Run, metric: str):
    return Ratio(a, b, metric, "<=", 0.9)


def h13_holds(run: Run):
    return AllOf((Threshold(run, "all_finite", "==", 1.0), Threshold(run, "max_abs_pole_angle", "<", math.pi / 2),
                  Threshold(run, "max_abs_error_after_10s", "<", 0.05),
                  Threshold(run, "estimation_error_max", "<", 0.01)), f"bounded, tracks, estimates converge [{run}]")


# ----------------------------------------------------------------------------- the claims


@dataclass(frozen=True)
class Claim:
    """A paper's claim: its id, its text and the rule its verdict is computed by."""

    id: str
    paper: str
    text: str
    rule: object


def _pendulum_designs() -> tuple[str, ...]:
    return ("rip_lqr", "rip_fl", "rip_afl", "rip_iafc", "rip_iafc_known", "rip_dafc_fl")


def _dafc_lqr_property(c: str):
    n, b, w = Run(c), Run(c, disturbance=BOLTS), Run(c, disturbance=WATER)
    return AllOf((balanced(n), base_bounded(n), keeps_balance(b), base_bounded(b), input_near_zero(b),
                  keeps_balance(w), base_bounded(w), input_near_zero(w)), f"LQR-like and robust [{c}]")


def _r(c, cond=IMPL, dist=NOMINAL, variant=""):
    return Run(c, cond, dist, variant)


CLAIMS: tuple[Claim, ...] = (
    Claim("P97-1", "P97", "LQR balances the nominal pendulum with every state bounded; it fails with bolts and with water.",
          AllOf((balanced(_r("rip_lqr")), base_bounded(_r("rip_lqr")), Threshold(_r("rip_lqr"), "all_finite", "==", 1.0),
                 fails(_r("rip_lqr", dist=BOLTS)), fails(_r("rip_lqr", dist=WATER))))),
    Claim("P97-2", "P97", "FL balances the nominal pendulum while the base keeps rotating at a nearly constant rate; "
          "its input settles at a non-zero value; in ideal conditions its input peaks above 5 V.",
          AllOf((balanced(_r("rip_fl")), base_rotates(_r("rip_fl")), input_nonzero(_r("rip_fl")),
                 Threshold(_r("rip_fl", IDEAL), "max_abs_u_balance", ">", 5.0)))),
    Claim("P97-3", "P97", "AFL works nominally; with bolts its input reaches the 5 V limit within 6 s.",
          AllOf((balanced(_r("rip_afl")), limit_within_6s(_r("rip_afl", dist=BOLTS))))),
    Claim("P97-4", "P97", "IAFC without plant knowledge behaves like AFL: fine nominally, hits the input limit with bolts.",
          AllOf((balanced(_r("rip_iafc")), limit_within_6s(_r("rip_iafc", dist=BOLTS))))),
    Claim("P97-5", "P97", "IAFC with plant knowledge keeps balance with bolts and with water without saturating.",
          AllOf((keeps_balance(_r("rip_iafc_known", dist=BOLTS)), no_saturation(_r("rip_iafc_known", dist=BOLTS)),
                 keeps_balance(_r("rip_iafc_known", dist=WATER)), no_saturation(_r("rip_iafc_known", dist=WATER))))),
    Claim("P97-6", "P97", "DAFC with the FL known controller keeps balance with bolts and water, input small around zero, "
          "base still drifting.",
          AllOf(tuple(p for d in (BOLTS, WATER) for p in (keeps_balance(_r("rip_dafc_fl", dist=d)),
                input_near_zero(_r("rip_dafc_fl", dist=d)), base_rotates(_r("rip_dafc_fl", dist=d)))))),
    Claim("P97-7", "P97", "DAFC initialized as LQR behaves like LQR nominally and keeps balance with bolts and water with "
          "the base bounded and mean input near zero; it is the only design with all of this.",
          AllOf((_dafc_lqr_property("rip_dafc_lqr"),
                 *(Not(_dafc_lqr_property(c), f"{c} also has all of it") for c in _pendulum_designs())))),
    Claim("P97-8", "P97", "Tank: FL tracks well with the degraded pump, worse on the nominal plant; IAFC tracks about as "
          "well with the pump and better nominally; the fuzzy parameters do not converge to the true plant.",
          AllOf((degrades(_r("tank_fl"), _r("tank_fl", dist=PUMP)),
                 about_as_well(_r("tank_iafc", dist=PUMP), _r("tank_fl", dist=PUMP)),
                 tracks_better(_r("tank_iafc"), _r("tank_fl")),
                 Threshold(_r("tank_iafc", dist=PUMP), "beta_hat_relative_error", ">", 0.1)))),
    Claim("P97-9", "P97", "Ball and beam: the fuzzy controller tracks well in ideal conditions and degrades with the "
          "photodiode's quantization and noise; DAFC in implementation cuts settling time, overshoot and steady-state "
          "error compared with the fuzzy controller.",
          AllOf((Threshold(_r("ballbeam_fuzzy", IDEAL), "settling_time", "<", math.inf),
                 degrades(_r("ballbeam_fuzzy"), _r("ballbeam_fuzzy", IDEAL)),
                 cuts(_r("ballbeam_dafc"), _r("ballbeam_fuzzy"), "settling_time"),
                 cuts(_r("ballbeam_dafc"), _r("ballbeam_fuzzy"), "overshoot"),
                 cuts(_r("ballbeam_dafc"), _r("ballbeam_fuzzy"), "steady_state_error")))),
    Claim("H13", "H13", "Every signal stays bounded, the output tracks (π/30) sin t with a small error after the "
          "transient, and the state estimation errors converge (the consistent reading).",
          h13_holds(_r("cartpole_dfls", IDEAL))),
    Claim("H13-printed", "H13", "The same, with the equations as printed (controller parameter reading = \"printed\").",
          h13_holds(_r("cartpole_dfls", IDEAL, variant="printed"))),
)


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
