"""The master's own work, timed without timers: a run replayed with its plant and controller
stood in for by recordings of themselves.

A stage-timed tick (``master_overhead.py``'s ``stages``) wraps some ten calls in timers of
~0.3 µs each, so its sum over the bench's stages counts the timers too. Here a real run is
first recorded at its plant's ``outputs()`` and its controller's ``update()`` (with the mode
after it) and ``diagnostics_row()`` (or ``diagnostics()``); the same loop is then run with a
:class:`ReplayPlant` and a :class:`ReplayController` that hand those values back in tick order.
Every instrument, the reference, the rows and the recorder then do exactly the real run's work
on the real run's values (:func:`replayed_rows_match` checks the rows are the same to the
bit), and the tick loop's time is the master's own work plus the replays' calls, which
:func:`replay_calls_us` times alone.

    recorded = record_run(loop)
    own_us = tick_loop_us(replay(loop, recorded))        # master + the replays' own calls
    own_us - replay_calls_us(recorded, loop.n_ticks)     # the master's own work
"""

from __future__ import annotations

import dataclasses
import statistics
import time
from dataclasses import dataclass, field

from afc_hil.loop import master
from afc_hil.loop.master import run_loop
from afc_hil.loop.wiring import Loop


@dataclass
class Recording:
    """One run's plant outputs and controller answers, tick by tick."""

    outputs: list = field(default_factory=list)
    u: list = field(default_factory=list)
    modes: list = field(default_factory=list)
    diagnostics: list = field(default_factory=list)
    diagnostics_by_row: bool = True
    rows: list = field(default_factory=list)  # the observers' rows of the recorded run


class RowsKept:
    """An observer that keeps each tick's rows as the master hands them over."""

    def __init__(self) -> None:
        self.rows: list = []

    def start(self, metadata, fields) -> None:
        self.rows = []

    def record_rows(self, t: float, rows: tuple) -> None:
        self.rows.append(rows)

    def finish(self) -> None:
        pass


def record_run(loop: Loop) -> Recording:
    """Run ``loop`` once, keeping what its plant and controller hand the master each tick."""
    plant, ctrl = loop.plant, loop.controller
    rec = Recording(diagnostics_by_row=hasattr(ctrl, "diagnostics_row"))
    diag_name = "diagnostics_row" if rec.diagnostics_by_row else "diagnostics"
    outputs, update, diagnostics = plant.outputs, ctrl.update, getattr(ctrl, diag_name)

    def kept_outputs():
        y = outputs()
        rec.outputs.append(tuple(y))
        return y

    def kept_update(*args):
        u = update(*args)
        rec.u.append(u)
        rec.modes.append(ctrl.mode)
        return u

    def kept_diagnostics():
        d = diagnostics()
        rec.diagnostics.append(d)
        return d

    patches = ((plant, "outputs", kept_outputs), (ctrl, "update", kept_update), (ctrl, diag_name, kept_diagnostics))
    own = [(owner, name, vars(owner).get(name)) for owner, name, _ in patches]  # an instance's own binding, or None
    for owner, name, fn in patches:
        setattr(owner, name, fn)
    kept = RowsKept()
    try:
        run_loop(loop, [kept], {})
    finally:
        for owner, name, before in own:
            if before is None:
                delattr(owner, name)  # the class's method shows again
            else:
                setattr(owner, name, before)
    rec.diagnostics = rec.diagnostics[-len(rec.u):]  # reset() asks for the keys once before tick 0
    rec.rows = kept.rows
    return rec


class ReplayPlant:
    """The recorded outputs, one per tick; ``step`` moves to the next."""

    def __init__(self, spec, outputs: list) -> None:
        self.spec, self._outputs, self._k, self.time = spec, outputs, 0, 0.0

    def reset(self, params=None, x0=None) -> None:
        self._k = 0

    def outputs(self):
        return self._outputs[self._k]

    def set_parameters(self, params) -> None:
        """A scenario event: its effect is in the recorded outputs already."""

    def step(self, u, dt) -> None:
        self._k += 1


class ReplayController:
    """The recorded u, mode and diagnostics, one per tick (``update`` moves to the next)."""

    def __init__(self, controller, rec: Recording) -> None:
        self.id, self.safe_output, self.mode = controller.id, controller.safe_output, rec.modes[0]
        self._u, self._modes, self._diag, self._k = rec.u, rec.modes, rec.diagnostics, -1
        self._keys = dict(controller.diagnostics())
        if rec.diagnostics_by_row:
            self.diagnostics_row = self._row

    def reset(self) -> None:
        self._k = -1

    def update(self, k, t, sensors, reference):
        self._k = j = self._k + 1
        self.mode = self._modes[j]
        return self._u[j]

    def diagnostics(self) -> dict:
        return self._keys if self._k < 0 else self._diag[self._k]

    def _row(self) -> tuple:
        return self._diag[self._k]


def replay(loop: Loop, rec: Recording, plant: bool = True, controller: bool = True) -> Loop:
    """``loop`` with its plant and controller (or only the one asked for) replaced by the
    recording's replays."""
    return dataclasses.replace(loop, plant=ReplayPlant(loop.plant.spec, rec.outputs) if plant else loop.plant,
                               controller=ReplayController(loop.controller, rec) if controller else loop.controller)


def replayed_rows_match(loop: Loop, rec: Recording) -> bool:
    """Whether a replayed run hands the observers the recorded run's rows, to the bit (repr)."""
    kept = RowsKept()
    run_loop(replay(loop, rec), [kept], {})
    return repr(kept.rows) == repr(rec.rows)


def tick_timer(module, times: list[float], clock=time.perf_counter):
    """Replace ``module._ticks`` by one that appends its ``clock`` time to ``times``; returns the original."""
    ticks = module._ticks

    def timed(*args):
        t0 = clock()
        ticks(*args)
        times.append(clock() - t0)

    module._ticks = timed
    return ticks


def tick_loop_us(loop: Loop, repeat: int) -> dict:
    """The tick loop alone (reset not included), µs per tick: best and median of ``repeat`` runs."""
    times: list[float] = []
    ticks = tick_timer(master, times)
    try:
        for _ in range(repeat):
            run_loop(loop, [RowsKept()], {})
    finally:
        master._ticks = ticks
    per_tick = [1e6 * s / loop.n_ticks for s in times]
    return {"best": min(per_tick), "median": statistics.median(per_tick)}


def replay_calls_us(loop: Loop, rec: Recording, repeat: int) -> float:
    """The replays' own calls of a tick (outputs, step, update, diagnostics), alone: best µs per tick."""
    replayed = replay(loop, rec)
    plant, ctrl = replayed.plant, replayed.controller
    diag = ctrl.diagnostics_row if rec.diagnostics_by_row else ctrl.diagnostics
    n, best = len(rec.u), float("inf")
    for _ in range(repeat):
        plant.reset(), ctrl.reset()
        outputs, step, update = plant.outputs, plant.step, ctrl.update
        t0 = time.perf_counter()
        for k in range(n):
            outputs()
            update(k, 0.0, None, None)
            diag()
            step(0.0, 0.01)
        best = min(best, time.perf_counter() - t0)
    return 1e6 * best / n
