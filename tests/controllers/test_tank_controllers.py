"""Tank controllers (models.md B.3–B.5) in closed loop with the Python emulator, ideal conditions.

The loop: the controller at its 0.25 s period, the exact volume as its sensor, the plant
stepped 0.25 s holding u. The plant's RK4 substep is 0.05 s (the volume equation is smooth
between ticks because u is held; a finer substep changes the IAE by < 0.01 gal·s).
"""

import math

import numpy as np
import pytest

from afc_hil.controllers import CONTROLLERS, Reference
from afc_hil.controllers.base import ConfigError
from afc_hil.controllers.tank import TankFLParams, TankIAFCParams, TankPrior, invert_pumps
from plant_emulators.plant import make_plant

PERIOD_S = 0.25
N_TICKS = 1600  # 400 s


def reference(k: int) -> Reference:
    """models.md B.2: V_r = 3 + 3(1 − e^(−t/40)) for t ≤ 200 s, then 4 gal."""
    t = k * PERIOD_S
    if t <= 200.0:
        return Reference(3.0 + 3.0 * (1.0 - math.exp(-t / 40.0)), 3.0 / 40.0 * math.exp(-t / 40.0))
    return Reference(4.0, 0.0)


def closed_loop(controller, pump_degraded: int, n_ticks: int = N_TICKS):
    plant = make_plant("TankProcess", backend="python")
    plant.reset({"pump_degraded": pump_degraded, "substep": 0.05})
    iae, volumes, inputs = 0.0, [], []
    for k in range(n_ticks):
        volume = plant.outputs()[0]
        ref = reference(k)
        u = controller.update(k, k * PERIOD_S, {"volume": volume}, ref)
        iae += abs(ref.value - volume) * PERIOD_S
        volumes.append(volume)
        inputs.append(u)
        plant.step(u, PERIOD_S)
    return iae, np.array(volumes), np.array(inputs)


@pytest.fixture(scope="module")
def runs():
    out = {}
    for cid in ("tank_fl", "tank_iafc"):
        for degraded in (1, 0):
            out[cid, degraded] = closed_loop(CONTROLLERS.get(cid)(period=PERIOD_S), degraded)
    return out


def test_fl_tracks_with_p3_running_near_the_feasibility_iae(runs):
    iae, volumes, inputs = runs["tank_fl", 1]
    assert iae == pytest.approx(36.9, rel=0.06)  # models.md B.5: 36.9 gal·s
    assert abs(volumes[-1] - 4.0) < 0.05
    assert inputs.min() >= -8.5 and inputs.max() <= 10.0


def test_fl_is_not_robust_on_the_nominal_plant(runs):
    iae_nominal, volumes, _ = runs["tank_fl", 0]
    # It still adds d̂(V) of P3: it over-supplies and ends with e ≈ −d̂/k_p ≈ −0.5 gal, its
    # demand k_p e + d̂(V) inside the band [−0.01, 0] gal/s where both pumps are off.
    assert iae_nominal > 4.0 * runs["tank_fl", 1][0]
    assert iae_nominal == pytest.approx(234.6, rel=0.06)  # models.md B.5
    final_demand = 0.05 * (4.0 - volumes[-1]) + TankPrior().disturbance_flow(volumes[-1])
    assert -0.01 <= final_demand <= 0.0
    assert 4.0 - volumes[-1] < -0.4


def test_iafc_tracks_better_than_fl_on_the_nominal_plant(runs):
    assert runs["tank_iafc", 0][0] < 0.5 * runs["tank_fl", 0][0]
    assert runs["tank_iafc", 0][0] == pytest.approx(51.8, rel=0.08)  # models.md B.5
    assert runs["tank_iafc", 1][0] == pytest.approx(41.0, rel=0.08)  # models.md B.5


def test_iafc_parameters_move_and_the_projection_holds(runs):
    c = CONTROLLERS.get("tank_iafc")(period=PERIOD_S)
    closed_loop(c, 1, n_ticks=400)
    d = c.diagnostics()
    assert d["theta_alpha_norm"] > 0.01
    assert d["beta_hat_min"] >= 0.5 * 0.012 - 1e-15
    assert np.all(c.theta_beta >= 0.5 * 0.012 - 0.012 - 1e-15)
    c.reset()
    assert c.diagnostics()["theta_alpha_norm"] == 0.0


def test_pump_inverse_is_the_dead_zone_inverse():
    prior = TankPrior()
    assert invert_pumps(0.024, prior, 0.01) == (pytest.approx(2.0 + 0.024 / 0.012), 1)
    assert invert_pumps(1.0, prior, 0.01) == (10.0, 1)
    assert invert_pumps(-0.005, prior, 0.01) == (0.0, 0)
    assert invert_pumps(-0.02, prior, 0.01) == (-8.5, -1)


@pytest.mark.parametrize("cid", ["tank_fl", "tank_iafc"])
def test_nan_gives_the_safe_output_and_recovers(cid):
    c = CONTROLLERS.get(cid)(period=PERIOD_S)
    u_before = c.update(0, 0.0, {"volume": 3.0}, Reference(5.0, 0.0))
    assert u_before > 2.0
    assert c.update(1, PERIOD_S, {"volume": math.nan}, Reference(5.0, 0.0)) == 0.0
    assert c.invalid_measurement == 1 and c.mode == "safe"
    assert c.diagnostics()["invalid_measurement"] == 1.0
    assert c.update(2, 2 * PERIOD_S, {"volume": 3.0}, Reference(5.0, 0.0)) > 2.0
    assert c.invalid_measurement == 0 and c.mode == "run"


def test_bad_parameters_are_named():
    with pytest.raises(ConfigError, match="k1"):
        TankPrior(k1=0.0)
    with pytest.raises(ConfigError, match="k_p"):
        TankFLParams(k_p=-1.0)
    with pytest.raises(ConfigError, match="eta_alpha"):
        TankIAFCParams(eta_alpha=math.nan)
    with pytest.raises(ConfigError, match="prior.kk"):
        CONTROLLERS.get("tank_fl").from_config({"prior": {"kk": 1.0}}, PERIOD_S)
    c = CONTROLLERS.get("tank_iafc").from_config({"eta": 0.1, "prior": {"k1": 0.0114}}, PERIOD_S)
    assert c.params.prior.k1 == 0.0114 and c.params.eta == 0.1


def test_fl_output_is_the_hand_computed_inverse():
    c = CONTROLLERS.get("tank_fl")(period=PERIOD_S)
    V, ref = 4.0, Reference(4.5, 0.01)
    d = 0.006 * (5.0 + 0.4 * V - 3.0)  # d(V) of eq. (24) with the model constants
    q = 0.01 + 0.05 * 0.5 + d
    assert c.update(0, 0.0, {"volume": V}, ref) == pytest.approx(2.0 + q / 0.012, rel=1e-12)


def test_iafc_one_tick_is_the_euler_step_of_the_adaptation_law():
    c = CONTROLLERS.get("tank_iafc")(period=PERIOD_S)
    V, ref = 2.5, Reference(3.0, 0.02)  # V = 2.5 lies halfway between centres 10/6 and 20/6
    u = c.update(0, 0.0, {"volume": V}, ref)
    xi = np.zeros(7)
    xi[1] = xi[2] = 0.5
    e = 0.5
    u_ce = (0.02 + 0.05 * e - 0.0) / 0.012  # θ(0) = 0: α̂ = 0, β̂ = k1
    u_sd = (0.005 + 0.001 * abs(u_ce)) / 0.006
    assert u == pytest.approx(u_ce + u_sd, rel=1e-12)
    assert c.theta_alpha == pytest.approx(-PERIOD_S * 0.01 * xi * e, rel=1e-12)
    assert c.theta_beta == pytest.approx(-PERIOD_S * 1e-4 * xi * e * u_ce, rel=1e-12)
    d = c.diagnostics()
    assert d["u_ce"] == pytest.approx(u_ce) and d["u_sd"] == pytest.approx(u_sd)
