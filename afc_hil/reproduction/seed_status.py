"""What the seeds of one repeated cell say: in how many the pendulum keeps balance.

A cell is one design under one disturbance (and strength) run under several seeds
(:data:`~afc_hil.reproduction.plan.REPLICATES`). Its status counts the seeds under which the
design keeps balance (balanced, at most 5 % of the window's ticks at the input limit, no fall: the
claims' rule, :func:`~afc_hil.reproduction.claims.keeps_balance_metrics`) and those under which
the swing-up never handed over, and says whether every seed gave the very same run (then
no random stream acts in that cell).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from afc_hil.reproduction.claims import keeps_balance_metrics


def caught(metrics: Mapping[str, float]) -> bool:
    """The swing-up handed over to the balancing law (``caught_at`` is not NaN)."""
    return not math.isnan(metrics.get("caught_at", math.nan))


def status_word(metrics: Mapping[str, float]) -> str:
    """"keeps balance", "fails" or "not caught" for one run."""
    if not caught(metrics):
        return "not caught"
    return "keeps balance" if keeps_balance_metrics(metrics) else "fails"


def _same(a: float, b: float) -> bool:
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def identical(runs: Sequence[Mapping[str, float]]) -> bool:
    """Every run has the same metrics, bit for bit (NaN equal to NaN)."""
    first = runs[0]
    return all(m.keys() == first.keys() and all(_same(m[k], first[k]) for k in first) for m in runs[1:])


@dataclass(frozen=True)
class CellStatus:
    """A cell's outcome over its seeds.

    Attributes
    ----------
    seeds : int
        Runs that finished (one per seed).
    kept : int
        Seeds under which the design keeps balance.
    not_caught : int
        Seeds under which the swing-up never caught the pendulum.
    identical : bool
        Every seed gave the same metrics (the seed does not act in this cell).
    """

    seeds: int
    kept: int
    not_caught: int
    identical: bool

    @classmethod
    def of(cls, runs: Sequence[Mapping[str, float]]) -> "CellStatus":
        return cls(len(runs), sum(keeps_balance_metrics(m) and caught(m) for m in runs),
                   sum(not caught(m) for m in runs), len(runs) > 1 and identical(runs))

    @property
    def all_keep(self) -> bool:
        return self.seeds > 0 and self.kept == self.seeds

    @property
    def any_fails(self) -> bool:
        return self.kept < self.seeds

    @property
    def text(self) -> str:
        """``keeps balance 3/3``, ``keeps balance 2/3``, ``fails 3/3``, ``not caught 3/3``
        (``(1 not caught)`` when some seeds never caught), ``=`` when the seeds gave identical runs."""
        n = self.seeds
        if self.not_caught == n:
            head = f"not caught {n}/{n}"
        elif self.kept == 0:
            head = f"fails {n - self.not_caught}/{n}" + (f" ({self.not_caught} not caught)" if self.not_caught else "")
        else:
            head = f"keeps balance {self.kept}/{n}" + (f" ({self.not_caught} not caught)" if self.not_caught else "")
        return head + (" =" if self.identical else "")


def legend(seeds: int) -> str:
    """The legend printed under every table of cell statuses, for cells of ``seeds`` seeds."""
    derived = f"{seeds - 1} derived from it" if seeds > 2 else ("one derived from it" if seeds == 2 else "")
    whose = f"(the experiment file's and {derived})" if derived else "(the experiment file's)"
    return (f"Each cell: under how many of its seeds {whose} the design keeps balance (balanced over the last "
            "2 s, at most 5 % of the window's ticks at the ±5 V limit, no fall after the catch), fails, or is never "
            "caught by the swing-up; '=' marks a cell whose seeds gave identical runs (no random stream acts there).")
