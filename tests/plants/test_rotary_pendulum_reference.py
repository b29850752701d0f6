"""(No tests here.) Independent references for the rotary pendulum's tests: the rig's Lagrangian written from
its geometry (particle positions in 3-D, velocities by differentiating them numerically),
never from the emulator's equations of motion (models.md A.12)."""

from __future__ import annotations

import math

import numpy as np

#: models.md A.12: "a1 0.85, a2 62.2, a3 4.90, a4 41.3, b1 7.00, b2 59.0" (3 significant digits)
A12_MODEL3 = {"a1": 0.85, "a2": 62.2, "a3": 4.90, "a4": 41.3, "b1": 7.00, "b2": 59.0}


def _basis(theta: float, alpha: float):
    """Arm direction e_r, rod direction e_rod and swing direction e_perp in the lab frame."""
    e_r = np.array([math.cos(theta), math.sin(theta), 0.0])
    e_t = np.array([-math.sin(theta), math.cos(theta), 0.0])
    e_z = np.array([0.0, 0.0, 1.0])
    e_rod = math.sin(alpha) * e_t + math.cos(alpha) * e_z
    e_perp = math.cos(alpha) * e_t - math.sin(alpha) * e_z
    return e_r, e_rod, e_perp


def point(p, theta: float, alpha: float, along: float, offset: float = 0.0) -> np.ndarray:
    """Position of the pendulum's point at ``along`` m from the pivot and ``offset`` m across."""
    e_r, e_rod, e_perp = _basis(theta, alpha)
    return p["r"] * e_r + along * e_rod + offset * e_perp


def _velocity(f, coords, rates, eps=1e-6):
    """d/dt f(coords) = sum_i df/dc_i * rate_i, central differences."""
    v = np.zeros(3)
    for i, rate in enumerate(rates):
        if rate == 0.0:
            continue
        hi, lo = list(coords), list(coords)
        hi[i] += eps
        lo[i] -= eps
        v += (f(*hi) - f(*lo)) / (2 * eps) * rate
    return v


def tip_masses(p):
    """(m_moving, m_rigid) of the tip load (models.md A.12); none without a disturbance."""
    m_t = p["tip_mass"] if p["disturbance"] != 0 else 0.0
    return p["tip_moving_fraction"] * m_t, (1.0 - p["tip_moving_fraction"]) * m_t


def kinetic_energy(p, alpha, alpha_rate, theta_rate, q=0.0, q_rate=0.0) -> float:
    """T of the arm, the rod (a thin rod: inertia Jp0 about the pivot, none about its axis)
    and the tip point masses, from the velocities of their points."""
    m_m, m_r = tip_masses(p)
    coords, rates = (0.0, alpha, q), (theta_rate, alpha_rate, q_rate)
    # arm and hub; pendulum mass as a point at the pivot (m_p r^2) plus the rod's motion about the pivot
    t_arm = 0.5 * (p["J0"] + p["m_p"] * p["r"] ** 2) * theta_rate**2
    v_pivot = _velocity(lambda th, al, qq: point(p, th, al, 0.0), coords, rates)
    v_com = _velocity(lambda th, al, qq: point(p, th, al, p["l_p"]), coords, rates)
    # rod about the pivot: translation of the pivot + rotation (angular velocity about e_r is
    # alpha_rate; the vertical spin theta_rate has the component cos(alpha) along the rod, which
    # a thin rod does not feel, and sin(alpha) across it)
    t_rod_rel = 0.5 * p["Jp0"] * (alpha_rate**2 + (math.sin(alpha) * theta_rate) ** 2)
    t_rod_cross = p["m_p"] * float(np.dot(v_pivot, v_com - v_pivot))
    v_tip = _velocity(lambda th, al, qq: point(p, th, al, p["L"]), coords, rates)
    v_moving = _velocity(lambda th, al, qq: point(p, th, al, p["L"], qq), coords, rates)
    return t_arm + t_rod_rel + t_rod_cross + 0.5 * m_r * v_tip @ v_tip + 0.5 * m_m * v_moving @ v_moving


def potential_energy(p, alpha, q=0.0) -> float:
    """V: gravity of the rod's CoM and the tip masses, plus the slosh spring (water)."""
    m_m, m_r = tip_masses(p)
    height = lambda along, offset=0.0: point(p, 0.0, alpha, along, offset)[2]  # noqa: E731
    v = p["g"] * (p["m_p"] * height(p["l_p"]) + m_r * height(p["L"]) + m_m * height(p["L"], q))
    if p["disturbance"] == 2:
        v += 0.5 * m_m * (2 * math.pi * p["slosh_freq"]) ** 2 * q**2
    return v


def energy(p, x) -> float:
    """T + V at state x = [alpha, alpha', theta, theta', q, q']."""
    return kinetic_energy(p, x[0], x[1], x[3], x[4], x[5]) + potential_energy(p, x[0], x[4])


def momenta(p, x, eps=1e-3) -> tuple[float, float, float]:
    """(p_theta, p_alpha, p_q) = dT/d(rates), by central differences (T is quadratic in the
    rates, so they are exact up to rounding)."""
    rates = [x[3], x[1], x[5]]
    out = []
    for i in range(3):
        hi, lo = list(rates), list(rates)
        hi[i] += eps
        lo[i] -= eps
        t_hi = kinetic_energy(p, x[0], hi[1], hi[0], x[4], hi[2])
        t_lo = kinetic_energy(p, x[0], lo[1], lo[0], x[4], lo[2])
        out.append((t_hi - t_lo) / (2 * eps))
    return tuple(out)
