"""rip_dafc_fl and rip_dafc_lqr: direct adaptive fuzzy control, eqs. (21)-(23) of [P97]
(models.md A.9), Spooner and Passino's law modified for beta < 0.

A fuzzy system tunes a correction u_hat = z_u^T A_u^T xi (21) of a known controller u_k
(five rules (15) on x1, as the IAFC)::

    rip_dafc_fl:  u_k = law (4) (rip_fl's poles),  z_u = [1, sin x1, x2, x4],  A_u(0) = 0
    rip_dafc_lqr: u_k = 0,  z_u = [x1, x2, x3, x4],  A_u(0) = 1_5 (x) (-K_LQR)          (23)

Errors as the IAFC (y_m = 0): e = -x1, e_s = e' + k0 e, nu = eta e_s + k0 e'. Control::

    u    = u_k + u_hat + u_sd + u_bd
    u_sd = -D_u sgn(e_s)                                         ("note the minus sign")
    u_bd = -((F_alpha + |nu|)/beta0 + |u_k + u_hat|) sgn(e_s)   if |e_s| >= M_e, else 0

Adaptation (22), from V = e_s^2/(2|beta|) + tr(Phi^T Phi)/(2 eta_u) with
e_s' = -eta e_s - beta (u - u*) and beta < 0::

    A_u' = -eta_u (xi z_u^T e_s + sigma A_u)

integrated by forward Euler once per tick (A[k+1] = A[k] + Ts A'[k]), then A_u is projected
onto a box about A_u(0) (A.11: the x4, x3 entries of z_u make the effective gain grow with a
turning base).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from ..base import ConfigError, register_controller
from ..scalar import sgn
from .adaptive import (
    PendulumBasis,
    distance_squared,
    frobenius,
    projected_step4,
    repeated_rows,
    require,
    require_four,
    ts_value,
)
from .fl import FlPoles, fl_law
from .lqr import lqr_design
from .prior import PendulumPrior
from .supervisor import PendulumController, State, SupervisorParams


@dataclass(frozen=True)
class DafcParams:
    """Parameters both DAFC variants share (models.md A.9, A.11); defaults are the
    simulation column, ``implementation_defaults()`` the laboratory one.

    k0, eta : error poles, 1/s. 6, 6 [proposed, as the IAFC].
    d_u : sliding gain D_u, V. 0.05 [proposed] (lab 0.2).
    m_e : bounding threshold M_e, rad/s. 0.5 [proposed] (lab 1.0).
    sigma : sigma-modification. 0 [proposed, seed "sigma = 0"].
    beta0_fraction : beta0 = 0.5 a4 [proposed].
    f_alpha_offset : F_0 of F_alpha = a2|sin x1| + a1|x2| + a3|x4| + F_0. 5 [proposed].
    adapt : False freezes A_u at A_u(0).
    """

    k0: float = 6.0  # [proposed]
    eta: float = 6.0  # [proposed]
    d_u: float = 0.05  # [proposed]
    m_e: float = 0.5  # [proposed]
    sigma: float = 0.0  # [proposed]
    beta0_fraction: float = 0.5  # [proposed]
    f_alpha_offset: float = 5.0  # [proposed]
    adapt: bool = True
    prior: PendulumPrior = field(default_factory=PendulumPrior)
    supervisor: SupervisorParams = field(default_factory=SupervisorParams)

    def __post_init__(self) -> None:
        for name in ("k0", "eta", "m_e"):
            require("dafc", name, getattr(self, name), positive=True)
        for name in ("d_u", "sigma", "f_alpha_offset"):
            require("dafc", name, getattr(self, name), positive=False)
        if not 0 < self.beta0_fraction < 1:
            raise ConfigError(f"dafc beta0_fraction must be in (0, 1), got {self.beta0_fraction!r}")


@dataclass(frozen=True)
class DafcFlParams(DafcParams):
    """Parameters of rip_dafc_fl: those of :class:`DafcParams` and

    eta_u : adaptation gain. 2 [proposed] (lab 1.5).
    half_width : half-widths of the A_u box about 0 per entry of z_u = [1, sin x1, x2, x4]
        (V, V, V s/rad, V s/rad). (2, 1, 0.5, 0.1) [proposed, A.11 clamp].
    poles : rip_fl's poles for the known controller. (-6, -6) [proposed, retuned as rip_fl].
    """

    eta_u: float = 2.0  # [proposed]
    half_width: tuple[float, ...] = (2.0, 1.0, 0.5, 0.1)  # [proposed, A.11 clamp]
    poles: tuple[float, ...] = (-6.0, -6.0)  # [proposed, retuned as rip_fl]

    def __post_init__(self) -> None:
        super().__post_init__()
        require("dafc", "eta_u", self.eta_u, positive=False)
        require_four("dafc", "half_width", self.half_width)
        FlPoles.from_params(self.poles, "dafc")

    @classmethod
    def implementation_defaults(cls, **changes) -> "DafcFlParams":
        """The laboratory column (models.md A.9): D_u = 0.2, M_e = 1, eta_u = 1.5."""
        return replace(cls(d_u=0.2, m_e=1.0, eta_u=1.5), **changes)


@dataclass(frozen=True)
class DafcLqrParams(DafcParams):
    """Parameters of rip_dafc_lqr: those of :class:`DafcParams` and

    eta_u : adaptation gain, "smaller" [seed]. 0.2 [proposed, A.9, A.11].
    half_width_fraction : A_u stays within +-fraction |K| of A_u(0) = -K, per entry.
        1.0 [proposed, A.11 clamp].
    q_diag, r : LQR weights of the initialization, as rip_lqr [proposed, A.5].
    """

    eta_u: float = 0.2  # [proposed]
    half_width_fraction: float = 1.0  # [proposed, A.11 clamp]
    q_diag: tuple[float, ...] = (10.0, 1.0, 0.5, 0.1)  # [proposed, A.5]
    r: float = 1.0  # [proposed, A.5]

    def __post_init__(self) -> None:
        super().__post_init__()
        require("dafc", "eta_u", self.eta_u, positive=False)
        require("dafc", "half_width_fraction", self.half_width_fraction, positive=False)

    @classmethod
    def implementation_defaults(cls, **changes) -> "DafcLqrParams":
        """The laboratory column (models.md A.9, A.11): D_u = 0.2, M_e = 1, eta_u = 0.2."""
        return replace(cls(d_u=0.2, m_e=1.0), **changes)


class DirectAdaptiveFuzzy(PendulumController):
    """The DAFC law shared by both variants; subclasses give z_u, u_k and A_u(0).

    Attributes
    ----------
    A_u : list[list[float]]
        The adapted matrix (5 x 4).
    """

    Params = DafcParams

    def reset_law(self) -> None:
        p = self.params
        self.basis = PendulumBasis()
        self.beta0 = p.beta0_fraction * self.prior.a4
        self.eta_u = p.eta_u
        centre = self.initial_row()
        self.A_u = repeated_rows(centre, self.basis.size)
        half = self.box_half_width()
        self._box = ([c - h for c, h in zip(centre, half)], [c + h for c, h in zip(centre, half)])
        self._last = dict(e_s=0.0, u_k=0.0, u_hat=0.0, u_sd=0.0, u_bd=0.0)
        self._diagnostics: dict[str, float] | None = None  # the law's, until balance runs again
        # V's ideal matrix for the prior model, computed once (None: not representable, Phi = 0)
        self._prior_ideal = self.ideal_matrix(self.prior)

    def initial_row(self) -> list[float]:
        """A row of A_u(0)."""
        return [0.0, 0.0, 0.0, 0.0]

    def box_half_width(self) -> tuple[float, ...]:
        """Half-widths of the A_u box, per entry of z_u."""
        return self.params.half_width

    def regressor(self, x: State, sin_x1: float) -> tuple[float, float, float, float]:
        """z_u(x) (``sin_x1`` = sin x1, computed once per tick)."""
        _, x2, _, x4 = x
        return (1.0, sin_x1, x2, x4)

    def known_voltage(self, x: State, sin_x1: float) -> float:
        """u_k(x) (``sin_x1`` = sin x1, computed once per tick)."""
        return 0.0

    def balance(self, x: State) -> float:
        p, prior = self.params, self.prior
        x1, x2, _, x4 = x
        sin_x1 = math.sin(x1)
        z = self.regressor(x, sin_x1)
        xi = self.basis.xi(x1)
        e, e_dot = -x1, -x2
        e_s = e_dot + p.k0 * e
        nu = p.eta * e_s + p.k0 * e_dot
        u_k = self.known_voltage(x, sin_x1)
        u_hat = ts_value(self.A_u, xi, z)
        s = sgn(e_s)
        u_sd = -p.d_u * s
        u_bd = 0.0
        if abs(e_s) >= p.m_e:
            f_alpha = prior.alpha_bound(sin_x1, x2, x4, p.f_alpha_offset)
            u_bd = -((f_alpha + abs(nu)) / self.beta0 + abs(u_k + u_hat)) * s
        self._last = dict(e_s=e_s, u_k=u_k, u_hat=u_hat, u_sd=u_sd, u_bd=u_bd)
        self._diagnostics = None
        if p.adapt:
            self._adapt(xi, z, e_s)
        return u_k + u_hat + u_sd + u_bd

    def _adapt(self, xi: tuple[float, ...], z: tuple[float, ...], e_s: float) -> None:
        """Forward Euler of (22) then the box projection; a step that is not finite is skipped."""
        sigma = self.params.sigma
        if sigma > 0:  # the leakage term -eta_u sigma A_u, on every rule
            shrink = 1.0 - self.period * self.eta_u * sigma
            self.A_u = [[a * shrink for a in row] for row in self.A_u]
        scale = -self.period * self.eta_u * e_s
        if math.isfinite(scale):
            projected_step4(self.A_u, xi, z, scale, *self._box)

    def parameter_matrices(self) -> dict[str, list[list[float]]]:
        """A copy of the adapted matrix, ``{"A_u": ...}``."""
        return {"A_u": [r[:] for r in self.A_u]}

    def lyapunov(self, e_s: float, ideal: list[list[float]] | None, beta: float) -> float:
        """V = e_s^2/(2|beta|) + tr(Phi^T Phi)/(2 eta_u), Phi = A_u - A_u* (models.md A.9).

        Parameters
        ----------
        e_s : float
            The error signal e' + k0 e.
        ideal : list of rows, or None
            A_u*, the matrix whose u_hat is u* - u_k; None where no A_u* represents it
            (the parameter term is then taken as 0: V = e_s^2/(2|beta|)).
        beta : float
            The plant's beta = -a4 (< 0).
        """
        v = 0.5 * e_s * e_s / abs(beta)
        if ideal is not None and self.eta_u > 0:
            v += distance_squared(self.A_u, ideal) / (2.0 * self.eta_u)
        return v

    def ideal_matrix(self, true_model: PendulumPrior) -> list[list[float]] | None:
        """A_u* for a model (3) with constants ``true_model``; the prior's one gives the
        diagnostic V. None here: subclasses where u* - u_k is exactly representable
        override it."""
        return None

    def law_diagnostics(self) -> dict[str, float]:
        """The law's terms, A_u's norm, and V with the prior model's A_u* (computed once at
        reset) as the ideal matrix. Between two balancing ticks nothing of it changes (the
        swing-up), so it is computed once per balancing tick; the caller copies it."""
        if self._diagnostics is None:
            self._diagnostics = self._law_diagnostics()
        return self._diagnostics

    def _law_diagnostics(self) -> dict[str, float]:
        last = self._last
        return {
            "e_s": last["e_s"], "u_k": last["u_k"], "u_hat": last["u_hat"],
            "u_sd": last["u_sd"], "u_bd": last["u_bd"],
            "u_sd_active": 1.0 if last["u_sd"] != 0.0 else 0.0,
            "u_bd_active": 1.0 if last["u_bd"] != 0.0 else 0.0,
            "A_u_norm": frobenius(self.A_u), "beta_hat": self.prior.beta,
            "V": self.lyapunov(last["e_s"], self._prior_ideal, self.prior.beta),
        }


@register_controller("rip_dafc_fl")
class DafcFeedbackLinearizing(DirectAdaptiveFuzzy):
    """DAFC with law (4) as the known controller (models.md A.9, variant 1)."""

    Params = DafcFlParams

    def reset_law(self) -> None:
        self.alpha1, self.alpha2 = FlPoles.from_params(self.params.poles, "dafc").gains
        super().reset_law()

    def known_voltage(self, x: State, sin_x1: float) -> float:
        n = self.prior
        return fl_law(n.a1, n.a2, n.a3, n.a4, self.alpha1, self.alpha2, x[0], sin_x1, x[1], x[3])

    def ideal_matrix(self, true_model: PendulumPrior) -> list[list[float]]:
        """A_u* with u* = (-alpha + nu)/beta of ``true_model`` and u_k of the prior.

        Both are linear in z = [1, sin x1, x2, x4] but for an x1 term; with triangular
        sets that term is exact on [c_1, c_R] as a constant c_i per rule:
        row_i = [q c_i, -a2/beta + a2'/beta', (a1 - eta - k0)/beta - (a1' - alpha1)/beta',
        -a3/beta + a3'/beta'] with q = -eta k0/beta + alpha2/beta' (primes: the prior).
        """
        p, m, n = self.params, true_model, self.prior
        beta, beta_n = m.beta, n.beta
        q = -p.eta * p.k0 / beta + self.alpha2 / beta_n
        tail = [-m.a2 / beta + n.a2 / beta_n,
                (m.a1 - p.eta - p.k0) / beta - (n.a1 - self.alpha1) / beta_n,
                -m.a3 / beta + n.a3 / beta_n]
        return [[q * c] + tail for c in self.basis.partition.centres]


@register_controller("rip_dafc_lqr")
class DafcLqr(DirectAdaptiveFuzzy):
    """DAFC initialized as the LQR (models.md A.9, variant 2, eq. (23)): u_k = 0,
    z_u = x, every row of A_u(0) = -K, so u = -K x at the catch."""

    Params = DafcLqrParams

    def reset_law(self) -> None:
        self.gain, _ = lqr_design(self.prior, self.params.q_diag, self.params.r)
        super().reset_law()

    def initial_row(self) -> list[float]:
        return [-float(k) for k in self.gain]

    def box_half_width(self) -> tuple[float, ...]:
        return tuple(self.params.half_width_fraction * abs(float(k)) for k in self.gain)

    def regressor(self, x: State, sin_x1: float) -> tuple[float, float, float, float]:
        return x
