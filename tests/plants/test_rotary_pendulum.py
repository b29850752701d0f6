"""The rotary pendulum's Python emulator: model (3) (models.md A.2) against independent
references (scipy's ODE solver, the analytic zero dynamics, the published constants of A.12),
and its refusal of bad parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from plant_emulators.plant import PlantError, make_plant
from plant_emulators.models.rotary_pendulum import Model3Coefficients
from test_rotary_pendulum_reference import A12_MODEL3



def pendulum(**params):
    plant = make_plant("RotaryPendulum", backend="python")
    plant.reset(params)
    return plant


def test_default_model3_constants_are_the_rigs_linearization():
    plant = pendulum(model=1)
    k = Model3Coefficients.from_parameters(plant.p)
    for name, published in A12_MODEL3.items():
        # the published figures are rounded to 3 digits: half a unit in the last place is < 0.6 %
        assert getattr(k, name) == pytest.approx(published, rel=6e-3), name


def test_model3_matches_scipy_under_a_chirp():
    """RK4 at 1 ms against scipy's DOP853 at tight tolerance, from hanging, |u| <= 0.5 V."""
    plant = pendulum(model=1)
    k = Model3Coefficients.from_parameters(plant.p)
    dt, n = 0.01, 400

    def chirp(t):
        return 0.5 * math.sin(2.0 * math.pi * (0.2 + 0.4 * t) * t)

    def f(t, x):  # eq. (3), written here independently of the emulator
        # u is held over each 10 ms step, as the bench does
        u = chirp(math.floor(t / dt + 1e-9) * dt)
        s = 1.0 if math.cos(x[0]) >= 0 else -1.0
        return [x[1], -k.a1 * x[1] + k.a2 * math.sin(x[0]) + s * (k.a3 * x[3] - k.a4 * u), x[3], -k.b1 * x[3] + k.b2 * u]

    x = [math.pi, 0.0, 0.0, 0.0]
    for i in range(n):
        plant.step(chirp(i * dt), dt)
        sol = solve_ivp(f, (i * dt, (i + 1) * dt), x, method="DOP853", rtol=1e-11, atol=1e-12)
        x = list(sol.y[:, -1])
    assert abs(x[0] - math.pi) > 0.05  # it really swung
    assert np.allclose(plant.outputs(), x, rtol=1e-7, atol=1e-7)


def test_model3_zero_dynamics_are_marginal():
    """Upright at rest, base turning at w0, u = w0/K_m: x1, x2, x4 stay, x3 = w0 t (A.2)."""
    w0 = 2.0
    plant = pendulum(model=1, pend_angle_0=0.0, base_rate_0=w0)
    u = w0 / plant.p["K_m"]
    for i in range(200):
        plant.step(u, 0.01)
    angle, rate, base_angle, base_rate = plant.outputs()
    # upright is unstable (a2 = 62 s^-2), so rounding grows as exp(7.9 t): 2 s keeps it < 1e-8
    assert abs(angle) < 1e-8 and abs(rate) < 1e-7
    assert base_rate == pytest.approx(w0, rel=1e-12)
    assert base_angle == pytest.approx(w0 * 2.0, rel=1e-10)


def test_model3_sign_rule_switches_the_coupling():
    """s(x1) = +1 upright, -1 hanging: the same voltage accelerates the pendulum oppositely."""
    accels = []
    for angle in (0.2, math.pi - 0.2):
        plant = pendulum(model=1, pend_angle_0=angle)
        k = Model3Coefficients.from_parameters(plant.p)
        plant.u = 1.0
        dx = plant.derivatives(0.0, plant.x)
        accels.append(dx[1] - k.a2 * math.sin(angle))
    k = Model3Coefficients.from_parameters(pendulum(model=1).p)
    assert accels[0] == pytest.approx(-k.a4, rel=1e-12)
    assert accels[1] == pytest.approx(+k.a4, rel=1e-12)


@pytest.mark.parametrize(
    "params, words",
    [
        ({"m_p": -0.1}, "m_p"),
        ({"l_p": -0.15}, "l_p"),
        ({"J": 0.0, "model": 1}, "J"),
        ({"tau": 0.0, "model": 1}, "tau"),
        ({"r": 0.0}, "r"),
        ({"Jp0": 1e-3}, "parallel-axis"),
        ({"g": float("nan")}, "g"),
        ({"m_p": float("inf")}, "m_p"),
        ({"model": 3}, "model"),
        ({"model": 1, "disturbance": 1}, "rig only"),
        ({"model": 1, "disturbance": 2}, "rig only"),
        ({"tip_moving_fraction": 1.5}, "tip_moving_fraction"),
    ],
)
def test_bad_parameters_raise_plant_error(params, words):
    plant = make_plant("RotaryPendulum", backend="python")
    with pytest.raises(PlantError, match=words):
        plant.reset(params)


def test_disturbance_cannot_be_switched_on_for_model3_during_a_run():
    plant = pendulum(model=1)
    with pytest.raises(PlantError, match="rig only"):
        plant.set_parameters({"disturbance": 2})
    assert plant.p["disturbance"] == 0


def test_non_finite_voltage_is_refused():
    plant = pendulum()
    with pytest.raises(PlantError, match="voltage"):
        plant.step(float("nan"), 0.01)
