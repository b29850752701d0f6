"""``cartpole_dfls`` in closed loop with the Python CartPole emulator (models.md D.6–D.7).

The loop is written here: the controller at its period sees ``pole_angle`` (optionally through
a 4096-count encoder), its force is clipped at the actuator, and ``plant.step(u, T)`` holds it.
Reference y_d = (π/30) sin t; x(0) = (0.5, 0) from the CartPole table.
"""

import math
from dataclasses import dataclass

import numpy as np
import pytest

from afc_hil.controllers import CONTROLLERS, Reference
from afc_hil.controllers.cartpole import DflsParams
from plant_emulators.plant import make_plant

PAPER_PLANT = {"m_c": 10.0, "m": 1.0, "l": 3.0}  # [H13] Sec. 5
CLASSIC_PLANT = {"m_c": 1.0, "m": 0.1, "l": 0.5}  # Wang's benchmark (models.md D.1)
ENCODER_QUANTUM_RAD = 2.0 * math.pi / 4096  # implementation condition (design.md)


@dataclass
class Run:
    t: np.ndarray
    e1: np.ndarray
    pole_angle: np.ndarray
    u: np.ndarray
    diagnostics: list

    def window(self, start_s: float) -> np.ndarray:
        return self.t >= start_s - 1e-12

    @property
    def all_finite(self) -> bool:
        finite_diag = all(math.isfinite(v) for d in self.diagnostics for v in d.values())
        return bool(np.all(np.isfinite(self.e1)) and np.all(np.isfinite(self.u)) and finite_diag)


def reference(t: float) -> Reference:
    a = math.pi / 30
    return Reference(a * math.sin(t), a * math.cos(t), -a * math.sin(t))


def run_loop(params, plant_params, clip_N, period_s=0.001, duration_s=20.0,
             quantum_rad=None, invalid_ticks=(), stop_when_fallen=False) -> Run:
    """Controller and plant, one tick at a time; t = k·T from the tick index."""
    plant = make_plant("CartPole", backend="python")
    plant.reset(plant_params)
    names = plant.spec.output_names
    ctl = CONTROLLERS.get("cartpole_dfls")(params, period_s)
    n = round(duration_s / period_s)
    t, e1, angle, u_log = (np.full(n, np.nan) for _ in range(4))
    diags = []
    for k in range(n):
        tk = k * period_s
        y = dict(zip(names, plant.outputs()))["pole_angle"]
        measured = y if quantum_rad is None else quantum_rad * round(y / quantum_rad)
        if k in invalid_ticks:
            measured = math.nan
        ref = reference(tk)
        u = min(max(ctl.update(k, tk, {"pole_angle": measured}, ref), -clip_N), clip_N)
        t[k], e1[k], angle[k], u_log[k] = tk, y - ref.value, y, u
        diags.append(ctl.diagnostics())
        if stop_when_fallen and not (abs(y) < math.pi / 2):
            return Run(t[: k + 1], e1[: k + 1], angle[: k + 1], u_log[: k + 1], diags)
        plant.step(u, period_s)
    return Run(t, e1, angle, u_log, diags)


def test_corrected_reading_tracks_the_paper_plant(record_property):
    """D.7: bounded, max |e1| 0.016–0.03 rad after 10 s at h = 0.1 (here: < 0.05)."""
    run = run_loop(DflsParams(), PAPER_PLANT, clip_N=2000.0)
    late = run.window(10.0)
    max_e1 = float(np.abs(run.e1[late]).max())
    rms_e1 = float(np.sqrt(np.mean(run.e1[late] ** 2)))
    record_property("paper_plant_max_abs_e1_10_20s", max_e1)
    record_property("paper_plant_rms_e1_10_20s", rms_e1)
    assert run.all_finite
    assert np.abs(run.pole_angle).max() < math.pi / 2
    assert max_e1 < 0.05, f"max |e1| over 10–20 s = {max_e1:.4f} rad (rms {rms_e1:.4f})"
    assert np.abs(run.u).max() <= 2000.0


def test_printed_reading_falls(record_property):
    """D.7: the printed law (θ_g(0) nominal, since 0 divides by zero) lets the pole fall
    (at 1.15 s in D.7's simulation)."""
    run = run_loop(DflsParams(reading="printed"), PAPER_PLANT, clip_N=2000.0, stop_when_fallen=True)
    fell = not run.all_finite or not (np.abs(run.pole_angle[-1]) < math.pi / 2)
    record_property("printed_fall_time_s", float(run.t[-1]))
    assert fell, f"printed reading still up after {run.t[-1]:.2f} s"
    assert run.t[-1] < 20.0


def test_corrected_reading_tracks_the_classic_plant(record_property):
    """D.7: on (1, 0.1, 0.5) with its own clip of 33.3 N the corrected law also tracks; the
    prior θ_g(0) is that plant's nominal g(0) = 60/41."""
    params = DflsParams(theta_g0=60.0 / 41.0, u_max_N=33.3)
    run = run_loop(params, CLASSIC_PLANT, clip_N=33.3)
    late = run.window(10.0)
    max_e1 = float(np.abs(run.e1[late]).max())
    record_property("classic_plant_max_abs_e1_10_20s", max_e1)
    assert run.all_finite
    assert max_e1 < 0.05, f"max |e1| over 10–20 s = {max_e1:.4f} rad"


def test_implementation_conditions_at_100_hz(record_property):
    """D.7: at 100 Hz with a 4096-count encoder the paper plant needs ≈200 N (0.0198 rad)."""
    params = DflsParams(u_max_N=200.0)
    run = run_loop(params, PAPER_PLANT, clip_N=200.0, period_s=0.01, quantum_rad=ENCODER_QUANTUM_RAD)
    max_e1 = float(np.abs(run.e1[run.window(10.0)]).max())
    record_property("implementation_max_abs_e1_10_20s", max_e1)
    assert run.all_finite
    assert max_e1 < 0.05, f"max |e1| over 10–20 s = {max_e1:.4f} rad"


def test_recovers_from_invalid_measurements():
    """20 ms of NaN measurements at 5 s: 0 N and the flag on those ticks, tracking after."""
    bad = range(5000, 5020)
    run = run_loop(DflsParams(), PAPER_PLANT, clip_N=2000.0, duration_s=14.0, invalid_ticks=bad)
    flags = np.array([d["invalid_measurement"] for d in run.diagnostics])
    assert np.all(flags[list(bad)] == 1.0) and flags.sum() == len(bad)
    assert np.all(run.u[list(bad)] == 0.0)
    assert run.all_finite
    assert np.abs(run.e1[run.window(10.0)]).max() < 0.05


@pytest.mark.parametrize("fix", ["fix25_observer_robust_terms", "fix10_projection", "fix11_ur_negative"])
def test_each_essential_correction_alone_is_needed(fix):
    """D.7: without #25 (observer), #10 (projection) or #11 (u_r sign) the pole falls."""
    params = DflsParams(**{fix: False})
    run = run_loop(params, PAPER_PLANT, clip_N=2000.0, duration_s=6.0, stop_when_fallen=True)
    assert not run.all_finite or not (abs(run.pole_angle[-1]) < math.pi / 2), f"{fix} off: still up"
