"""IAFC and DAFC on model (3): adaptation beats the frozen law on a mismatched plant, the
Lyapunov functions with the true parameters do not increase, the projection holds."""

import dataclasses
import math

import numpy as np
import pytest

from afc_hil.controllers import CONTROLLERS
from afc_hil.controllers.rotary_pendulum import PendulumPrior, SupervisorParams

from pendulum_loop import model3_constants, run_loop

NOMINAL = dict(J=2.366e-3, C=2.0e-3, K=1.656e-3, tau=0.1428, K_m=8.427, m_p=0.10, l_p=0.15, g=9.81)
# a2 raised 20 % (m_p x 1.2) and a4 lowered 20 % (K_m x 0.8; b2 goes with it) against the prior
MISMATCHED = dict(NOMINAL, m_p=0.12, K_m=8.427 * 0.8)
PLANT = {"model": 1, "m_p": MISMATCHED["m_p"], "K_m": MISMATCHED["K_m"]}
UPRIGHT = {"pend_angle": 0.25, "pend_rate": 0.0, "base_angle": 0.0, "base_rate": 0.0}
ADAPTIVE = ("rip_iafc", "rip_iafc_known", "rip_dafc_fl", "rip_dafc_lqr")


def balance_params(cid, **changes):
    cls = CONTROLLERS.get(cid)
    return dataclasses.replace(cls.Params(), supervisor=SupervisorParams(start_in_balance=True), **changes)


def run(cid, duration_s, x0=UPRIGHT, before_tick=None, **changes):
    cls = CONTROLLERS.get(cid)
    return run_loop(cls(balance_params(cid, **changes), period=0.001), duration_s, PLANT, x0, before_tick=before_tick)


def squared_errors(result):
    x1 = result.x1_wrapped
    e_s = -result.x[:, 1] - 6.0 * x1  # e' + k0 e with e = -x1, k0 = 6
    return float(np.sum(x1 ** 2) * 1e-3), float(np.sum(e_s ** 2) * 1e-3)


@pytest.mark.parametrize("cid", ADAPTIVE)
def test_adaptation_reaches_a_smaller_tracking_error_than_the_frozen_law(cid):
    duration = 8.0 if cid == "rip_dafc_lqr" else 3.0
    ise_x1, ise_es = squared_errors(run(cid, duration))
    frozen_x1, frozen_es = squared_errors(run(cid, duration, adapt=False))
    assert ise_es < frozen_es
    if cid != "rip_dafc_lqr":  # eta_u = 0.2 moves the LQR gains only slightly (rip_dafc_lqr.md)
        assert ise_es < 0.5 * frozen_es and ise_x1 < 0.7 * frozen_x1


def true_rows():
    c = model3_constants(**MISMATCHED)
    return c, [0.0, c["a2"], -c["a1"], c["a3"]], [-c["a4"], 0.0, 0.0, 0.0]


@pytest.mark.parametrize("m_e", (0.5, 1e3))  # the design's M_e, and u_bd switched off
@pytest.mark.parametrize("cid", ("rip_iafc", "rip_iafc_known", "rip_dafc_fl"))
def test_lyapunov_function_with_the_true_parameters_does_not_increase(cid, m_e):
    c, alpha_row, beta_row = true_rows()
    values, e_s_values = [], []

    def record(controller, k, y):
        x1 = (y[0] + math.pi) % (2 * math.pi) - math.pi
        e_s = -y[1] - controller.params.k0 * x1
        if cid.startswith("rip_iafc"):
            values.append(controller.lyapunov(e_s, alpha_row, beta_row))
        else:
            values.append(controller.lyapunov(e_s, controller.ideal_matrix(PendulumPrior(**c)), -c["a4"]))
        e_s_values.append(e_s)

    start = {"pend_angle": 0.28, "pend_rate": 2.0, "base_angle": 0.0, "base_rate": 0.0}
    result = run(cid, 1.5, x0=start, before_tick=record, m_e=m_e)
    assert result.balanced(last_s=0.5, tol_rad=0.02)
    v, e_s = np.array(values), np.array(e_s_values)
    dv = np.diff(v)
    # V' <= -eta e_s^2 holds in continuous time; sampled at Ts the exchange between the e_s
    # and parameter terms leaves the second-order remainder (Delta e_s)^2 / 2 per tick
    remainder = 0.5 * np.diff(e_s) ** 2
    outside = (np.abs(e_s[:-1]) >= 0.5) & (np.abs(e_s[1:]) >= 0.5)  # outside |e_s| < 0.5
    assert outside.sum() >= (10 if m_e == 0.5 else 100)
    assert np.all(dv[outside] <= remainder[outside] + 1e-6 * v[0])
    assert np.all(dv < remainder + 1e-5 * v[0])  # inside the bounding region too
    assert v[-1] < v[0]


@pytest.mark.parametrize("cid", ("rip_iafc", "rip_iafc_known"))
def test_projection_keeps_beta_hat_at_most_minus_beta0_when_driven_hard(cid):
    # the base turning at 40 rad/s makes the x4 entry of z large; a large eta_beta pushes hard
    start = {"pend_angle": 0.25, "pend_rate": -3.0, "base_angle": 0.0, "base_rate": 40.0}
    controller = CONTROLLERS.get(cid)(balance_params(cid, eta_beta=50.0, eta_alpha=50.0), period=0.001)
    result = run_loop(controller, 1.0, PLANT, start)
    beta0 = 0.5 * controller.prior.a4
    beta_hat = result.diag("beta_hat")
    assert np.all(beta_hat <= -beta0)
    a_beta = np.array(controller.A_beta) + np.array(controller.known_beta_row)
    assert np.all(a_beta[:, 0] <= -beta0) and np.all(a_beta[:, 0] >= -2 * controller.prior.a4)
    assert np.all(np.abs(a_beta[:, 1:]) <= 0.1 * controller.prior.a4 + 1e-12)
    assert np.any(np.abs(np.diff(beta_hat)) > 0)  # it did adapt


@pytest.mark.parametrize("cid", ADAPTIVE)
def test_diagnostics_have_the_same_keys_every_tick_and_report_the_terms(cid):
    result = run(cid, 0.5)
    keys = {frozenset(d) for d in result.diagnostics}
    assert len(keys) == 1
    needed = {"V", "beta_hat", "u_sd", "u_bd", "u_sd_active", "u_bd_active", "balancing", "invalid_measurement"}
    assert needed <= set(result.diagnostics[0])
    active = result.diag("u_bd_active")
    e_s = np.abs(result.diag("e_s"))
    np.testing.assert_array_equal(active == 1.0, e_s >= 0.5)


def test_norm_and_parameter_error_match_numpy():
    from afc_hil.controllers.rotary_pendulum.adaptive import distance_squared, frobenius

    rng = np.random.default_rng(7)
    a, b = rng.normal(size=(5, 4)) * 3.0, rng.normal(size=(5, 4))
    assert frobenius(a.tolist()) == pytest.approx(np.linalg.norm(a, "fro"), rel=1e-14)
    assert distance_squared(a.tolist(), b.tolist()) == pytest.approx(np.sum((a - b) ** 2), rel=1e-14)
    assert distance_squared(a.tolist(), a.tolist()) == 0.0


@pytest.mark.parametrize("cid", ADAPTIVE)
def test_logged_v_is_the_lyapunov_function_of_the_prior_model_at_every_tick(cid):
    # the diagnostics' V uses ideal rows computed once at reset: they must stay the prior's
    logged, recomputed = [], []

    def record(controller, k, y):
        prior, e_s = controller.prior, controller._last["e_s"]
        if cid.startswith("rip_iafc"):
            alpha_row, beta_row = [0.0, prior.a2, -prior.a1, prior.a3], [-prior.a4, 0.0, 0.0, 0.0]
            recomputed.append(controller.lyapunov(e_s, alpha_row, beta_row))
        elif cid == "rip_dafc_fl":
            recomputed.append(controller.lyapunov(e_s, controller.ideal_matrix(prior), prior.beta))
        else:  # rip_dafc_lqr: u* - u_k is not representable, its parameter term is taken as 0
            recomputed.append(0.5 * e_s * e_s / abs(prior.beta))
        logged.append(controller.diagnostics()["V"])

    run(cid, 0.3, before_tick=record)
    assert np.ptp(logged) > 0  # V moves: more than the first tick is checked
    assert logged == recomputed


def test_dafc_lqr_has_no_ideal_matrix_and_its_v_has_no_parameter_term():
    from afc_hil.controllers import CONTROLLERS

    controller = CONTROLLERS.get("rip_dafc_lqr")(period=0.01)
    assert controller.ideal_matrix(controller.prior) is None
    assert controller.lyapunov(0.3, None, -41.3) == 0.5 * 0.3 * 0.3 / 41.3
