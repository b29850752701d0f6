"""The Furuta rig of models.md A.12 in the Python emulator: energy conservation against the
Lagrangian written from the geometry, the linearization against A.12's model (3) constants,
and the disturbances (water's slosh mode and end stop, bolts' seeded motion and impacts)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from plant_emulators.plant import make_plant
from plant_emulators.models.rotary_pendulum import RigCoefficients, tip_velocity_jump

from test_rotary_pendulum_reference import A12_MODEL3, energy, momenta

FRICTIONLESS = {"model": 2, "C": 0.0, "b0": 0.0, "K_b": 0.0}


def rig(**params):
    plant = make_plant("RotaryPendulum", backend="python")
    plant.reset(params)
    return plant


def run(plant, seconds, u=0.0, dt=0.01):
    for _ in range(round(seconds / dt)):
        plant.step(u, dt)


@pytest.mark.parametrize(
    "params",
    [
        {},
        {"disturbance": 2, "slosh_damping": 0.0, "tip_offset_0": 0.01},
    ],
    ids=["rigid", "water"],
)
def test_frictionless_rig_conserves_energy(params):
    """Released 0.5 rad off hanging, u = 0, no friction, no back-EMF: T + V stays (10 s)."""
    plant = rig(**FRICTIONLESS, **params, pend_angle_0=math.pi - 0.5)
    e0 = energy(plant.p, plant.x)
    q_max, swing = 0.0, 0.0
    for _ in range(1000):
        plant.step(0.0, 0.01)
        q_max = max(q_max, abs(plant.x[4]))
        swing = max(swing, abs(plant.x[3]))
    assert q_max < plant.p["slosh_stop"]  # the stop never acted
    assert swing > 0.5  # the arm really moved: the coupling is exercised
    # energies measured from the hanging rest state, whose V is the reference
    e_rest = energy(plant.p, [math.pi, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert energy(plant.p, plant.x) - e_rest == pytest.approx(e0 - e_rest, rel=1e-6)


def test_friction_dissipates_energy():
    plant = rig(model=2, pend_angle_0=math.pi - 0.5)
    e_rest = energy(plant.p, [math.pi, 0.0, 0.0, 0.0, 0.0, 0.0])
    e0 = energy(plant.p, plant.x) - e_rest
    run(plant, 3.0)
    assert 0.0 < energy(plant.p, plant.x) - e_rest < 0.5 * e0


def _jacobian_at_upright(plant):
    """Columns d(alpha'', theta'')/d(alpha, alpha', theta', u) by central differences."""
    eps = 1e-6

    def accel(x, u):
        plant.u = u
        dx = plant.derivatives(0.0, x)
        return np.array([dx[1], dx[3]])

    x0 = [0.0] * 6
    cols = {}
    for name, i in (("alpha", 0), ("alpha_rate", 1), ("theta_rate", 3)):
        hi, lo = list(x0), list(x0)
        hi[i], lo[i] = eps, -eps
        cols[name] = (accel(hi, 0.0) - accel(lo, 0.0)) / (2 * eps)
    cols["u"] = (accel(x0, eps) - accel(x0, -eps)) / (2 * eps)
    return cols


def test_rig_linearization_gives_the_model3_constants():
    """A.12: a1 = -d alpha''/d alpha', a2 = d alpha''/d alpha, a3 = d alpha''/d theta',
    a4 = -d alpha''/du, b1 = -d theta''/d theta', b2 = d theta''/du, to 1 %."""
    j = _jacobian_at_upright(rig(model=2))
    measured = {
        "a1": -j["alpha_rate"][0],
        "a2": j["alpha"][0],
        "a3": j["theta_rate"][0],
        "a4": -j["u"][0],
        "b1": -j["theta_rate"][1],
        "b2": j["u"][1],
    }
    for name, published in A12_MODEL3.items():
        assert measured[name] == pytest.approx(published, rel=0.01), name
    # the reaction of the pendulum on the arm that model (3) omits (A.12: -18.8 x1 in x4')
    assert j["alpha"][1] == pytest.approx(-18.8, rel=0.01)


def test_tip_load_lowers_the_input_gain():
    """A.12: a tip mass of 0.1 kg lowers a4 from 41 to about 30 (rigid part and moving part
    both at L); model (3)'s omitted reaction grows to -41.3 x1."""
    j = _jacobian_at_upright(rig(model=2, disturbance=1, bolt_wobble_rms=0.0, bolt_impact_rate=0.0))
    assert -j["u"][0] == pytest.approx(30.0, rel=0.05)
    assert j["alpha"][1] == pytest.approx(-41.3, rel=0.01)


def test_water_slosh_frequency_and_damping_from_a_free_oscillation():
    """A light water load (negligible reaction on the pendulum), displaced 1 cm, hanging:
    q oscillates at slosh_freq sqrt(1 - zeta^2) and decays with ratio zeta."""
    f, zeta = 3.0, 0.05
    plant = rig(model=2, disturbance=2, tip_mass=1e-4, tip_moving_fraction=1.0, slosh_freq=f,
                slosh_damping=zeta, tip_offset_0=0.01)
    dt = 0.001
    q = []
    for _ in range(3000):
        plant.step(0.0, dt)
        q.append(plant.x[4])
    q = np.array(q)
    t = dt * np.arange(1, len(q) + 1)
    up = np.nonzero((q[:-1] < 0) & (q[1:] >= 0))[0]
    crossings = t[up] - q[up] * dt / (q[up + 1] - q[up])  # linear interpolation
    period = np.mean(np.diff(crossings))
    assert 1.0 / period == pytest.approx(f * math.sqrt(1 - zeta**2), rel=2e-3)
    peaks = np.array([q[a:b].max() for a, b in zip(up[:-1], up[1:])])
    delta = np.mean(np.log(peaks[:-1] / peaks[1:]))
    assert delta / math.sqrt(4 * math.pi**2 + delta**2) == pytest.approx(zeta, rel=0.05)


def test_water_end_stop_is_inelastic():
    """Swung hard, the water hits its stop: |q| never passes it and energy is lost there."""
    plant = rig(**FRICTIONLESS, disturbance=2, slosh_damping=0.0, slosh_stop=0.005, pend_angle_0=math.pi - 1.5)
    e_rest = energy(plant.p, [math.pi, 0.0, 0.0, 0.0, 0.0, 0.0])
    e0 = energy(plant.p, plant.x) - e_rest
    for _ in range(300):
        plant.step(0.0, 0.01)
        assert abs(plant.x[4]) <= plant.p["slosh_stop"]
    assert plant.stop_hits >= 3
    # without friction only the hits lose energy (RK4's own drift is ~1e-10 here)
    assert energy(plant.p, plant.x) - e_rest < (1.0 - 1e-4) * e0


@pytest.mark.parametrize("dq_rate", [0.05, -0.2])
def test_an_impulse_on_the_tip_mass_conserves_the_joint_momenta(dq_rate):
    """An impact acts between the tip mass and its container: p_theta and p_alpha stay."""
    plant = rig(model=2, disturbance=1, pend_angle_0=2.0, pend_rate_0=1.5, base_rate_0=-3.0, tip_offset_0=0.004)
    plant.x[5] = 0.1
    before = momenta(plant.p, plant.x)
    tip_velocity_jump(RigCoefficients.from_parameters(plant.p), plant.x, dq_rate)
    after = momenta(plant.p, plant.x)
    assert plant.x[5] == pytest.approx(0.1 + dq_rate, rel=1e-12)
    assert after[0] == pytest.approx(before[0], rel=1e-8, abs=1e-12)
    assert after[1] == pytest.approx(before[1], rel=1e-8, abs=1e-12)
    assert after[2] != pytest.approx(before[2], rel=1e-3)


def _bolt_run(seed, seconds=2.0):
    plant = rig(model=2, disturbance=1, seed=seed, pend_angle_0=math.pi)
    q = []
    for _ in range(round(seconds / 0.01)):
        plant.step(0.0, 0.01)
        q.append(plant.x[4])
    return plant, np.array(q)


def test_bolts_are_reproducible_for_one_seed_and_differ_for_another():
    a, qa = _bolt_run(7)
    b, qb = _bolt_run(7)
    c, qc = _bolt_run(8)
    assert np.array_equal(qa, qb) and a.outputs() == b.outputs()
    assert not np.allclose(qa, qc, atol=1e-4)
    # the bolts shake the hanging pendulum through the mass matrix
    assert abs(a.outputs()[0] - math.pi) > 1e-4


def test_bolt_wobble_rms_and_impact_rate():
    """No impacts: rms(q) = bolt_wobble_rms; impacts only: a Poisson count at the set rate."""
    plant = rig(model=2, disturbance=1, bolt_impact_rate=0.0, seed=3)
    q = []
    for _ in range(3000):
        plant.step(0.0, 0.01)
        q.append(plant.x[4])
    assert np.sqrt(np.mean(np.square(q))) == pytest.approx(plant.p["bolt_wobble_rms"], rel=0.1)
    assert plant.impacts == 0
    plant = rig(model=2, disturbance=1, bolt_wobble_rms=0.0, bolt_impact_rate=3.0, seed=3)
    run(plant, 30.0)
    assert abs(plant.impacts - 90) < 4 * math.sqrt(90)


def test_changing_the_seed_mid_run_reseeds():
    a = rig(model=2, disturbance=1, seed=5)
    b = rig(model=2, disturbance=1, seed=1)
    run(b, 0.5)
    b.set_parameters({"seed": 5})
    b.reset({"model": 2, "disturbance": 1, "seed": 5})  # reference: a fresh run
    run(a, 0.5)
    run(b, 0.5)
    assert a.outputs() == b.outputs()
