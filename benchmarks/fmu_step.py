"""Microseconds per 10 ms plant step (ten 1 ms RK4 substeps), printed as JSON.

For every FMU in fmus/*/ and FMI version: the bare doStep through the back end's own C
prototype (ctypes buffers allocated once), and the back end's whole ``step`` (``step_us``: the
fused step, setReal + doStep + getReal in one native call, or setReal + doStep where the fused
step is not available; ``fused`` says which); for every Python emulator: ``step``, and the
pendulum rig with the bolts (two PRNG draws per substep). Targets (docs/fmus.md): FMI 2
doStep <= 3 us, Python <= 100 us.

    .venv/bin/python benchmarks/fmu_step.py [--steps N]
"""

from __future__ import annotations

import argparse
import ctypes
import json
import time

from plant_emulators.fmu.backend import FmuPlant
from plant_emulators.fmu.build import FmuBuildError, build_fmu, plant_names
from plant_emulators.fmu.locate import default_fmu_dir
from plant_emulators.plant import make_plant

DT = 0.01
SUBSTEP = 0.001


def per_call_us(call, n: int) -> float:
    """Best of three runs of ``n`` calls, in microseconds per call."""
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        for _ in range(n):
            call()
        best = min(best, (time.perf_counter() - start) / n)
    return best * 1e6


def bench_fmu(name: str, version: int, n: int) -> dict:
    path = build_fmu(name, default_fmu_dir(), version).path
    plant = FmuPlant(name, version, path)
    plant.reset({"substep": SUBSTEP})
    u = plant.spec.variable(plant.spec.input_names[0]).start
    do_step, c, tail = plant._step_do, plant._c_ptr, plant._step_tail  # the back end's own per-step call
    clock = [0.0]
    dt = ctypes.c_double(DT)

    def bare() -> None:
        do_step(c, ctypes.c_double(clock[0]), dt, *tail)
        clock[0] += DT

    bare_us = per_call_us(bare, n)
    plant.reset({"substep": SUBSTEP})
    step_us = per_call_us(lambda: plant.step(u, DT), n)
    plant.close()
    return {"doStep_us": round(bare_us, 3), "step_us": round(step_us, 3), "fused": plant.fused}


def bench_python(name: str, n: int, params: dict | None = None) -> float:
    plant = make_plant(name, backend="python")
    plant.reset({"substep": SUBSTEP, **(params or {})})
    u = plant.spec.variable(plant.spec.input_names[0]).start
    return round(per_call_us(lambda: plant.step(u, DT), n), 3)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="steps per timing run (FMU; Python gets 1/10)")
    args = parser.parse_args()
    result: dict = {"step_s": DT, "substep_s": SUBSTEP, "fmu": {}, "python_step_us": {}}
    for name in plant_names():
        for version in (2, 3):
            try:
                result["fmu"].setdefault(name, {})[f"fmi{version}"] = bench_fmu(name, version, args.steps)
            except FmuBuildError as exc:
                result["fmu"].setdefault(name, {})[f"fmi{version}"] = {"error": str(exc).splitlines()[0]}
        try:
            result["python_step_us"][name] = bench_python(name, max(1, args.steps // 10))
        except KeyError as exc:  # no Python model registered under this name
            result["python_step_us"][name] = {"error": str(exc)}
    # the rig with the bolts: two PRNG draws per substep (models.md A.12)
    result["python_step_us"]["RotaryPendulum_rig_bolts"] = bench_python(
        "RotaryPendulum", max(1, args.steps // 10), {"model": 2, "disturbance": 1, "seed": 7})
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
