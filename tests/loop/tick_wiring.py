"""Test helpers for the split tick: an experiment's loop as the runner wires it (Python plant),
and an independent minimal single-function loop (the tick as it was before the split), both
recording every tick's rows as they are handed to an observer."""

from __future__ import annotations

import zlib
from pathlib import Path

import numpy as np

from afc_hil.controllers.base import Reference
from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import _loop, _make_plant, make_controller
from afc_hil.loop.master import Loop, SensorPath, run_loop
from plant_emulators.instruments import Chain, build_instrument

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


def experiment_loop(file: str, conditions: str, disturbance: str = "nominal", duration: float | None = None) -> Loop:
    """The runner's own wiring of ``file`` in ``conditions`` on the Python emulator."""
    exp = load_experiment(EXPERIMENTS / file)
    cond, dist = exp.condition(conditions), exp.disturbance(disturbance, conditions)
    plant, _ = _make_plant(exp, "python")
    return _loop(exp, cond, dist, plant, make_controller(exp, conditions),
                 exp.duration if duration is None else duration, exp.seed)


def chain(*configs) -> Chain:
    return Chain([build_instrument(c) for c in configs])


def pendulum_implementation(duration: float = 2.0) -> Loop:
    """p97_rip_iafc_known in implementation conditions (encoders with a random power-on phase)."""
    return experiment_loop("p97_rip_iafc_known.toml", "implementation", "nominal", duration)


def pendulum_mixed(duration: float = 2.0) -> Loop:
    """The pendulum with a front stage, a converter and a tail stage in one chain, and a DAC."""
    loop = pendulum_implementation(duration)
    loop.sensors = [
        SensorPath("pend_angle", loop.sensors[0].output_index, chain(
            {"kind": "gaussian_noise", "sigma": 2e-4},
            {"kind": "encoder", "counts_per_rev": 4096, "initial_phase": "random"},
            {"kind": "gaussian_noise", "sigma": 1e-4})),
        SensorPath("base_angle", loop.sensors[1].output_index, chain(
            {"kind": "encoder", "counts_per_rev": 2048, "start_reading": 0.0})),
    ]
    loop.actuator = chain({"kind": "dac", "bits": 10, "lo": -6.0, "hi": 6.0},
                          {"kind": "delay", "samples": 1}, {"kind": "saturation", "lo": -5.0, "hi": 5.0})
    return loop


LOOPS = {"pendulum_implementation": pendulum_implementation, "pendulum_mixed": pendulum_mixed}


class Rows:
    """An observer that keeps (t, rows) of every tick exactly as handed over."""

    def __init__(self) -> None:
        self.ticks: list[tuple[float, tuple]] = []
        self.finished = 0

    def start(self, metadata, fields) -> None:
        self.fields = dict(fields)

    def record_rows(self, t, rows) -> None:
        self.ticks.append((t, rows))

    def record(self, t, messages) -> None:  # pragma: no cover - record_rows is used
        raise AssertionError("record_rows expected")

    def finish(self) -> None:
        self.finished += 1


def direct_rows(loop: Loop) -> list[tuple[float, tuple]]:
    """The bench's co-simulation (the two sides joined by a direct call)."""
    rows = Rows()
    run_loop(loop, [rows], {})
    return rows.ticks


def _stream(seed: int, path: str) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(zlib.crc32(path.encode()),)))


def _paths(prefix: str, chain) -> list[str]:
    counts: dict[str, int] = {}
    out = []
    for inst in chain.instruments:
        out.append(f"{prefix}/{inst.kind}#{counts.get(inst.kind, 0)}")
        counts[inst.kind] = counts.get(inst.kind, 0) + 1
    return out


def single_function_rows(loop: Loop) -> list[tuple[float, tuple]]:
    """The tick in one function, every chain applied whole (``chain(value, t)``), as it was."""
    plant, ctrl, dt = loop.plant, loop.controller, loop.period_s
    plant.reset(loop.plant_params, loop.x0)
    ctrl.reset()
    for s in loop.sensors:
        s.chain.reset([_stream(loop.seed, p) for p in _paths(f"sensor/{s.name}", s.chain)])
    loop.actuator.reset([_stream(loop.seed, p) for p in _paths("actuator", loop.actuator)])
    loop.scenario.reset()
    diag_names = tuple(ctrl.diagnostics())
    out = []
    for k in range(loop.n_ticks):
        t = k * dt
        loop.scenario.apply(k, plant)
        y = tuple(plant.outputs())
        measured = {s.name: s.chain(y[s.output_index], t) for s in loop.sensors}
        r = loop.reference(t)
        u = ctrl.update(k, t, measured, Reference(*r))
        u_applied = loop.actuator(u, t)
        diag = ctrl.diagnostics()
        y_ref = loop.to_reference_units(y[loop.reference_output_index])
        out.append((t, (y, tuple(measured.values()), (r[0], r[1], r[2], y_ref, r[0] - y_ref),
                        (u, u_applied, ctrl.mode), tuple(diag[n] for n in diag_names))))
        plant.step(u_applied, dt)
    return out


def bits(ticks) -> list:
    """Every number as its exact hex (bit for bit, -0.0 and NaN included), strings as they are."""
    def one(v):
        return float(v).hex() if isinstance(v, (float, int, np.floating)) and not isinstance(v, bool) else v
    return [(one(t), tuple(tuple(one(v) for v in row) for row in rows)) for t, rows in ticks]
