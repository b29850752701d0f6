"""The rig (models.md A.12) is balanced by A.12's LQR in implementation conditions: 100 Hz,
4096-count encoders, backward-difference rates, +-5 V amplifier. A closed-loop check that the
rig's physics, signs and units fit the model (3) the LQR was designed on (A.12's gain)."""

from __future__ import annotations

import math

import pytest

from plant_emulators.models.rotary_pendulum import RotaryPendulum

#: models.md A.12: LQR on the rig's linearization, Q = diag(10, 1, 0.5, 0.1), R = 1. [proposed]
K_LQR = (-16.89, -2.238, -0.707, -0.718)
COUNTS = 4096
TS = 0.01
U_MAX = 5.0


def quantized(angle: float) -> float:
    """A 4096-count incremental encoder: the angle truncated to whole counts."""
    step = 2.0 * math.pi / COUNTS
    return math.floor(angle / step) * step


def balance(plant, seconds: float):
    """u = -K x at 100 Hz from quantized angles and backward differences; returns the log."""
    angle, _, base, _ = plant.outputs()
    prev = (quantized(angle), quantized(base))
    log = []
    for _ in range(round(seconds / TS)):
        angle, _, base, _ = plant.outputs()
        meas = (quantized(angle), quantized(base))
        x = (meas[0], (meas[0] - prev[0]) / TS, meas[1], (meas[1] - prev[1]) / TS)
        prev = meas
        u = -sum(k * xi for k, xi in zip(K_LQR, x))
        u_applied = max(-U_MAX, min(U_MAX, u))
        plant.step(u_applied, TS)
        log.append((u, *plant.outputs()))
    return log


@pytest.mark.parametrize("params", [{}, {"disturbance": 1}, {"disturbance": 2}], ids=["nominal", "bolts", "water"])
def test_lqr_balances_the_rig_from_a_tenth_of_a_radian(params):
    plant = RotaryPendulum()
    plant.reset({"model": 2, "pend_angle_0": 0.1, **params})
    log = balance(plant, 5.0)
    late = log[len(log) // 2:]
    assert max(abs(row[1]) for row in log) < 0.2  # never near falling
    assert max(abs(row[1]) for row in late) < 0.05  # settled near upright
    assert max(abs(row[3]) for row in log) < 1.5  # the base stays bounded (rad)
    assert max(abs(row[0]) for row in late) < U_MAX  # not saturated once caught
