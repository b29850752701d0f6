"""rip_iafc and rip_iafc_known: indirect adaptive fuzzy control, eqs. (8)-(20) of [P97]
(models.md A.8), Spooner and Passino's law modified for beta < 0.

Both designs estimate y'' = alpha(x) + beta(x) u with Takagi-Sugeno systems on five rules
(15) on x1 and the regressor z = [1, sin x1, x2, x4]^T::

    alpha_hat = alpha_k + z^T A_alpha^T xi,   beta_hat = beta_k + z^T A_beta^T xi   (13)-(14)
    design 1 (rip_iafc):       alpha_k = beta_k = 0, rows of A(0) = the prior model (16)
    design 2 (rip_iafc_known): alpha_k, beta_k = the prior model (19)-(20), A(0) = 0

Errors (y_m = 0): e = -x1, e_s = e' + k0 e, ebar_s' = k0 e', nu = eta e_s + k0 e'.
Control law (17), u = u_ce + u_sd + u_bd::

    u_ce = (-alpha_hat + nu) / beta_hat
    u_sd = -((W_alpha + W_beta |u_ce|) / beta0) sgn(e_s)
    u_bd = -((F_alpha + F_beta |u_ce| + |ebar_s'|) / beta0) sgn(e_s)   if |e_s| >= M_e, else 0
    F_alpha = a2 |sin x1| + a1 |x2| + a3 |x4| + F_0,   F_beta = 1.5 a4

Adaptation (18), with e_s' = -eta e_s + (alpha_hat - alpha) + (beta_hat - beta) u_ce
- beta (u_sd + u_bd), so that V = e_s^2/2 + tr(Phi_a^T Phi_a)/(2 eta_a)
+ tr(Phi_b^T Phi_b)/(2 eta_b) has V' <= -eta e_s^2 when the rules represent alpha, beta::

    A_alpha' = -eta_alpha xi z^T e_s,      A_beta' = -eta_beta xi z^T e_s u_ce

integrated by forward Euler once per tick (A[k+1] = A[k] + Ts A'[k]) and then projected:
the constant column of the total beta rows in [-beta1, -beta0], its other entries within
+-0.1 a4, A_alpha inside a box about the prior model (A.11: the x4 entry of z makes the
effective gain grow as x4^2 with a turning base; projection onto a box that holds the true
parameters keeps V' <= 0). Should beta_hat still exceed -beta0 at some x (the x4 entry), the
law uses min(beta_hat, -beta0): beta_hat <= -beta0 at every tick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from ..base import ConfigError, register_controller
from ..compiled import compiled_kernel
from ..scalar import sgn
from .adaptive import (
    PendulumBasis,
    distance_squared,
    frobenius_and_distance,
    projected_step4,
    repeated_rows,
    require,
    require_four,
    ts_values,
)
from .prior import PendulumPrior
from .supervisor import PendulumController, State, SupervisorParams


@dataclass(frozen=True)
class IafcParams:
    """Parameters of rip_iafc and rip_iafc_known (models.md A.8, A.11); defaults are the
    simulation column, :meth:`implementation_defaults` the laboratory one.

    k0, eta : error poles at -k0, -eta, 1/s. 6, 6 [proposed].
    w_alpha, w_beta : sliding-term gains W_alpha, W_beta. 0.1, 0.1 [proposed] (lab 2, 2).
    m_e : bounding-term threshold M_e on |e_s|, rad/s. 0.5 [proposed] (lab 1.0).
    eta_alpha, eta_beta : adaptation gains. 5, 0.5 [proposed] (lab 2.5, 0.25, A.11).
    beta0_fraction, beta1_fraction : beta0 = 0.5 a4, beta1 = 2 a4 [proposed].
    f_alpha_offset : F_0 of F_alpha, rad/s^2. 5 [proposed].
    f_beta_fraction : F_beta = 1.5 a4 [proposed].
    beta_other_fraction : non-constant entries of A_beta within +-0.1 a4 [proposed].
    alpha_half_width : half-widths of the A_alpha box about the prior row, per entry of z
        (rad/s^2, rad/s^2, 1/s, 1/s). (10, 30, 2, 5) [proposed, A.11 clamp].
    adapt : False freezes the fuzzy systems at their initial values.
    """

    k0: float = 6.0  # [proposed]
    eta: float = 6.0  # [proposed]
    w_alpha: float = 0.1  # [proposed]
    w_beta: float = 0.1  # [proposed]
    m_e: float = 0.5  # [proposed]
    eta_alpha: float = 5.0  # [proposed]
    eta_beta: float = 0.5  # [proposed]
    beta0_fraction: float = 0.5  # [proposed]
    beta1_fraction: float = 2.0  # [proposed]
    f_alpha_offset: float = 5.0  # [proposed]
    f_beta_fraction: float = 1.5  # [proposed]
    beta_other_fraction: float = 0.1  # [proposed]
    alpha_half_width: tuple[float, ...] = (10.0, 30.0, 2.0, 5.0)  # [proposed, A.11 clamp]
    adapt: bool = True
    prior: PendulumPrior = field(default_factory=PendulumPrior)
    supervisor: SupervisorParams = field(default_factory=SupervisorParams)

    def __post_init__(self) -> None:
        for name in ("k0", "eta", "m_e", "f_beta_fraction"):
            require("iafc", name, getattr(self, name), positive=True)
        for name in ("w_alpha", "w_beta", "eta_alpha", "eta_beta", "f_alpha_offset", "beta_other_fraction"):
            require("iafc", name, getattr(self, name), positive=False)
        if not (0 < self.beta0_fraction < 1 < self.beta1_fraction):
            raise ConfigError("iafc needs 0 < beta0_fraction < 1 < beta1_fraction, got "
                             f"{self.beta0_fraction!r}, {self.beta1_fraction!r}")
        require_four("iafc", "alpha_half_width", self.alpha_half_width)

    @classmethod
    def implementation_defaults(cls, **changes) -> "IafcParams":
        """The laboratory column (models.md A.8, A.11): W = 2, M_e = 1, eta_a = 2.5, eta_b = 0.25."""
        lab = cls(w_alpha=2.0, w_beta=2.0, m_e=1.0, eta_alpha=2.5, eta_beta=0.25)
        return replace(lab, **changes)


def model_rows(prior: PendulumPrior) -> tuple[list[float], list[float]]:
    """The rows of model (3) in z = [1, sin x1, x2, x4]: alpha = z.[0, a2, -a1, a3],
    beta = z.[-a4, 0, 0, 0] (eqs. (9)-(10), (16) of [P97])."""
    return [0.0, prior.a2, -prior.a1, prior.a3], [-prior.a4, 0.0, 0.0, 0.0]


class IndirectAdaptiveFuzzy(PendulumController):
    """The IAFC law shared by designs 1 and 2; ``uses_known_part`` selects the design.

    Attributes
    ----------
    A_alpha, A_beta : list[list[float]]
        The adapted matrices (5 x 4): the whole estimate in design 1, the unknown part in
        design 2 (on the compiled path a copy of the kernel's arrays).
    known_alpha_row, known_beta_row : list[float]
        alpha_k, beta_k as rows in z (zeros in design 1).

    With ``AFC_HIL_COMPILED=1`` (:mod:`afc_hil.controllers.compiled`) the balancing tick runs in
    :func:`~.iafc_compiled.balance_tick`, the same law compiled, the same numbers.
    """

    Params = IafcParams
    uses_known_part = False

    @property
    def A_alpha(self) -> list[list[float]]:
        return self._A_alpha if self._kernel is None else self._kernel[0][0].tolist()

    @property
    def A_beta(self) -> list[list[float]]:
        return self._A_beta if self._kernel is None else self._kernel[0][1].tolist()

    def reset_law(self) -> None:
        p, prior = self.params, self.prior
        self.basis = PendulumBasis()
        alpha_row, beta_row = model_rows(prior)
        zero = [0.0] * 4
        self.known_alpha_row = alpha_row if self.uses_known_part else zero
        self.known_beta_row = beta_row if self.uses_known_part else zero
        rules = self.basis.size
        centre = [m - k for m, k in zip(alpha_row, self.known_alpha_row)]
        self._kernel = None  # the compiled path's arrays, set at the end (A is read from them then)
        self._A_alpha = repeated_rows(centre, rules)
        self._A_beta = repeated_rows([m - k for m, k in zip(beta_row, self.known_beta_row)], rules)
        self.beta0 = p.beta0_fraction * prior.a4
        self._alpha_box = ([c - h for c, h in zip(centre, p.alpha_half_width)],
                           [c + h for c, h in zip(centre, p.alpha_half_width)])
        other = p.beta_other_fraction * prior.a4
        k0 = self.known_beta_row[0]
        self._beta_box = ([-p.beta1_fraction * prior.a4 - k0, -other, -other, -other],
                          [-self.beta0 - k0, other, other, other])
        self._last = {"e_s": 0.0, "beta_hat": -prior.a4, "u_ce": 0.0, "u_sd": 0.0, "u_bd": 0.0}  # the last balancing tick's
        self._prior_stars = self._stars(alpha_row, beta_row)  # V's ideal rows: the prior model
        self._constants = _LawConstants.of(p, prior, self.beta0, self.period)
        self._row: tuple[float, ...] | None = None  # the law's diagnostics, until balance runs again
        self._compiled = compiled_kernel("rotary_pendulum.iafc_compiled")
        if self._compiled is not None:
            self._row = self._law_row()  # the initial ones, from the lists
            rows = [self.known_alpha_row, self.known_beta_row, *self._alpha_box, *self._beta_box,
                    *(star[0] for star in self._prior_stars)]
            self._kernel = self._compiled.pack(self._A_alpha, self._A_beta, rows, self.basis.partition.centres,
                                               self._constants.kernel_values(prior))

    def balance(self, x: State) -> float:
        if self._kernel is not None:
            return self._balance_compiled(x)
        c = self._constants
        x1, x2, _, x4 = x
        sin_x1 = math.sin(x1)
        z = (1.0, sin_x1, x2, x4)
        xi = self.basis.xi(x1)
        e, e_dot = -x1, -x2
        e_s = e_dot + c.k0 * e
        ebar_s_dot = c.k0 * e_dot
        nu = c.eta * e_s + ebar_s_dot
        ts_alpha, ts_beta = ts_values(self._A_alpha, self._A_beta, xi, z)
        alpha_hat = _dot(self.known_alpha_row, z) + ts_alpha
        beta_hat = min(_dot(self.known_beta_row, z) + ts_beta, c.minus_beta0)
        u_ce = (-alpha_hat + nu) / beta_hat
        s = sgn(e_s)
        u_sd = -((c.w_alpha + c.w_beta * abs(u_ce)) / c.beta0) * s
        u_bd = 0.0
        if abs(e_s) >= c.m_e:
            f_alpha = self.prior.alpha_bound(sin_x1, x2, x4, c.f_alpha_offset)
            u_bd = -((f_alpha + c.f_beta * abs(u_ce) + abs(ebar_s_dot)) / c.beta0) * s
        self._last = {"e_s": e_s, "beta_hat": beta_hat, "u_ce": u_ce, "u_sd": u_sd, "u_bd": u_bd}
        self._row = None
        if c.adapt:
            self._adapt(xi, z, e_s, u_ce)
        return u_ce + u_sd + u_bd

    def _adapt(self, xi: tuple[float, ...], z: tuple[float, ...], e_s: float, u_ce: float) -> None:
        """Forward Euler of (18) then the projection; a step that is not finite is skipped."""
        c = self._constants
        scale_alpha = c.minus_ts_eta_alpha * e_s
        scale_beta = c.minus_ts_eta_beta * e_s * u_ce
        if math.isfinite(scale_alpha) and math.isfinite(scale_beta):
            projected_step4(self._A_alpha, xi, z, scale_alpha, *self._alpha_box)
            projected_step4(self._A_beta, xi, z, scale_beta, *self._beta_box)

    def _balance_compiled(self, x: State) -> float:
        """:meth:`balance` and :meth:`_law_row` in one call of the compiled kernel."""
        x1, x2, _, x4 = x
        if not math.isfinite(x1):
            self.basis.xi(x1)  # the Python path's error for a NaN angle
        u, e_s, beta_hat, u_ce, u_sd, u_bd, norm_a, norm_b, v = self._compiled.balance_tick(
            x1, x2, x4, math.sin(x1), *self._kernel)
        self._row = (e_s, beta_hat, u_ce, u_sd, u_bd, 1.0 if u_sd != 0.0 else 0.0, 1.0 if u_bd != 0.0 else 0.0,
                     norm_a, norm_b, v)  # (the Python path's _last is only for its _law_row)
        return u

    def parameter_matrices(self) -> dict[str, list[list[float]]]:
        """Copies of the adapted matrices, ``{"A_alpha": ..., "A_beta": ...}``."""
        return {"A_alpha": [r[:] for r in self.A_alpha], "A_beta": [r[:] for r in self.A_beta]}

    def lyapunov(self, e_s: float, alpha_row: list[float], beta_row: list[float]) -> float:
        """V = e_s^2/2 + tr(Phi_a^T Phi_a)/(2 eta_a) + tr(Phi_b^T Phi_b)/(2 eta_b) (models.md A.8).

        Parameters
        ----------
        e_s : float
            The error signal e' + k0 e.
        alpha_row, beta_row : list[float]
            The ideal rows in z of the whole alpha and beta (every rule the same, as
            model (3) is exactly representable); the known part is subtracted here.
        """
        return self._lyapunov(e_s, *self._stars(alpha_row, beta_row))

    def _stars(self, alpha_row: list[float], beta_row: list[float]) -> tuple[list[list[float]], list[list[float]]]:
        """A_alpha*, A_beta*: the ideal rows less the known part, one per rule."""
        star_a = [[a - k for a, k in zip(alpha_row, self.known_alpha_row)]] * self.basis.size
        star_b = [[b - k for b, k in zip(beta_row, self.known_beta_row)]] * self.basis.size
        return star_a, star_b

    def _lyapunov(self, e_s: float, star_a: list[list[float]], star_b: list[list[float]]) -> float:
        """V of :meth:`lyapunov` with Phi_a = A_alpha - star_a, Phi_b = A_beta - star_b."""
        p = self.params
        v = 0.5 * e_s * e_s
        if p.eta_alpha > 0:
            v += distance_squared(self.A_alpha, star_a) / (2.0 * p.eta_alpha)
        if p.eta_beta > 0:
            v += distance_squared(self.A_beta, star_b) / (2.0 * p.eta_beta)
        return v

    def law_diagnostics(self) -> dict[str, float]:
        """The law's terms, the matrices' norms, and V with the prior model's rows as the
        ideal ones (computed once at reset), keyed by :data:`LAW_DIAGNOSTICS`."""
        return dict(zip(LAW_DIAGNOSTICS, self.law_diagnostics_row()))

    def law_diagnostics_row(self) -> tuple[float, ...]:
        """:meth:`law_diagnostics`' values. Between two balancing ticks nothing of them changes
        (the swing-up), so they are computed once per balancing tick (by the compiled kernel
        with the tick itself)."""
        if self._row is None:
            self._row = self._law_row()
        return self._row

    def _law_row(self) -> tuple[float, ...]:
        """:meth:`law_diagnostics_row` computed: ||A||_F and V's distances in one pass per matrix
        (:func:`~.adaptive.frobenius_and_distance`, the same sums as :meth:`_lyapunov`'s)."""
        last = self._last
        e_s, u_sd, u_bd = last["e_s"], last["u_sd"], last["u_bd"]
        c = self._constants
        star_a, star_b = self._prior_stars
        norm_a, distance_a = frobenius_and_distance(self._A_alpha, star_a[0])
        norm_b, distance_b = frobenius_and_distance(self._A_beta, star_b[0])
        v = 0.5 * e_s * e_s
        if c.eta_alpha > 0:
            v += distance_a / c.two_eta_alpha
        if c.eta_beta > 0:
            v += distance_b / c.two_eta_beta
        return (e_s, last["beta_hat"], last["u_ce"], u_sd, u_bd, 1.0 if u_sd != 0.0 else 0.0,
                1.0 if u_bd != 0.0 else 0.0, norm_a, norm_b, v)


#: The keys of :meth:`IndirectAdaptiveFuzzy.law_diagnostics`, in order.
LAW_DIAGNOSTICS = ("e_s", "beta_hat", "u_ce", "u_sd", "u_bd", "u_sd_active", "u_bd_active", "A_alpha_norm",
                   "A_beta_norm", "V")


@dataclass(frozen=True)
class _LawConstants:
    """The law's parameters and the products of them it uses every tick, derived once per
    reset (each product formed as the law writes it, so the numbers are the same)."""

    k0: float
    eta: float
    w_alpha: float
    w_beta: float
    m_e: float
    beta0: float
    minus_beta0: float
    f_alpha_offset: float
    f_beta: float  # F_beta = f_beta_fraction a4
    adapt: bool
    minus_ts_eta_alpha: float  # -Ts eta_alpha (the Euler step of (18) is this times e_s)
    minus_ts_eta_beta: float  # -Ts eta_beta (times e_s u_ce)
    eta_alpha: float
    eta_beta: float
    two_eta_alpha: float  # 2 eta_alpha, V's divisor
    two_eta_beta: float

    @classmethod
    def of(cls, p: IafcParams, prior: PendulumPrior, beta0: float, period: float) -> "_LawConstants":
        return cls(p.k0, p.eta, p.w_alpha, p.w_beta, p.m_e, beta0, -beta0, p.f_alpha_offset,
                   p.f_beta_fraction * prior.a4, p.adapt, -period * p.eta_alpha, -period * p.eta_beta,
                   p.eta_alpha, p.eta_beta, 2.0 * p.eta_alpha, 2.0 * p.eta_beta)

    def kernel_values(self, prior: PendulumPrior) -> list[float]:
        """The values of :data:`~.iafc_compiled.CONSTANTS`, in its order (the compiled path's ``k``)."""
        return [self.k0, self.eta, self.w_alpha, self.w_beta, self.m_e, self.beta0, self.minus_beta0,
                self.f_alpha_offset, self.f_beta, 1.0 if self.adapt else 0.0, self.minus_ts_eta_alpha,
                self.minus_ts_eta_beta, self.eta_alpha, self.eta_beta, self.two_eta_alpha, self.two_eta_beta,
                prior.a1, prior.a2, prior.a3, 2.0]


def _dot(row: list[float], z: tuple[float, ...]) -> float:
    return row[0] * z[0] + row[1] * z[1] + row[2] * z[2] + row[3] * z[3]


@register_controller("rip_iafc")
class IafcDesign1(IndirectAdaptiveFuzzy):
    """IAFC design 1 (no plant knowledge, models.md A.8): alpha_k = beta_k = 0."""

    uses_known_part = False


@register_controller("rip_iafc_known")
class IafcDesign2(IndirectAdaptiveFuzzy):
    """IAFC design 2 (models.md A.8, eqs. (19)-(20)): the prior model as the known part."""

    uses_known_part = True
