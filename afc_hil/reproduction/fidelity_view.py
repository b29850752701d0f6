"""How the report shows the fidelity engine's data (issue 10, :mod:`afc_hil.reproduction.fidelity`):
each claim's verdict under every protocol, the strength ranges over which it stays, and the
catch statistics (the swing-up's hand-over) of its cells and of every cell.

Every function takes the engine's records (``ClaimFidelity``, ``ProtocolVerdict``,
``VerdictRange``, ``CatchStats``) and renders nothing when there are none, so the report reads
the same without the engine. The paper's protocol is each claim's first (its verdict is the
claims table's "verdict" column); the other protocols get a column each.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

from afc_hil.reproduction.doc import Cell, Doc

#: The catch metrics shown, each with its column header.
CATCH_COLUMNS = (("catch_time_s", "catch time (s)"), ("catch_base_rate_rad_s", "base rate at catch (rad/s)"),
                 ("catch_pend_rate_rad_s", "pendulum rate at catch (rad/s)"), ("falls", "falls"))

VerdictCell = Callable[[object], Cell]


def other_protocols(by_claim: Mapping[str, object]) -> list[tuple[str, str]]:
    """``(name, label)`` of every protocol after a claim's first (the paper's), in the engine's order."""
    seen: dict[str, str] = {}
    for f in by_claim.values():
        for p in f.protocols[1:]:
            seen.setdefault(p.protocol, p.label)
    return list(seen.items())


def table_header(by_claim: Mapping[str, object]) -> list[str]:
    """The claims table's extra columns: one per other protocol, and the ranges if any claim has one."""
    ranged = any(f.ranges for f in by_claim.values())
    return [label for _, label in other_protocols(by_claim)] + (["strength range (same verdict)"] if ranged else [])


def table_cells(f, by_claim: Mapping[str, object], verdict_cell: VerdictCell) -> list[str | Cell]:
    """A claim's extra cells (— where the claim has no such protocol or range)."""
    mine = {p.protocol: p.verdict for p in f.protocols} if f is not None else {}
    cells: list[str | Cell] = [verdict_cell(mine[name]) if name in mine else "—"
                               for name, _ in other_protocols(by_claim)]
    if any(g.ranges for g in by_claim.values()):
        cells.append(ranges_text(f))
    return cells


def ranges_text(f) -> str:
    """Per protocol, the verdict at the default and the strengths over which it stays:
    ``paper: fails over bolt_wobble_rms 0.002–0.04 m, tip_mass 0–0.2 kg; balance: ...`` (— when
    the claim has no range, "not measured" when none was measured; the defaults are in the
    claim's section)."""
    ranges = f.ranges if f is not None else ()
    if ranges and all(r.lo is None for r in ranges):
        return "not measured"
    by_protocol: dict[str, list] = {}
    for r in ranges:
        by_protocol.setdefault(r.protocol, []).append(r)
    return "; ".join(f"{protocol}: {_over(rs)}" for protocol, rs in by_protocol.items()) or "—"


def _over(ranges: Sequence[object]) -> str:
    """``fails over bolt_wobble_rms 0.002–0.04 m, tip_mass 0–0.2 kg`` (each range's own verdict
    when they differ; ``tip_mass not measured`` for a range that was not)."""
    words = {r.verdict for r in ranges if r.lo is not None}
    spans = [f"{r.parameter} not measured" if r.lo is None else
             (f"{r.verdict} " if len(words) > 1 else "") + f"{r.parameter} {_bounds(r.lo, r.hi)} {r.unit}"
             for r in ranges]
    return (f"{words.pop()} over " if len(words) == 1 else "") + ", ".join(spans)


def _bounds(lo: float, hi: float) -> str:
    return f"{lo:.3g}" if lo == hi else f"{lo:.3g}–{hi:.3g}"


def claim_block(doc: Doc, f, verdict_cell: VerdictCell) -> None:
    """Under a claim: its verdict per protocol (and a word where they differ), its ranges level by
    level, its cells' catch."""
    if f is None:
        return
    if len(f.protocols) > 1:
        doc.table(["protocol", "verdict"], [[p.label, verdict_cell(p.verdict)] for p in f.protocols])
        if f.differ:
            doc.para("The protocols give different verdicts: how the pendulum is handed over, not only the "
                     "balancing design, decides this claim.")
    if f.ranges:
        doc.para("The verdict over the strengths of each sweep (the claim's runs of that disturbance replaced by "
                 "the sweep's cell at each level, under the same seeds):")
        doc.table(["protocol", "strength", "stays as at the default", "per level: verdict k/n"],
                  [[r.protocol, f"{r.parameter} ({r.unit})", r.text(),
                    ", ".join(f"{level:g}: {word} {kn}" for level, word, kn in r.per_level)] for r in f.ranges])
    if f.catch:
        doc.para("The catch in the cells this claim reads, min–max over the seeds:")
        doc.table(catch_header(), catch_rows(f.catch))


def _span(lo_hi: tuple[float, float]) -> str:
    """``min–max``, ``min … max`` when a bound is negative (once when alike; — when not measured)."""
    shown = ["—" if math.isnan(x) else f"{x:.3g}".replace("-", "−") for x in lo_hi]
    if shown[0] == shown[1]:
        return shown[0]
    return " … ".join(shown) if any(x < 0 for x in lo_hi) else "–".join(shown)


def catch_header() -> list[str]:
    return ["protocol", "controller", "conditions", "disturbance", "strength", "seeds", *(h for _, h in CATCH_COLUMNS)]


def catch_rows(stats: Sequence[object]) -> list[list[str]]:
    """One row per cell (the engine's ``CatchStats``): each catch metric min–max over the seeds."""
    nan = (math.nan, math.nan)
    return [[c.protocol, c.controller, c.conditions, c.disturbance,
             "default" if c.level is None else f"{c.parameter} = {c.level:g}", str(c.n),
             *(_span(c.spread.get(metric, nan)) for metric, _ in CATCH_COLUMNS)] for c in stats]


def catch_section(doc: Doc, stats: Sequence[object]) -> None:
    """The catch in every pendulum cell (folded), if the engine measured it."""
    if not stats:
        return
    doc.heading("The catch in every cell", 2)
    doc.para("When and how the swing-up handed the pendulum over to the balancing law, per design, conditions, "
             "disturbance, strength and protocol, min–max over the cell's seeds; 'falls' counts the falls after "
             "the catch (docs/reproduction.md).")
    with doc.folded(f"The catch statistics of the {len(stats)} cells"):
        doc.table(catch_header(), catch_rows(stats))
