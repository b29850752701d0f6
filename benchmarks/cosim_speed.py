"""Co-simulation speed: real-time factor of p97_rip_iafc_known (implementation, 10 s, swing-up
included) with MCAP logging on and off, against fmpy's own open-loop ``simulate_fmu`` of the
same FMU at the same communication step (0.01 s) with a tabulated input. Prints JSON.

Targets (issue 13): >= 500x real time with logging on, the median of 5 runs (``median_of_5``
in the JSON; the top-level figures are the best of the same 5); closed loop <= 1.5x the cost
of fmpy's open-loop ``simulate_fmu`` (the bench issue's were 200x and 3x). The logging-on run
includes handing the session to an MCAP writer process and waiting for it to close the file
(a process's first session gets a freshly forked writer, which is slower; the later ones the
same writer again, warm: afc_hil/sessions/writer_server.py, so the best of the repeats is a
warm writer's); that process encodes on the second core, so the figures hold for an idle
machine (the JSON gives the load average).

Each ``run_experiment`` call makes its own plant (its library loaded, instantiated, then freed
and unloaded; the FMU is unpacked once per process, plant_emulators/fmu/unpacked.py: about 2 ms
since round 6, ~4 before; ``simulate_fmu`` unpacks and instantiates every call). The session's
writer makes its records in C where its helper is built (afc_hil/sessions/native_records.py).
The ``*_reused`` figures run on one plant kept open and reset by FMI's reset at the start of
every run, as a sweep worker runs (:mod:`afc_hil.sweeps.point_cache`; the same numbers bit for
bit); ``cpu_s_*`` are the process's CPU time (``time.process_time``) of the same best runs
(the writer's own process not included), less sensitive to a loaded machine. Run:
``nice .venv/bin/python benchmarks/cosim_speed.py``; with ``AFC_HIL_COMPILED=1`` the IAFC runs
on its compiled path (numba; ``controller_path`` in the JSON says which).
"""

from __future__ import annotations

import json
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu

from afc_hil.controllers.compiled import compiled_requested
from afc_hil.experiment.loading import load_experiment
from afc_hil.sessions.mcap_log import McapSessionWriter
from afc_hil.experiment.runner import make_run_plant, run_experiment

EXPERIMENT = Path(__file__).resolve().parents[1] / "experiments" / "p97_rip_iafc_known.toml"
REPEATS = 5


def _timed(fn) -> tuple[float, float, float, object]:
    """(best wall s, median wall s, best CPU s of this process, the last result) over REPEATS calls."""
    walls, cpus, out = [], [], None
    for _ in range(REPEATS):
        w, c = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return min(walls), statistics.median(walls), min(cpus), out


def main() -> None:
    load = os.getloadavg()
    exp = load_experiment(EXPERIMENT)
    duration = exp.duration
    with tempfile.TemporaryDirectory() as tmp:
        t_off, median_off, _, data = _timed(lambda: run_experiment(exp, "implementation", "nominal", backend="fmu2"))
        t_on, median_on, _, _ = _timed(lambda: run_experiment(exp, "implementation", "nominal", backend="fmu2",
                                                              observers=(McapSessionWriter(Path(tmp) / "s.mcap"),)))
        mcap_bytes = (Path(tmp) / "s.mcap").stat().st_size
        plant = make_run_plant(exp, "fmu2")
        try:
            reused_off = _timed(lambda: run_experiment(exp, "implementation", "nominal", backend="fmu2", plant=plant))
            reused_on = _timed(lambda: run_experiment(exp, "implementation", "nominal", backend="fmu2", plant=plant,
                                                      observers=(McapSessionWriter(Path(tmp) / "r.mcap"),)))
        finally:
            plant[0].close()
    fmu = data.metadata["fmu_path"]
    control = data.channel("/control")
    table = np.array(list(zip(control["t"], control["u_applied"])), dtype=[("time", np.float64), ("voltage", np.float64)])
    t_fmpy, median_fmpy, cpu_fmpy, _ = _timed(lambda: simulate_fmu(
        fmu, fmi_type="CoSimulation", stop_time=duration, step_size=0.01, output_interval=0.01, input=table,
        start_values={"model": 2}))
    print(json.dumps({
        "experiment": exp.name, "conditions": "implementation", "duration_s": duration,
        "controller_path": "compiled" if compiled_requested() else "python",
        "ticks": int(len(control["t"])), "fmu": fmu,
        "wall_s_logging_off": t_off, "wall_s_logging_on": t_on, "wall_s_fmpy_simulate_fmu": t_fmpy,
        "real_time_factor_logging_off": duration / t_off, "real_time_factor_logging_on": duration / t_on,
        "real_time_factor_fmpy_open_loop": duration / t_fmpy,
        "ratio_closed_loop_logging_on_over_simulate_fmu": t_on / t_fmpy,
        "median_of_5": {  # the figure (the keys above are the best of the same 5 runs)
            "wall_s_logging_off": median_off, "wall_s_logging_on": median_on, "wall_s_fmpy_simulate_fmu": median_fmpy,
            "real_time_factor_logging_off": duration / median_off, "real_time_factor_logging_on": duration / median_on,
            "ratio_closed_loop_logging_on_over_simulate_fmu": median_on / median_fmpy,
        },
        "wall_s_logging_off_reused": reused_off[0], "wall_s_logging_on_reused": reused_on[0],
        "cpu_s_logging_off_reused": reused_off[2], "cpu_s_logging_on_reused": reused_on[2],
        "real_time_factor_logging_on_reused": duration / reused_on[0],
        "ratio_logging_on_reused_over_simulate_fmu": reused_on[0] / t_fmpy,
        "cpu_s_fmpy_simulate_fmu": cpu_fmpy, "cpu_ratio_logging_on_reused_over_simulate_fmu": reused_on[2] / cpu_fmpy,
        "mcap_bytes": mcap_bytes, "repeats_best_of": REPEATS,
        "cpus": os.cpu_count(), "load_average_at_start": [round(x, 2) for x in load],
        "load_average_1min_at_end": os.getloadavg()[0],
        "targets": {"real_time_factor_logging_on": ">= 500 (median of 5)", "ratio": "<= 1.5"},
    }, indent=2))


if __name__ == "__main__":
    main()
