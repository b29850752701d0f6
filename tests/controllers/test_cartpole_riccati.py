"""[H13] (29): the P the controller solves for, and the printed P (models.md D.3, D.5 #12–#13).

The residual is computed here from the matrices written out by hand, independently of the
solver call."""

import numpy as np
import pytest

from afc_hil.controllers.cartpole.design import make_design
from afc_hil.controllers.cartpole.params import DflsParams
from afc_hil.controllers.cartpole.riccati import (
    PRINTED_P,
    RiccatiError,
    closed_loop_matrix,
    observer_matrix,
    solve_riccati_29,
)

# Step 1–2 of [H13] Sec. 5, written out: A_c = A0 − B K_cᵀ with k1 = 4, k2 = 10.
A_C = np.array([[0.0, 1.0], [-10.0, -4.0]])
B = np.array([[0.0], [1.0]])
Q = np.diag([10.0, 10.0])
LAM, RHO = 0.01, 0.1
WEIGHT = 2.0 / LAM - 1.0 / RHO**2  # = 100


def residual_29(p: np.ndarray) -> np.ndarray:
    """A_cᵀP + P A_c + Q − (2/λ − 1/ρ²) P B Bᵀ P, the consistent (+Q) form of (29)."""
    return A_C.T @ p + p @ A_C + Q - WEIGHT * p @ B @ B.T @ p


def test_matrices_have_the_step1_polynomials():
    np.testing.assert_array_equal(closed_loop_matrix((10.0, 4.0)), A_C)
    np.testing.assert_allclose(np.poly(closed_loop_matrix((10.0, 4.0))), [1.0, 4.0, 10.0])
    np.testing.assert_allclose(np.poly(observer_matrix((40.0, 200.0))), [1.0, 40.0, 200.0])


def test_controller_p_satisfies_29():
    p = make_design(DflsParams()).p
    assert np.abs(residual_29(p)).max() < 1e-9
    np.testing.assert_array_equal(p, p.T)
    assert np.all(np.linalg.eigvalsh(p) > 0)
    # models.md D.3's independent solution: P ≈ [[10.41, 0.232], [0.232, 0.286]]
    np.testing.assert_allclose(p, [[10.41, 0.232], [0.232, 0.286]], atol=6e-3)


def test_printed_p_does_not_satisfy_29(record_property):
    res = residual_29(PRINTED_P)
    worst = float(np.abs(res).max())
    record_property("printed_P_residual_max_abs", worst)
    # D.3: positive definite, but the residual is O(10²–10³)
    assert np.all(np.linalg.eigvalsh(PRINTED_P) > 0)
    assert 1e2 < worst < 1e4, f"printed P residual max |.| = {worst}"


def test_printed_reading_uses_printed_p():
    np.testing.assert_array_equal(make_design(DflsParams(reading="printed")).p, PRINTED_P)


def test_no_solution_when_2rho2_below_lambda():
    with pytest.raises(RiccatiError, match="2ρ² ≥ λ"):
        solve_riccati_29(A_C, Q, lam=0.05, rho=0.1)
    with pytest.raises(RiccatiError, match="2ρ² ≥ λ"):
        make_design(DflsParams(lam=0.05))


def test_boundary_2rho2_equal_lambda_is_lyapunov():
    p = solve_riccati_29(A_C, Q, lam=0.02, rho=0.1)
    np.testing.assert_allclose(A_C.T @ p + p @ A_C + Q, 0.0, atol=1e-9)


def test_q_must_be_positive_definite():
    with pytest.raises(RiccatiError, match="Q symmetric positive definite"):
        solve_riccati_29(A_C, np.diag([10.0, -1.0]), LAM, RHO)


def perfect_model_loop(p: np.ndarray, u_r_sign: float, observer_robust: bool) -> np.ndarray:
    """The linear loop [e; ê] when f̂ = f and ĝ = g, so that ë = v(ê) exactly.

    v = −K_cᵀê + u_r + u_s = −gain·ê with gain = K_cᵀ − u_r_sign·(1/λ)BᵀP + K0ᵀP;
    observer ê̇ = A0 ê + B v_obs + K0 (e1 − ê1), v_obs = v (#25 corrected) or −K_cᵀê.
    """
    k_c, k_o = np.array([10.0, 4.0]), np.array([40.0, 200.0])
    gain = k_c - u_r_sign * (B.T @ p).ravel() / LAM + k_o @ p
    obs_gain = gain if observer_robust else k_c
    a0 = np.array([[0.0, 1.0], [0.0, 0.0]])
    c = np.array([[1.0, 0.0]])
    top = np.hstack([a0, -B @ gain[None, :]])
    bottom = np.hstack([k_o[:, None] @ c, a0 - B @ obs_gain[None, :] - k_o[:, None] @ c])
    return np.vstack([top, bottom])


def test_perfect_model_poles_of_the_corrected_loop():
    """models.md D.7: with the corrections the loop's poles are −93.8, −5.3 (controller) and
    −34.1, −5.9 (observer); without #25 (observer as printed) they are 5.3 ± 27.1j."""
    p = make_design(DflsParams()).p
    poles = np.sort(np.linalg.eigvals(perfect_model_loop(p, -1.0, True)).real)
    np.testing.assert_allclose(poles, [-93.8, -34.1, -5.9, -5.3], atol=0.06)
    unstable = np.linalg.eigvals(perfect_model_loop(p, -1.0, False))
    top = unstable[np.argmax(unstable.real)]
    np.testing.assert_allclose([top.real, abs(top.imag)], [5.3, 27.1], atol=0.06)


def test_printed_p_robust_gain_is_unstable():
    """D.7: the printed P gives, through u_s, a total gain on ê of [−1020, 470] (v = −gain·ê,
    with u_r = −(1/λ)BᵀPê), and with the printed observer a real pole ≈ +9.1; the printed
    sign of u_r does not rescue it."""
    k_c, k_o = np.array([10.0, 4.0]), np.array([40.0, 200.0])
    gain = k_c + (B.T @ PRINTED_P).ravel() / LAM + k_o @ PRINTED_P
    np.testing.assert_allclose(gain, [-1020.0, 470.0], atol=0.5)
    poles = np.linalg.eigvals(perfect_model_loop(PRINTED_P, -1.0, False))
    real_poles = poles[np.abs(poles.imag) < 1e-9].real
    np.testing.assert_allclose(real_poles.max(), 9.1, atol=0.05)
    assert np.linalg.eigvals(perfect_model_loop(PRINTED_P, +1.0, False)).real.max() > 0
