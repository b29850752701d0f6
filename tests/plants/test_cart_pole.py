"""The cart-pole of [H13] eq. (45) (models.md D.1): FMU vs emulator, and its physics checked
against the Lagrangian of a cart carrying a uniform pole, and against scipy's matrix exponential."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from plant_emulators.fmu.backend import FmuPlant
from plant_emulators.fmu.testing import assert_close, chirp, run_inputs
from plant_emulators.plant import PlantError, make_plant

HAMDY = {"m_c": 10.0, "m": 1.0, "l": 3.0, "g": 9.8}  # [seed] H13, the table's defaults
CLASSIC = {"m_c": 1.0, "m": 0.1, "l": 0.5, "g": 9.8}  # Wang's benchmark (models.md D.1)
SETS = {"hamdy": (HAMDY, 100.0), "classic": (CLASSIC, 5.0)}  # with a chirp amplitude (N) each


def energy_J(outputs: np.ndarray, p: dict) -> np.ndarray:
    """Total energy of a cart (mass m_c) with a uniform pole (mass m, half-length l, centre of
    mass at x − l sin θ, height l cos θ; inertia m l²/3 about it), from the coordinates."""
    theta, theta_dot, x_dot = outputs[:, 0], outputs[:, 1], outputs[:, 3]
    com_vx = x_dot - p["l"] * np.cos(theta) * theta_dot
    com_vy = -p["l"] * np.sin(theta) * theta_dot
    kinetic = 0.5 * p["m_c"] * x_dot**2 + 0.5 * p["m"] * (com_vx**2 + com_vy**2) \
        + 0.5 * (p["m"] * p["l"] ** 2 / 3.0) * theta_dot**2
    return kinetic + p["m"] * p["g"] * p["l"] * np.cos(theta)


@pytest.mark.parametrize("version", (2, 3))
@pytest.mark.parametrize("which", sorted(SETS))
def test_fmu_matches_emulator_under_a_chirp(fmu_file, version, which):
    params, amplitude = SETS[which]
    forces = chirp(10.0, 0.01, amplitude)
    fmu = FmuPlant("CartPole", version, fmu_file("CartPole", version))
    got = run_inputs(fmu, forces, 0.01, params)
    fmu.close()
    expected = run_inputs(make_plant("CartPole", backend="python"), forces, 0.01, params)
    assert_close(got, expected, atol=1e-9, rtol=1e-9, what=f"FMI {version} vs Python, {which}")
    assert np.ptp(expected[:, 2]) > 0.1  # the cart really moved


@pytest.mark.parametrize("backend", ("python", "fmu2"))
@pytest.mark.parametrize("which", sorted(SETS))
def test_energy_is_conserved_without_force(fmu_dir, backend, which):
    params = SETS[which][0]
    out = run_inputs(make_plant("CartPole", backend=backend), np.zeros(1000), 0.01, params, {"pole_angle": 0.5})
    energy = energy_J(out, params)
    assert np.max(np.abs(energy - energy[0])) <= 1e-6 * abs(energy[0])
    assert np.max(np.abs(out[:, 0])) > 1.0  # the pole fell over, so the test exercised the dynamics


@pytest.mark.parametrize("which", sorted(SETS))
def test_energy_change_equals_the_forces_work(which):
    """dE/dt = u ẋ; with u held over each step the work is exactly Σ u_k (x_{k+1} − x_k)."""
    params, amplitude = SETS[which]
    forces = chirp(10.0, 0.001, amplitude)
    out = run_inputs(make_plant("CartPole", backend="python"), forces, 0.001, params)
    work = np.cumsum(forces * np.diff(out[:, 2]))
    change = energy_J(out, params)[1:] - energy_J(out, params)[0]
    scale = abs(energy_J(out, params)[0]) + np.sum(np.abs(forces * np.diff(out[:, 2])))
    assert np.max(np.abs(change - work)) <= 1e-6 * scale
    assert np.max(np.abs(work)) > 1e-3 * scale  # the force did real work


def linearization(p: dict) -> tuple[np.ndarray, np.ndarray]:
    """ẋ = A x + B u at upright rest, from (45) and the cart's equation by hand:
    θ̈ = g θ / D + u / ((m_c+m) D), ẍ = (u + m l θ̈)/(m_c+m), D = l (4/3 − m/(m_c+m))."""
    total = p["m_c"] + p["m"]
    d = p["l"] * (4.0 / 3.0 - p["m"] / total)
    a = np.zeros((4, 4))
    a[0, 1] = a[2, 3] = 1.0
    a[1, 0] = p["g"] / d
    a[3, 0] = p["m"] * p["l"] * p["g"] / (total * d)
    b = np.array([0.0, 1.0 / (total * d), 0.0, 1.0 / total + p["m"] * p["l"] / (total**2 * d)])
    return a, b


@pytest.mark.parametrize("which", sorted(SETS))
def test_models_md_gains_of_the_linearization(which):
    """models.md D.1: gravity gain 2.63 / 15.8 s⁻², input gain 0.0244 / 1.46 rad/(s² N)."""
    a, b = linearization(SETS[which][0])
    gravity, gain = {"hamdy": (2.63, 0.0244), "classic": (15.8, 1.46)}[which]
    assert a[1, 0] == pytest.approx(gravity, rel=5e-3)
    assert b[1] == pytest.approx(gain, rel=5e-3)


@pytest.mark.parametrize("backend", ("python", "fmu2", "fmu3"))
@pytest.mark.parametrize("which", sorted(SETS))
def test_finite_difference_linearization_matches_the_analytic_one(fmu_dir, backend, which):
    """Central differences of the 10 ms flow map at upright vs expm of the analytic (A, B)."""
    params, h, step = SETS[which][0], 0.01, 1e-6
    plant = make_plant("CartPole", backend=backend)
    names = ("pole_angle", "pole_rate", "cart_position", "cart_velocity")

    def flow(x0: np.ndarray, u: float) -> np.ndarray:
        plant.reset(params, dict(zip(names, x0)))
        plant.step(u, h)
        return np.asarray(plant.outputs())

    phi = np.column_stack([(flow(step * e, 0.0) - flow(-step * e, 0.0)) / (2 * step) for e in np.eye(4)])
    gamma = (flow(np.zeros(4), step) - flow(np.zeros(4), -step)) / (2 * step)
    plant.close()
    a, b = linearization(params)
    block = np.zeros((5, 5))
    block[:4, :4], block[:4, 4] = a * h, b * h
    exact = expm(block)  # [[Φ, Γ], [0, 1]] for a zero-order-held input
    assert_close(phi, exact[:4, :4], atol=1e-7, rtol=1e-6, what="state transition")
    assert_close(gamma, exact[:4, 4], atol=1e-10, rtol=1e-6, what="input")


@pytest.mark.parametrize("backend", ("python", "fmu2"))
@pytest.mark.parametrize("bad", [{"m_c": 0.0}, {"m": -0.1}, {"l": 0.0}, {"g": -9.8}])
def test_unphysical_parameters_are_refused(fmu_dir, backend, bad):
    (name, value), = bad.items()
    with pytest.raises(PlantError, match=rf"\b{name} = "):
        make_plant("CartPole", backend=backend).reset(bad)


def test_push_towards_plus_x_moves_the_cart_to_plus_x_and_tips_the_pole_positive():
    """The sign convention (docs/plants/cart_pole.md): u > 0 accelerates the cart towards +x and,
    as eq. (45) says (g(x) > 0), gives the upright pole a positive angular acceleration."""
    plant = make_plant("CartPole", backend="python")
    plant.reset(CLASSIC, {"pole_angle": 0.0})
    plant.step(1.0, 0.01)
    angle, rate, position, velocity = plant.outputs()
    assert velocity > 0 and position > 0 and rate > 0 and angle > 0
    assert math.isclose(rate, linearization(CLASSIC)[1][1] * 0.01, rel_tol=1e-3)
