"""``cartpole_dfls`` tick by tick, without a plant: the first tick by hand, readings,
parameter errors, invalid measurements."""

import dataclasses
import math

import numpy as np
import pytest

from afc_hil.controllers import CONTROLLERS, Reference
from afc_hil.controllers.base import ConfigError
from afc_hil.controllers.cartpole import CORRECTED, PRINTED, DflsParams, h13_input_gain
from afc_hil.controllers.cartpole.dfls import DIAGNOSTIC_KEYS

T = 0.001
REF0 = Reference(0.0, math.pi / 30, 0.0)  # y_d = (π/30) sin t at t = 0


def make(**params):
    return CONTROLLERS.get("cartpole_dfls")(DflsParams(**params), T)


def test_registered_for_the_cart_pole():
    cls = CONTROLLERS.get("cartpole_dfls")
    assert cls.plant == "CartPole" and cls.safe_output == 0.0


def test_nominal_input_gain_of_45():
    # g(0) = (1/(m_c+m)) / (l (4/3 − m/(m_c+m))): 1/41 for (10, 1, 3), 60/41 for (1, 0.1, 0.5)
    assert h13_input_gain(10.0, 1.0, 3.0) == pytest.approx(1.0 / 41.0, rel=1e-14)
    assert h13_input_gain(1.0, 0.1, 0.5) == pytest.approx(60.0 / 41.0, rel=1e-14)
    assert DflsParams().theta_g0 == pytest.approx(h13_input_gain(10.0, 1.0, 3.0))
    with pytest.raises(ValueError, match="m_c"):
        h13_input_gain(-1.0, 1.0, 3.0)


def test_first_tick_by_hand():
    """At t = 0: ê = 0, so u_r = u_s = K_cᵀê = 0 and x̂ = Y_d = (0, π/30); φ sums to 1, so
    ĝ = θ_g0 and u = (ÿ_d + α x̂2)/θ_g0 (19). Euler: ê(T) = T K0 e1, Y(T) = T h (e1) φ(x̂, u)
    with ŷ − y = −e1, θ_g unchanged (BᵀPê = 0)."""
    ctl = make()
    y = 0.5
    u = ctl.update(0, 0.0, {"pole_angle": y}, REF0)
    expected_u = (0.0 + 9.0 * math.pi / 30) / (1.0 / 41.0)
    assert u == pytest.approx(expected_u, rel=1e-12)
    np.testing.assert_allclose(ctl.e_hat, [T * 40.0 * y, T * 200.0 * y], rtol=1e-12)
    phi_xu = ctl.design.basis.phi_u(np.array([0.0, math.pi / 30]), expected_u)
    np.testing.assert_allclose(ctl.Y, T * 0.1 * y * phi_xu, rtol=1e-12)
    np.testing.assert_allclose(ctl.theta_g, np.full(5, 1.0 / 41.0), rtol=0, atol=0)
    d = ctl.diagnostics()
    assert d["e1"] == y and d["g_hat"] == pytest.approx(1.0 / 41.0) and d["u_r"] == 0.0


def test_output_saturates_at_u_max():
    ctl = make(u_max_N=20.0)
    assert ctl.update(0, 0.0, {"pole_angle": 0.5}, REF0) == 20.0
    assert ctl.diagnostics()["u_unsaturated"] > 20.0


def test_readings_resolve():
    assert make().design.corrections == dataclasses.replace(CORRECTED)
    printed = make(reading="printed")
    assert printed.design.corrections == PRINTED
    assert printed.design.h == 100.0
    one = make(reading="printed", fix11_ur_negative=True).design.corrections
    assert one == dataclasses.replace(PRINTED, fix11_ur_negative=True)
    assert make(fix16_h=100.0).design.h == 100.0


def test_printed_ur_sign_flips_ur():
    kw = dict(e_hat0=(0.01, 0.02))
    corrected, flipped = make(**kw), make(fix11_ur_negative=False, **kw)
    corrected.update(0, 0.0, {"pole_angle": 0.0}, REF0)
    flipped.update(0, 0.0, {"pole_angle": 0.0}, REF0)
    bpe = float((corrected.design.p @ np.array([0.01, 0.02]))[1])
    assert corrected.diagnostics()["u_r"] == pytest.approx(-bpe / 0.01)
    assert flipped.diagnostics()["u_r"] == pytest.approx(+bpe / 0.01)


def test_from_config_and_bad_parameters():
    cls = CONTROLLERS.get("cartpole_dfls")
    ctl = cls.from_config({"reading": "printed", "fix25_observer_robust_terms": True}, T)
    assert ctl.design.corrections.fix25_observer_robust_terms and not ctl.design.corrections.fix11_ur_negative
    with pytest.raises(ConfigError, match="fix99"):
        cls.from_config({"fix99": True}, T)
    with pytest.raises(ValueError, match="reading"):
        DflsParams(reading="paper")
    with pytest.raises(ValueError, match="theta_g0"):
        DflsParams(theta_g0=0.0)
    with pytest.raises(ValueError, match="fix8_kc_in_control"):
        DflsParams(fix8_kc_in_control="yes")
    with pytest.raises(ValueError, match="fix16_h"):
        DflsParams(fix16_h=math.nan)
    with pytest.raises(ValueError, match="k_c"):
        DflsParams(k_c=(10.0,))
    with pytest.raises(ValueError, match="g_min_fraction"):
        DflsParams(g_min_fraction=1.5)


def test_invalid_measurement_gives_zero_force_and_keeps_state():
    ctl = make()
    for k in range(5):
        ctl.update(k, k * T, {"pole_angle": 0.4}, REF0)
    state = (ctl.e_hat.copy(), ctl.Y.copy(), ctl.theta_g.copy())
    assert ctl.update(5, 5 * T, {"pole_angle": math.nan}, REF0) == 0.0
    d = ctl.diagnostics()
    assert d["invalid_measurement"] == 1.0 and ctl.mode == "safe"
    assert set(d) == set(DIAGNOSTIC_KEYS)
    for before, after in zip(state, (ctl.e_hat, ctl.Y, ctl.theta_g)):
        np.testing.assert_array_equal(before, after)
    assert ctl.update(6, 6 * T, {"pole_angle": 0.4}, Reference(math.inf, 0.0, 0.0)) == 0.0
    assert ctl.diagnostics()["invalid_measurement"] == 1.0
    u = ctl.update(7, 7 * T, {"pole_angle": 0.4}, REF0)
    d = ctl.diagnostics()
    assert math.isfinite(u) and d["invalid_measurement"] == 0.0 and ctl.mode == "run"
    assert all(math.isfinite(v) for v in d.values())


def test_reset_restores_initial_state():
    ctl = make()
    for k in range(10):
        ctl.update(k, k * T, {"pole_angle": 0.3}, REF0)
    ctl.reset()
    np.testing.assert_array_equal(ctl.e_hat, [0.0, 0.0])
    np.testing.assert_array_equal(ctl.Y, np.zeros(5))
    np.testing.assert_array_equal(ctl.theta_g, np.full(5, 1.0 / 41.0))


def test_zero_adaptation_gains_freeze_the_parameters():
    ctl = make(eta1=0.0, eta2=0.0)
    for k in range(20):
        ctl.update(k, k * T, {"pole_angle": 0.3}, REF0)
    np.testing.assert_array_equal(ctl.Y, np.zeros(5))
    np.testing.assert_array_equal(ctl.theta_g, np.full(5, 1.0 / 41.0))
    assert np.abs(ctl.e_hat).max() > 0  # the observer still runs
    with pytest.raises(ValueError, match="eta1"):
        DflsParams(eta1=-1.0)


def test_unbounded_command_needs_an_explicit_u_set_range():
    with pytest.raises(ValueError, match="fix2_u_set_range_N"):
        make(u_max_N=math.inf)
    ctl = make(u_max_N=math.inf, fix2_u_set_range_N=2000.0)
    u = ctl.update(0, 0.0, {"pole_angle": 0.5}, REF0)
    assert u == ctl.diagnostics()["u_unsaturated"] == pytest.approx(41.0 * 9.0 * math.pi / 30)
    with pytest.raises(KeyError, match="pole_angle"):
        ctl.update(1, T, {"pend_angle": 0.5}, REF0)
