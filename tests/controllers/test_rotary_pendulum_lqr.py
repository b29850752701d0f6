"""rip_lqr: the gain is the LQR of the documented weights on the prior's linear model, and
the closed loop on model (3) behaves as the linear design predicts."""

import dataclasses

import numpy as np
import pytest
from scipy.linalg import expm, solve_continuous_are

from afc_hil.controllers import CONTROLLERS
from afc_hil.controllers.rotary_pendulum import PendulumPrior, SupervisorParams

from pendulum_loop import run_loop

LQR = CONTROLLERS.get("rip_lqr")
Q_DOC = np.diag([10.0, 1.0, 0.5, 0.1])  # docs/controllers/rip_lqr.md
R_DOC = 1.0


def prior_linear_model(prior: PendulumPrior):
    """Model (3) at upright, written out here from models.md A.2 (not from the controller)."""
    A = np.array([[0, 1, 0, 0], [prior.a2, -prior.a1, 0, prior.a3], [0, 0, 0, 1], [0, 0, 0, -prior.b1]], float)
    B = np.array([[0], [-prior.a4], [0], [prior.b2]], float)
    return A, B


def test_gain_is_the_lqr_of_the_documented_weights_and_gives_its_eigenvalues():
    controller = LQR(period=0.001)
    A, B = prior_linear_model(controller.prior)
    P = solve_continuous_are(A, B, Q_DOC, np.array([[R_DOC]]))
    K_ref = (B.T @ P).ravel() / R_DOC
    np.testing.assert_allclose(controller.gain, K_ref, rtol=1e-9)
    # models.md A.12 quotes K = [-16.89, -2.238, -0.707, -0.718] for this prior and these weights
    np.testing.assert_allclose(controller.gain, [-16.89, -2.238, -0.707, -0.718], atol=6e-3)
    eig_design = np.sort_complex(np.linalg.eigvals(A - B @ K_ref[None, :]))
    eig_controller = np.sort_complex(np.linalg.eigvals(A - B @ controller.gain[None, :]))
    np.testing.assert_allclose(eig_controller, eig_design, rtol=1e-9)
    assert np.all(eig_controller.real < 0)


def test_gain_follows_the_prior_not_the_plant():
    prior = PendulumPrior(a2=50.0, a4=30.0)
    controller = LQR(LQR.Params(prior=prior), period=0.001)
    A, B = prior_linear_model(prior)
    P = solve_continuous_are(A, B, Q_DOC, np.array([[R_DOC]]))
    np.testing.assert_allclose(controller.gain, (B.T @ P).ravel(), rtol=1e-9)


def test_small_angle_response_on_model_3_matches_the_linear_closed_loop():
    # the plant's true model (3) constants, so that the only difference is sin x1 vs x1
    J, C, K, tau, K_m, m_p, l_p, g = 2.366e-3, 2.0e-3, 1.656e-3, 0.1428, 8.427, 0.10, 0.15, 9.81
    prior = PendulumPrior(a1=C / J, a2=m_p * g * l_p / J, a3=K / (J * tau), a4=K * K_m / (J * tau),
                          b1=1 / tau, b2=K_m / tau)
    params = LQR.Params(prior=prior, supervisor=SupervisorParams(start_in_balance=True))
    x0 = np.array([0.02, 0.0, 0.0, 0.0])
    result = run_loop(LQR(params, period=0.001), 2.0, {"model": 1},
                      dict(zip(("pend_angle", "pend_rate", "base_angle", "base_rate"), x0)))
    A, B = prior_linear_model(prior)
    K_gain = LQR(params, period=0.001).gain
    # discrete reference with the same 1 ms zero-order hold as the loop
    Ad = expm(np.block([[A, B], [np.zeros((1, 5))]]) * 0.001)
    Phi, Gam = Ad[:4, :4], Ad[:4, 4:]
    x, ref = x0.copy(), []
    for _ in range(len(result.t)):
        x = Phi @ x - (Gam @ K_gain[None, :] @ x)
        ref.append(x.copy())
    ref = np.array(ref)
    np.testing.assert_allclose(result.x[:, 0], ref[:, 0], atol=2e-4)  # 1 % of x1(0): sin x1 vs x1
    np.testing.assert_allclose(result.x[:, 2], ref[:, 2], atol=5e-4)
    assert abs(result.x[-1, 0]) < 1e-3 and abs(result.x[-1, 2]) < 0.05


def test_bad_weights_are_refused_with_the_name():
    with pytest.raises(ValueError, match="q_diag"):
        LQR(LQR.Params(q_diag=(1.0, 2.0)), period=0.001)
    with pytest.raises(ValueError, match="lqr r"):
        LQR(dataclasses.replace(LQR.Params(), r=0.0), period=0.001)


def test_the_remembered_design_is_the_design_solved_again_bit_for_bit():
    """lqr_design solves each (prior, Q, R) once per process: the arrays it hands back are the
    solve's own bits, each caller gets its own copy, and a different prior or weight is solved anew."""
    from afc_hil.controllers.rotary_pendulum.lqr import lqr_design

    prior = PendulumPrior()
    A, B = prior.linear_model()
    P_ref = solve_continuous_are(A, B, Q_DOC, np.array([[R_DOC]]))
    K_ref = (B.T @ P_ref / R_DOC).ravel()
    first, _ = lqr_design(prior, (10.0, 1.0, 0.5, 0.1), 1.0)
    first[:] = 0.0  # a caller's copy: changing it changes no later design
    K, P = lqr_design(prior, (10.0, 1.0, 0.5, 0.1), 1.0)
    assert K.tobytes() == K_ref.tobytes() and P.tobytes() == P_ref.tobytes()
    heavier = dataclasses.replace(prior, b2=prior.b2 * 1.1)
    assert not np.array_equal(lqr_design(heavier, (10.0, 1.0, 0.5, 0.1), 1.0)[0], K)
    assert not np.array_equal(lqr_design(prior, (10.0, 1.0, 0.5, 0.1), 2.0)[0], K)
