"""Co-simulation speed: real-time factor of p97_rip_iafc_known (implementation, 10 s, swing-up
included) with MCAP logging on and off, against fmpy's own open-loop ``simulate_fmu`` of the
same FMU at the same communication step (0.01 s) with a tabulated input. Prints JSON.

Targets (the bench issue): >= 200x real time with logging on; closed loop <= 3x the cost of
fmpy's open-loop stepping. The logging-on run includes forking the MCAP writer process and
waiting for it to close the file; that process encodes on the second core, so the figures hold
for an idle machine (the JSON gives the load average). Run:
``nice .venv/bin/python benchmarks/cosim_speed.py``.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu

from afc_hil.experiment.loading import load_experiment
from afc_hil.sessions.mcap_log import McapSessionWriter
from afc_hil.experiment.runner import run_experiment

EXPERIMENT = Path(__file__).resolve().parents[1] / "experiments" / "p97_rip_iafc_known.toml"
REPEATS = 5


def _best(fn) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(REPEATS):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def main() -> None:
    exp = load_experiment(EXPERIMENT)
    duration = exp.duration
    with tempfile.TemporaryDirectory() as tmp:
        t_off, data = _best(lambda: run_experiment(exp, "implementation", "nominal", backend="fmu2"))
        t_on, _ = _best(lambda: run_experiment(exp, "implementation", "nominal", backend="fmu2",
                                                observers=(McapSessionWriter(Path(tmp) / "s.mcap"),)))
        mcap_bytes = (Path(tmp) / "s.mcap").stat().st_size
    fmu = data.metadata["fmu_path"]
    control = data.channel("/control")
    table = np.array(list(zip(control["t"], control["u_applied"])), dtype=[("time", np.float64), ("voltage", np.float64)])
    t_fmpy, _ = _best(lambda: simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=duration, step_size=0.01,
                                           output_interval=0.01, input=table, start_values={"model": 2}))
    print(json.dumps({
        "experiment": exp.name, "conditions": "implementation", "duration_s": duration,
        "ticks": int(len(control["t"])), "fmu": fmu,
        "wall_s_logging_off": t_off, "wall_s_logging_on": t_on, "wall_s_fmpy_simulate_fmu": t_fmpy,
        "real_time_factor_logging_off": duration / t_off, "real_time_factor_logging_on": duration / t_on,
        "real_time_factor_fmpy_open_loop": duration / t_fmpy,
        "ratio_closed_loop_logging_on_over_simulate_fmu": t_on / t_fmpy,
        "mcap_bytes": mcap_bytes, "repeats_best_of": REPEATS,
        "cpus": os.cpu_count(), "load_average_1min_at_end": os.getloadavg()[0],
        "targets": {"real_time_factor_logging_on": ">= 200", "ratio": "<= 3"},
    }, indent=2))


if __name__ == "__main__":
    main()
