"""How far a claim's verdict can be trusted: both protocols, k/n, the strength range, the catch.

Issue 10 found the pendulum's verdicts measuring the swing-up's hand-over rather than the
balancing designs. This module states each claim's verdict so that a reader sees what it rests on:

* **protocols**: the paper's (from hanging, the swing-up in front) and every protocol of
  ``experiments/claims/plan.toml`` ``[protocols]`` (``balance``: started in balance near upright,
  variant ``balance_only``), each verdict with its k/n over the seeds;
* **strength range**: for each of the reproduction's sweeps whose disturbance the claim reads,
  the verdict at every level (the claim's runs of that disturbance replaced by the sweep's cell
  at that level, under the same seeds) and the contiguous range of levels around the default over
  which it stays what it is at the default;
* **catch statistics**: per cell (design, conditions, disturbance, level) the spread over the
  seeds of ``catch_time_s``, ``catch_base_rate_rad_s``, ``catch_pend_rate_rad_s`` and ``falls``.

Everything is computed from the reproduction's :class:`~afc_hil.reproduction.sweep.JobResult`
list (:func:`claim_fidelity`, :func:`catch_table`); the report lays it out.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache

from afc_hil.reproduction.claims import CLAIMS, IMPL, Claim, Run, Verdict, evaluate, runs_needed
from afc_hil.reproduction.plan import PROTOCOLS, SWEEPS, Protocol, SweepSpec, main_results, sweep_cells
from afc_hil.reproduction.sweep import JobResult

#: The paper's protocol: the runs as the experiment files make them.
PAPER = Protocol("paper", "", "", "from hanging, swing-up in front (the paper's)")
#: The catch metrics (docs/metrics.md, rotary pendulum) whose spread :class:`CatchStats` gives.
CATCH_METRICS = ("catch_time_s", "catch_base_rate_rad_s", "catch_pend_rate_rad_s", "falls")

Results = Mapping[Run, Mapping[str, float] | tuple[Mapping[str, float], ...]]


@dataclass(frozen=True)
class ProtocolVerdict:
    """A claim's verdict under one protocol (``verdict.seed_count`` is its k/n)."""

    protocol: str
    label: str
    verdict: Verdict


@dataclass(frozen=True)
class VerdictRange:
    """The verdict over one sweep's levels, and the range around the default where it holds still.

    ``per_level`` holds (level, verdict, k/n); ``lo``/``hi`` bound the contiguous levels around
    ``default`` whose verdict equals the verdict at the default runs (None: not measured).
    """

    protocol: str
    parameter: str
    unit: str
    default: float
    verdict: str
    lo: float | None
    hi: float | None
    per_level: tuple[tuple[float, str, str], ...]

    def text(self) -> str:
        """E.g. ``"fails for tip_mass 0.05–0.2 kg (default 0.1)"``."""
        if self.lo is None:
            return f"{self.parameter}: not measured"
        span = f"{_num(self.lo)}" if self.lo == self.hi else f"{_num(self.lo)}–{_num(self.hi)}"
        return f"{self.verdict} for {self.parameter} {span} {self.unit} (default {_num(self.default)})"


@dataclass(frozen=True)
class CatchStats:
    """The catch of one cell over its seeds: (min, max) of each of :data:`CATCH_METRICS`."""

    controller: str
    conditions: str
    disturbance: str
    protocol: str
    parameter: str
    level: float | None
    n: int
    spread: Mapping[str, tuple[float, float]]

    def text(self) -> str:
        """E.g. ``"caught 1.9–1.9 s, base −2.2…−2.1 rad/s, pendulum −2.6…−2.5 rad/s, falls 0–0"``."""
        names = {"catch_time_s": ("caught", "s"), "catch_base_rate_rad_s": ("base", "rad/s"),
                 "catch_pend_rate_rad_s": ("pendulum", "rad/s"), "falls": ("falls", "")}
        parts = []
        for metric, (word, unit) in names.items():
            lo, hi = self.spread.get(metric, (math.nan, math.nan))
            parts.append(f"{word} {_num(lo)}" + ("" if lo == hi else f"…{_num(hi)}") + (f" {unit}" if unit else ""))
        return ", ".join(parts)


@dataclass(frozen=True)
class ClaimFidelity:
    """One claim: its verdict per protocol, whether they differ, its ranges and its cells' catch."""

    claim: Claim
    pendulum: bool
    protocols: tuple[ProtocolVerdict, ...]
    ranges: tuple[VerdictRange, ...]
    catch: tuple[CatchStats, ...]

    @property
    def differ(self) -> bool:
        """The protocols' verdicts differ (measured ones only)."""
        seen = {p.verdict.verdict for p in self.protocols if p.verdict.verdict != "not measured"}
        return len(seen) > 1


def _num(x: float | None) -> str:
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.3g}"


def _plant_controllers(results: Sequence[JobResult], plant: str) -> frozenset[str]:
    return frozenset(r.controller for r in results if r.plant == plant and r.controller)


def protocol_results(results: Sequence[JobResult], protocol: Protocol) -> Results:
    """The metrics the claims read under ``protocol``: the paper's runs, with every run of the
    protocol's plant replaced by its run under the protocol's variant (left out if not made)."""
    main = main_results(results)
    if not protocol.variant:
        return {run: m for run, m in main.items() if not _is_protocol_run(run)}
    plant = _plant_controllers(results, protocol.plant)
    out = {run: m for run, m in main.items() if run.controller not in plant and not _is_protocol_run(run)}
    for run, m in main.items():
        if run.controller in plant and run.variant == protocol.variant:
            out[Run(run.controller, run.conditions, run.disturbance, "")] = m
        elif run.controller in plant and run.variant and run.variant != protocol.variant:
            out[run] = m
    return out


def _is_protocol_run(run: Run) -> bool:
    return any(run.variant == p.variant for p in PROTOCOLS)


def is_pendulum_claim(claim: Claim, controllers: frozenset[str]) -> bool:
    """The claim reads a run of one of ``controllers`` (the pendulum's designs)."""
    return any(run.controller in controllers for run in runs_needed((claim,)))


@cache
def _default_level(plant: str, parameter: str) -> float:
    """The variables table's default of a disturbance parameter (the plant's parameter default)."""
    from plant_emulators.plant import make_plant

    plant_obj = make_plant(plant, backend="python")
    try:
        return float(plant_obj.spec.parameter_defaults[parameter])
    finally:
        plant_obj.close()


def _cells(results: Sequence[JobResult], sweep: SweepSpec, variant: str) -> dict[float, dict[str, tuple]]:
    """level -> controller -> the cell's metrics in seed order."""
    out: dict[float, dict[str, tuple]] = defaultdict(dict)
    for (controller, level), cell in sweep_cells(results, sweep, variant).items():
        out[level][controller] = tuple(r.metrics for r in cell)
    return out


def _at_level(base: Results, cells: Mapping[str, tuple], disturbance: str) -> dict:
    """``base`` with each implementation run of ``disturbance`` replaced by the level's cell."""
    out = dict(base)
    for controller, metrics in cells.items():
        out[Run(controller, IMPL, disturbance, "")] = metrics if len(metrics) > 1 else metrics[0]
    return out


def verdict_range(claim: Claim, base: Results, results: Sequence[JobResult], sweep: SweepSpec,
                  protocol: Protocol, verdict: str) -> VerdictRange | None:
    """The claim's verdict at each level of ``sweep`` under ``protocol`` (None if the claim
    reads no run of the sweep's disturbance)."""
    if not any(r.disturbance == sweep.disturbance and r.conditions == IMPL for r in runs_needed((claim,))):
        return None
    levels = []
    for level, cells in sorted(_cells(results, sweep, protocol.variant).items()):
        v = evaluate(claim, _at_level(base, cells, sweep.disturbance))
        levels.append((level, v.verdict, v.seed_count))
    default = _default_level(sweep.plant, sweep.parameter)
    lo, hi = _span(levels, default, verdict)
    return VerdictRange(protocol.name, sweep.parameter, sweep.unit, default, verdict, lo, hi, tuple(levels))


def _span(levels: Sequence[tuple[float, str, str]], default: float, verdict: str) -> tuple[float | None, float | None]:
    """The contiguous levels around the one nearest ``default`` whose verdict is ``verdict``."""
    if not levels:
        return None, None
    i0 = min(range(len(levels)), key=lambda i: abs(levels[i][0] - default))
    if levels[i0][1] != verdict:
        return None, None
    lo = hi = i0
    while lo > 0 and levels[lo - 1][1] == verdict:
        lo -= 1
    while hi < len(levels) - 1 and levels[hi + 1][1] == verdict:
        hi += 1
    return levels[lo][0], levels[hi][0]


def _stats(rows: Sequence[Mapping[str, float]]) -> dict[str, tuple[float, float]]:
    out = {}
    for metric in CATCH_METRICS:
        values = [float(m[metric]) for m in rows if metric in m and not math.isnan(float(m[metric]))]
        out[metric] = (min(values), max(values)) if values else (math.nan, math.nan)
    return out


def catch_table(results: Sequence[JobResult], plant: str = "RotaryPendulum") -> list[CatchStats]:
    """The catch of every cell of ``plant`` (main runs and sweep cells, every protocol)."""
    variants = {p.variant: p.name for p in PROTOCOLS} | {"": PAPER.name}
    groups: dict[tuple, list[Mapping[str, float]]] = defaultdict(list)
    for r in results:
        if r.plant != plant or r.error or r.job.variant not in variants:
            continue
        param, level = (r.job.disturbance_params[0] if r.job.disturbance_params else ("", None))
        key = (r.controller, r.job.conditions, r.job.disturbance, variants[r.job.variant], param, level)
        groups[key].append(r.metrics)
    return [CatchStats(*key, n=len(rows), spread=_stats(rows)) for key, rows in sorted(groups.items(), key=_order)]


def _order(item) -> tuple:
    c, cond, dist, proto, param, level = item[0]
    return (c, cond, dist, proto, param, -1.0 if level is None else level)


def _claim_catch(claim: Claim, table: Sequence[CatchStats]) -> tuple[CatchStats, ...]:
    """The main-run cells (no sweep level) of the runs the claim reads, every protocol."""
    wanted = {(r.controller, r.conditions, r.disturbance) for r in runs_needed((claim,)) if not r.variant}
    return tuple(s for s in table if s.level is None and (s.controller, s.conditions, s.disturbance) in wanted)


def claim_fidelity(results: Sequence[JobResult], claims: Sequence[Claim] = CLAIMS,
                   sweeps: Sequence[SweepSpec] = SWEEPS) -> list[ClaimFidelity]:
    """Every claim's verdict under each protocol, its strength ranges and its cells' catch."""
    table = catch_table(results)
    out = []
    for claim in claims:
        protocols = [PAPER] + [p for p in PROTOCOLS
                               if is_pendulum_claim(claim, _plant_controllers(results, p.plant))]
        verdicts, ranges = [], []
        for protocol in protocols:
            base = protocol_results(results, protocol)
            v = evaluate(claim, base)
            verdicts.append(ProtocolVerdict(protocol.name, protocol.label, v))
            if v.verdict == "not measured":
                continue
            for sweep in sweeps:
                r = verdict_range(claim, base, results, sweep, protocol, v.verdict)
                if r is not None:
                    ranges.append(r)
        out.append(ClaimFidelity(claim, len(protocols) > 1, tuple(verdicts), tuple(ranges), _claim_catch(claim, table)))
    return out


__all__ = ["CATCH_METRICS", "PAPER", "CatchStats", "ClaimFidelity", "ProtocolVerdict", "VerdictRange",
           "catch_table", "claim_fidelity", "protocol_results", "verdict_range"]
