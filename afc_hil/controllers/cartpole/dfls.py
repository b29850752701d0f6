"""``cartpole_dfls``: Hamdy's observer-based dynamic fuzzy logic system controller [H13].

The controller measures only y = x1 = ``pole_angle``; the reference arrives as
Y_d = (y_d, ẏ_d) and ÿ_d. With e = x − Y_d (eq. (3)), ê its observer estimate and
x̂ = ê + Y_d (models.md D.3), at every tick:

* identified model (11)/(13): f̂(x̂) = −α x̂2 + Yᵀφ(x̂, 0), ĝ(x̂) = φ(x̂)ᵀθ_g (20);
* robust terms (27)–(28): u_r = ∓(1/λ) BᵀPê (− corrected, #11), u_s = −K0ᵀPê;
* control (19): u = [ÿ_d − f̂(x̂) − K_cᵀê + u_r + u_s] / ĝ(x̂) (−K_cᵀê only with #8),
  saturated at ±u_max;
* observer (25), with #25: ê̇ = A ê + B(−K_cᵀê + u_r + u_s) + K0 (e1 − ê1),
  A = A0 (#9) or A_c (printed), u_r + u_s only with #25;
* adaptation (30)–(31): Ẏ = −η1 h ε φ(x̂, u) + η1 φ(x̂, 0) BᵀPê,
  θ̇_g = ∓η2 (BᵀPê) φ(x̂) u (− printed, kept: #26), ε = ŷ − y (#17 / D.7) or y − ŷ;
  then θ_g ← max(θ_g, g_min) element-wise (#10).

Integration rule: **forward Euler at the controller's period T**, once per tick, after u is
computed from the state at the tick: z[k+1] = z[k] + T ż(z[k], y[k], Y_d[k], u[k]). Why: the
measurement and the reference reach the controller sampled and held, so the update is only
first-order accurate in T whatever the integrator (RK4 with held inputs buys no order); it is
what a real-time controller runs (models.md D.7 "Euler updates" at 100 Hz), and it is stable
here: the fastest pole of the corrected observer is ≈ −83 s⁻¹, |λ|T = 0.83 < 2 at 100 Hz.

A non-finite measurement or reference leaves the state untouched; the base class then
outputs 0 N and flags ``invalid_measurement``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..base import Controller, Reference, register_controller
from .basis import softmax
from .design import DflsDesign, make_design
from .params import DflsParams

#: The sensor the controller reads (docs/architecture.md, CartPole row).
SENSOR = "pole_angle"

DIAGNOSTIC_KEYS = (
    "e1", "e1_hat", "e2_hat", "y_hat", "g_hat", "Y_norm", "theta_g_norm",
    "u_r", "u_s", "u_unsaturated", "V_known", "projection_active", "invalid_measurement",
)


@dataclass(frozen=True)
class TickTerms:
    """The terms of (19)–(31) at one tick (inputs to the update and to diagnostics)."""

    e1: float
    y_d: float
    x_hat: np.ndarray
    phi_x: np.ndarray
    phi_x0: np.ndarray
    s_x: np.ndarray
    bpe: float
    u_r: float
    u_s: float
    kce: float
    g_hat: float
    u_unsaturated: float
    u: float


@register_controller("cartpole_dfls")
class CartPoleDfls(Controller):
    """Hamdy's observer-based DFLS controller of the cart-pole [H13] (see the module doc).

    Parameters
    ----------
    params : DflsParams, optional
        The constants and the reading; default: the corrected reading of models.md D.7.
    period : float
        Controller period T, s (0.001 ideal, 0.01 implementation).
    """

    plant = "CartPole"
    Params = DflsParams
    safe_output = 0.0

    def reset(self) -> None:
        self.design: DflsDesign = make_design(self.params)
        self.e_hat = np.asarray(self.params.e_hat0, dtype=float).copy()
        self.Y = np.zeros(self.design.basis.size)  # Y(0) = 0 [seed]
        self.theta_g = np.full(self.design.basis.size, self.params.theta_g0)
        self._diag = dict.fromkeys(DIAGNOSTIC_KEYS, 0.0)
        self._diag.update(self._state_diagnostics(0.0, 0.0))

    def compute(self, k: int, t: float, sensors: Mapping[str, float], reference: Reference) -> float:
        """Control (19) at tick ``k``, then one Euler step of (25), (30), (31)."""
        ref = (reference.value, reference.rate, reference.accel)
        if not all(map(math.isfinite, ref)):
            return math.nan  # the base class outputs the safe 0 N and flags the tick
        y_d = np.array(ref[:2])
        if SENSOR not in sensors:
            raise KeyError(f"cartpole_dfls needs the sensor {SENSOR!r}, got {sorted(sensors)}")
        terms = self._terms(float(sensors[SENSOR]), y_d, ref[2])
        self._record(terms)
        self._diag["projection_active"] = float(self._advance(terms))
        return terms.u if math.isfinite(terms.u_unsaturated) else math.nan

    def _terms(self, y: float, y_d: np.ndarray, ydd: float) -> TickTerms:
        d, fx = self.design, self.design.corrections
        x_hat = self.e_hat + y_d
        s_x = d.basis.state_log_grades(x_hat)
        phi_x, phi_x0 = softmax(s_x), softmax(s_x + d.basis.u0_log_grades)
        pe = d.p @ self.e_hat
        bpe = float(pe[-1])  # BᵀPê
        u_r = (-bpe if fx.fix11_ur_negative else bpe) / self.params.lam  # (27)
        u_s = -float(d.k_o @ pe)  # (28)
        kce = float(d.k_c @ self.e_hat)
        f_hat = -self.params.alpha * float(x_hat[-1]) + float(self.Y @ phi_x0)
        g_hat = float(self.theta_g @ phi_x)  # (20)
        v = u_r + u_s - (kce if fx.fix8_kc_in_control else 0.0)
        numerator = ydd - f_hat + v
        u_raw = numerator / g_hat if g_hat != 0.0 else math.copysign(math.inf, numerator)
        u_max = self.params.u_max_N
        u = min(max(u_raw, -u_max), u_max) if math.isfinite(u_raw) else self.safe_output
        return TickTerms(
            e1=y - float(y_d[0]), y_d=float(y_d[0]), x_hat=x_hat, phi_x=phi_x, phi_x0=phi_x0,
            s_x=s_x, bpe=bpe, u_r=u_r, u_s=u_s, kce=kce, g_hat=g_hat, u_unsaturated=float(u_raw), u=u,
        )

    def _advance(self, tt: TickTerms) -> bool:
        """One Euler step of (25), (30), (31) and the projection; True if it clamped θ_g."""
        d, fx, p, T = self.design, self.design.corrections, self.params, self.period
        innovation = tt.e1 - self.e_hat[0]  # e1 − ê1
        v_obs = -tt.kce + (tt.u_r + tt.u_s if fx.fix25_observer_robust_terms else 0.0)
        de_hat_dt = d.a_obs @ self.e_hat + d.k_o * innovation
        de_hat_dt[-1] += v_obs
        eps = -innovation if fx.fix17_estimate_minus_true else innovation  # ŷ − y or y − ŷ
        phi_xu = softmax(tt.s_x + d.basis.u_log_grades(tt.u))
        dY_dt = -p.eta1 * d.h * eps * phi_xu + p.eta1 * tt.phi_x0 * tt.bpe  # (30)
        sign_31 = 1.0 if fx.fix26_theta_g_sign_from_proof else -1.0
        dtheta_g_dt = sign_31 * p.eta2 * tt.bpe * tt.phi_x * tt.u  # (31)
        self.e_hat = self.e_hat + T * de_hat_dt
        self.Y = self.Y + T * dY_dt
        self.theta_g = self.theta_g + T * dtheta_g_dt
        if not fx.fix10_projection:
            return False
        clamped = bool(np.any(self.theta_g < d.g_min))
        self.theta_g = np.maximum(self.theta_g, d.g_min)
        return clamped

    def _state_diagnostics(self, e1: float, y_d: float) -> dict[str, float]:
        """The state part of the diagnostics (ê, ŷ = ê1 + y_d, ‖Y‖, ‖θ_g‖)."""
        return {
            "e1": e1,
            "e1_hat": float(self.e_hat[0]),
            "e2_hat": float(self.e_hat[1]),
            "y_hat": float(self.e_hat[0] + y_d),
            "Y_norm": float(np.linalg.norm(self.Y)),
            "theta_g_norm": float(np.linalg.norm(self.theta_g)),
        }

    def _record(self, tt: TickTerms) -> None:
        """Diagnostics of the tick, from the state that computed its u (before the update)."""
        eps = float(self.e_hat[0]) - tt.e1  # ŷ − y
        quad = float(self.e_hat @ self.design.p @ self.e_hat)
        self._diag.update(self._state_diagnostics(tt.e1, tt.y_d))
        self._diag.update(
            g_hat=tt.g_hat, u_r=tt.u_r, u_s=tt.u_s, u_unsaturated=tt.u_unsaturated,
            V_known=0.5 * quad + 0.5 * self.design.h * eps**2,
        )

    def diagnostics(self) -> dict[str, float]:
        """Same keys every tick (:data:`DIAGNOSTIC_KEYS`).

        ``V_known`` is the measurable part of the Lyapunov-like V of [H13] (32),
        ½êᵀPê + ½h(ŷ − y)²; its parameter terms need the unknown Y*, θ_g* and are left out.
        ``invalid_measurement`` is 1 on a tick whose input was not finite.
        """
        out = dict(self._diag)
        out["invalid_measurement"] = float(self.invalid_measurement)
        return out
