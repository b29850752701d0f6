"""Time the co-simulation master: 10 s of the pendulum's implementation (1000 ticks), FMU back
end, recorded to memory. Prints JSON.

``best`` is the fastest untimed run (``loop_s``, the reset before tick 0 included). ``stages``
is one run with every stage timed (each timed call adds ~0.3 us of its own), per tick in us:

* ``plant_step``, ``plant_outputs``: the back end;
* ``controller_update``, ``controller_diagnostics``: the control law (its ``diagnostics_row``
  where it has one, as the master calls it, else ``diagnostics``);
* ``rig_measure_own``: the rig's side around ``plant.outputs()`` (events, the sensor chains up to
  their raw readings); ``rig_apply``: the actuator chain; ``rig_step_own``: around ``plant.step``;
* ``controller_side_own``: the controller's side around the law (conversions, reference,
  diagnostics row, command);
* ``rows_and_record``: the rows merged from both sides and handed to the recorder;
* ``driver``: the rest of the tick loop (the direct call joining the two sides);
* ``master_us_per_tick`` (the rest besides plant and controller, as before the split): the sum
  of the bench's own stages.

``stages`` is the Python tick's (with the C tick, :mod:`afc_hil.loop.native_tick`, there are no
stages in Python to time). ``own_replayed`` is the master's own work without timers (:mod:`replay_loop`): the run recorded
at its plant and controller, then replayed with both stood in for by the recording, so the
instruments, reference, rows and recorder do the real run's work on its values (``rows_match``:
the rows the same to the bit). ``tick_us`` is the replayed tick loop per tick (best, median of
``--repeat`` × 3 runs, alternated with the real one, ``real_tick_us``), ``replay_calls_us`` the
replays' own four calls alone, and ``master_us_per_tick`` the first best less the second: the
figure for the target (the stage-timed sum counts ~0.3 µs per timer besides); under ``native``
on the C tick (where the loop qualifies, ``native_tick``), under ``python`` on the Python tick.

``plant_call_alone_us`` is the plant call without the loop or the timers: ``outputs()`` then
``step(u, dt)``, 20 000 times on the experiment's plant (reset with its parameters), best of 5,
per call in us; ``fused`` is the FMU back end's one native call per step
(:mod:`plant_emulators.fmu.fused_step`), ``three_calls`` the same FMU with ``fused=False``
(setReal, doStep, getReal from Python).

    .venv/bin/python benchmarks/master_overhead.py [--backend fmu2] [--repeat 5]
    AFC_HIL_COMPILED=1 .venv/bin/python benchmarks/master_overhead.py ...   # the compiled controllers

``--presplit WORKTREE`` instead compares the tick loop with the pre-split master (a ``git
worktree`` of commit 8ce315c: its ``afc_hil/loop/master.py`` and its instruments, loaded beside
the current ones in this process) on the same FMU, controller and instrument configuration:
runs interleaved A, B, B, A, ..., each one's tick loop (reset not included) timed in CPU time,
per tick in us; also with a do-nothing plant and controller (the master's and instruments' own
work)::

    git worktree add --detach /tmp/presplit 8ce315c
    .venv/bin/python benchmarks/master_overhead.py --presplit /tmp/presplit [--repeat 40]
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import importlib.util
import json
import os
import statistics
import sys
import time
import types
from pathlib import Path

from afc_hil.controllers.compiled import compiled_requested
from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import _loop, _make_plant, make_controller  # the runner's own wiring
from afc_hil.loop import master, native_tick
from afc_hil.loop.controller_side import ControllerSide
from afc_hil.loop.master import run_loop
from afc_hil.loop.rig import RigSide
from afc_hil.sessions.data import Recorder

sys.path.insert(0, str(Path(__file__).resolve().parent))
import replay_loop  # noqa: E402  (this folder's helper)

ROOT = Path(__file__).resolve().parents[1]


class Timed:
    """Wraps ``owner.name`` (an instance's or a class's attribute) and adds up the time spent in it."""

    def __init__(self, owner, name: str) -> None:
        self.total, self.owner, self.name = 0.0, owner, name
        self.inner = inner = getattr(owner, name)

        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                self.total += time.perf_counter() - t0

        setattr(owner, name, timed)

    def restore(self) -> None:
        setattr(self.owner, self.name, self.inner)


def _build(backend: str, file: str, conditions: str):
    exp = load_experiment(ROOT / "experiments" / file)
    cond, dist = exp.condition(conditions), exp.disturbance("nominal", conditions)
    plant, _ = _make_plant(exp, backend)
    return plant, _loop(exp, cond, dist, plant, make_controller(exp, conditions), exp.duration, exp.seed)


def untimed(backend: str, file: str, conditions: str) -> float:
    plant, loop = _build(backend, file, conditions)
    t0 = time.perf_counter()
    run_loop(loop, [Recorder()], {})
    total = time.perf_counter() - t0
    plant.close()
    return total


class Clock:
    """Adds up the time spent in the functions it wraps, by name."""

    def __init__(self) -> None:
        self.total: dict[str, float] = {}

    def wrap(self, name: str, fn):
        self.total.setdefault(name, 0.0)
        total = self.total

        def timed(*args):
            t0 = time.perf_counter()
            try:
                return fn(*args)
            finally:
                total[name] += time.perf_counter() - t0

        return timed


def _timing_armed(clock: Clock, armed, names: tuple[str, ...]):
    """A side's ``_armed`` whose tick functions are timed under ``names``."""

    def timed_armed(side):
        made = armed(side)
        made = made if isinstance(made, tuple) else (made,)
        wrapped = tuple(clock.wrap(name, fn) for name, fn in zip(names, made))
        return wrapped if len(wrapped) > 1 else wrapped[0]

    return timed_armed


def stages(backend: str, file: str, conditions: str) -> dict:
    """One run of the Python tick with every stage timed (the C tick has no stages to wrap)."""
    with _native_tick(False):
        return _stages(backend, file, conditions)


@contextlib.contextmanager
def _native_tick(on: bool):
    """The C tick (:mod:`afc_hil.loop.native_tick`) on or off for the block."""
    before = os.environ.get(native_tick.SWITCH)
    os.environ[native_tick.SWITCH] = "1" if on else "0"
    try:
        yield
    finally:
        if before is None:
            del os.environ[native_tick.SWITCH]
        else:
            os.environ[native_tick.SWITCH] = before


def _stages(backend: str, file: str, conditions: str) -> dict:
    plant, loop = _build(backend, file, conditions)
    n = loop.n_ticks
    timers = {
        "plant_step": Timed(plant, "step"), "plant_outputs": Timed(plant, "outputs"),
        "controller_update": Timed(loop.controller, "update"),
        "controller_diagnostics": Timed(loop.controller, "diagnostics_row" if hasattr(loop.controller, "diagnostics_row")
                                        else "diagnostics"),  # the one the master calls each tick
        "reset": Timed(master, "_reset"),
    }
    clock = Clock()
    patched = [(RigSide, "_armed", RigSide._armed), (ControllerSide, "_armed", ControllerSide._armed),
               (master, "row_merger", master.row_merger)]
    RigSide._armed = _timing_armed(clock, RigSide._armed, ("rig_measure", "rig_apply", "rig_step"))
    ControllerSide._armed = _timing_armed(clock, ControllerSide._armed, ("controller_side",))
    master.row_merger = lambda *args: clock.wrap("rows", patched[2][2](*args))
    recorder = Recorder()
    record = Timed(recorder, "record_rows")
    try:
        t0 = time.perf_counter()
        run_loop(loop, [recorder], {})
        total = time.perf_counter() - t0
    finally:
        for owner, name, value in patched:
            setattr(owner, name, value)
        for timer in timers.values():
            timer.restore()
    plant.close()
    s = {name: timer.total for name, timer in timers.items()} | clock.total
    s["rows_and_record"] = s["rows"] + record.total
    own = {
        "rig_measure_own": s["rig_measure"] - s["plant_outputs"],
        "rig_apply": s["rig_apply"],
        "rig_step_own": s["rig_step"] - s["plant_step"],
        "controller_side_own": s["controller_side"] - s["controller_update"] - s["controller_diagnostics"],
        "rows_and_record": s["rows_and_record"],
    }
    ticks = total - s["reset"]
    driver = ticks - s["rig_measure"] - s["rig_apply"] - s["rig_step"] - s["controller_side"] - s["rows_and_record"]
    per_tick = {k: 1e6 * v / n for k, v in {
        "plant_step": s["plant_step"], "plant_outputs": s["plant_outputs"],
        "controller_update": s["controller_update"], "controller_diagnostics": s["controller_diagnostics"],
        **own, "driver": driver}.items()}
    master_us = sum(per_tick[k] for k in (*own, "driver"))
    return {"loop_s_timed": total, "reset_s": s["reset"], "ticks": n, "us_per_tick": per_tick,
            "master_us_per_tick": master_us}


def own_replayed(backend: str, file: str, conditions: str, repeat: int) -> dict:
    """``own_replayed``: the master's own work per tick, the plant and controller replayed, on
    the C tick (``native``, where the loop qualifies: ``native_tick`` says, or why not) and on
    the Python tick (``python``)."""
    plant, loop = _build(backend, file, conditions)
    why = native_tick.native_ticks(RigSide.of(loop), ControllerSide.of(loop), 0, float, (), 1, 0.01, None)[1]
    plant.close()
    out = {"native_tick": why or "used"}
    for key, on in (("native", True), ("python", False)):
        with _native_tick(on):
            out[key] = _own_replayed(backend, file, conditions, repeat)
    return out


def _own_replayed(backend: str, file: str, conditions: str, repeat: int) -> dict:
    plant, loop = _build(backend, file, conditions)
    try:
        rec = replay_loop.record_run(loop)
        replayed = replay_loop.replay(loop, rec)
        real, own = {"best": []}, {"best": []}
        for r in range(3 * repeat):  # alternated, so a slow minute of the host hits both
            for which, lp in ((real, loop), (own, replayed)) if r % 2 == 0 else ((own, replayed), (real, loop)):
                us = replay_loop.tick_loop_us(lp, 1)
                which["best"].append(us["best"])
        calls = replay_loop.replay_calls_us(loop, rec, 5)
        tick = {"best": min(own["best"]), "median": statistics.median(own["best"])}
        return {"rows_match": replay_loop.replayed_rows_match(loop, rec), "tick_us": tick,
                "real_tick_us": {"best": min(real["best"]), "median": statistics.median(real["best"])},
                "replay_calls_us": calls, "master_us_per_tick": tick["best"] - calls}
    finally:
        plant.close()


def _plant_call_us(plant, params, x0, dt: float, calls: int = 20_000, repeat: int = 5) -> float:
    """Best per-call time (us) of ``outputs(); step(0.5, dt)`` over ``calls`` calls."""
    best = float("inf")
    for _ in range(repeat):
        plant.reset(params, x0)
        outputs, step = plant.outputs, plant.step
        t0 = time.perf_counter()
        for _ in range(calls):
            outputs()
            step(0.5, dt)
        best = min(best, time.perf_counter() - t0)
    return 1e6 * best / calls


def plant_call_alone(backend: str, file: str, conditions: str) -> dict:
    """``plant_call_alone_us``: the experiment's FMU stepped alone, fused and three calls."""
    from plant_emulators.fmu.backend import FmuPlant

    plant, loop = _build(backend, file, conditions)
    result = {}
    try:
        if not isinstance(plant, FmuPlant):
            return {type(plant).__name__: _plant_call_us(plant, loop.plant_params, loop.x0, loop.period_s)}
        three = FmuPlant(plant.spec.name, plant.fmi_version, plant.path, fused=False)
        try:
            for _ in range(2):  # alternated, so a slow minute of the host hits both
                for key, which in (("fused" if plant.fused else "step", plant), ("three_calls", three)):
                    us = _plant_call_us(which, loop.plant_params, loop.x0, loop.period_s)
                    result[key] = min(result.get(key, us), us)
        finally:
            three.close()
    finally:
        plant.close()
    return result


def _presplit(worktree: Path):
    """The pre-split master module, and a function turning a current chain into one of the
    pre-split instruments (same kinds, same fields)."""
    name = "plant_emulators._presplit_instruments"
    if name not in sys.modules:
        folder = worktree / "plant_emulators" / "instruments"
        spec = importlib.util.spec_from_file_location(name, folder / "__init__.py",
                                                      submodule_search_locations=[str(folder)])
        sys.modules[name] = module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    old_instruments = sys.modules[name]
    path = worktree / "afc_hil" / "loop" / "master.py"
    source = path.read_text().replace("from plant_emulators.instruments import", f"from {name} import")
    old_master = sys.modules["presplit_master"] = types.ModuleType("presplit_master")
    exec(compile(source, str(path), "exec"), old_master.__dict__)

    def old_chain(chain):
        return old_instruments.Chain([old_instruments.INSTRUMENTS.get(i.kind)(
            **{f.name: getattr(i, f.name) for f in dataclasses.fields(i)}) for i in chain.instruments])

    def old_loop(loop):
        return old_master.Loop(
            loop.plant, loop.controller,
            [old_master.SensorPath(s.name, s.output_index, old_chain(s.chain)) for s in loop.sensors],
            old_chain(loop.actuator), loop.reference, loop.reference_output_index, loop.period_s,
            loop.n_ticks, loop.seed, loop.to_reference_units, loop.plant_params, loop.x0, loop.scenario)

    return old_master, old_loop


class _IdlePlant:
    """A plant that does nothing: constant outputs (the spec of the plant it stands for)."""

    def __init__(self, plant) -> None:
        self.spec = plant.spec
        self._y = tuple(plant.outputs())

    def reset(self, params=None, x0=None) -> None:
        pass

    def step(self, u, dt) -> None:
        pass

    def outputs(self):
        return self._y


class _IdleController:
    """A controller that does nothing: u = 0, no diagnostics."""

    id, mode, safe_output = "idle", "run", 0.0

    def reset(self) -> None:
        pass

    def update(self, k, t, sensors, reference) -> float:
        return 0.0

    def diagnostics(self) -> dict:
        return {}


def presplit_ab(worktree: Path, backend: str, file: str, conditions: str, repeat: int) -> dict:
    """The A/B of the tick loop: pre-split master (A) against the current one (B), interleaved."""
    old_master, old_loop = _presplit(worktree)
    plant, loop = _build(backend, file, conditions)
    idle = dataclasses.replace(loop, plant=_IdlePlant(plant), controller=_IdleController())
    result = {}
    for case, new in (("experiment", loop), ("do_nothing", idle)):
        old = old_loop(new)
        times = {"presplit": [], "split": []}
        originals = [(m, replay_loop.tick_timer(m, times[key], time.process_time)) for m, key in ((old_master, "presplit"), (master, "split"))]
        runs = ((old_master.run_loop, old), (run_loop, new))
        try:
            for r in range(repeat):
                for run, lp in (runs if r % 2 == 0 else runs[::-1]):
                    run(lp, [Recorder()], {})
        finally:
            for module, ticks in originals:
                module._ticks = ticks
        per_tick = {key: [1e6 * v / loop.n_ticks for v in vs] for key, vs in times.items()}
        med = {key: statistics.median(v) for key, v in per_tick.items()}
        low = {key: min(v) for key, v in per_tick.items()}
        result[case] = {"us_per_tick_median": med, "us_per_tick_min": low,
                        "split_over_presplit_median": med["split"] / med["presplit"] - 1.0,
                        "split_over_presplit_min": low["split"] / low["presplit"] - 1.0}
    plant.close()
    return {"benchmark": "master_overhead_presplit_ab", "backend": backend, "file": file, "conditions": conditions,
            "repeat": repeat, "ticks": loop.n_ticks, "cpu_time": "process_time, tick loop only", **result}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--backend", default="fmu2")
    p.add_argument("--file", default="p97_rip_lqr.toml")
    p.add_argument("--conditions", default="implementation")
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--presplit", type=Path, help="a git worktree of 8ce315c: A/B against its master")
    args = p.parse_args()
    if args.presplit is not None:
        print(json.dumps(presplit_ab(args.presplit, args.backend, args.file, args.conditions, args.repeat), indent=2))
        return
    runs = [untimed(args.backend, args.file, args.conditions) for _ in range(args.repeat)]
    timed = min((stages(args.backend, args.file, args.conditions) for _ in range(args.repeat)),
                key=lambda r: r["loop_s_timed"])
    print(json.dumps({"benchmark": "master_overhead", "backend": args.backend, "file": args.file,
                      "conditions": args.conditions, "controller_path": "compiled" if compiled_requested() else "python",
                      "targets_us_per_tick": {"master": "<= 3", "plant_step + plant_outputs": "<= 3"}, "best": {"loop_s": min(runs)}, "loop_s_all": runs,
                      "stages": timed,
                      "own_replayed": own_replayed(args.backend, args.file, args.conditions, args.repeat),
                      "plant_call_alone_us": plant_call_alone(args.backend, args.file, args.conditions)}, indent=2))


if __name__ == "__main__":
    main()
