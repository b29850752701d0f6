"""The Python back end's common part: parameters from the variables table, the substep
schedule and the RK4 integrator of docs/architecture.md, written so that a model in Python
gives the same numbers as its C twin in the FMU (same expressions, same order).

A plant's Python model subclasses :class:`PythonPlant` and implements the same functions
as its ``model.c``: ``validate``, ``initialize``, ``parameters_changed``, ``begin_substep``,
``derivatives`` and ``end_substep``, plus ``output_values``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from ..plant import ParameterValues, PlantError, check_parameter_names, integer_value
from ..variables import PlantSpec

#: No state of a bench plant may leave [-STATE_BOUND, STATE_BOUND] (in its SI unit: rad, rad/s,
#: m, m/s, gal): 1e9 is far beyond anything the four plants reach (1.6e8 turns of the pendulum,
#: a million km of beam), so a state beyond it means the run diverged (e.g. a command of 1e300 V
#: into the ideal plant); the step raises PlantError naming the state and the time.
STATE_BOUND = 1e9
#: The most substeps one step may take, as the FMUs' doStep (fmus/framework/framework.c).
MAX_SUBSTEPS_PER_STEP = 1e9
#: An FMI Integer parameter is an Int32.
INT32 = (-(2**31), 2**31 - 1)


class PythonPlant:
    """Base class of the Python emulators (the ``"python"`` back end).

    Attributes
    ----------
    spec : PlantSpec
        The plant's variables table (set by the subclass as a class attribute).
    p : dict
        Current parameter values by name (defaults from the table, then ``reset``'s).
    x : list[float]
        The ODE state, as in the C model's ``x[]``.
    """

    spec: PlantSpec

    def __init__(self) -> None:
        self._input_name = self.spec.input_names[0]
        self._tunable = {v.name for v in self.spec.of("parameter") if v.variability == "tunable"}
        self._integer = {v.name for v in self.spec.variables if v.type == "Integer"}
        self._bounds = {v.name: (v.min, v.max) for v in self.spec.variables if v.min is not None or v.max is not None}
        self.reset()

    # --- the Plant protocol -------------------------------------------------------------
    @property
    def time(self) -> float:
        return self._time

    def reset(self, params: ParameterValues | None = None, x0: Mapping[str, float] | None = None) -> None:
        p = dict(self.spec.parameter_defaults)
        p.update(self._checked(params or {}))
        p.update(self._checked({f"{name}_0": value for name, value in (x0 or {}).items()}))
        self.p = p
        self.u = 0.0
        self._time = 0.0
        self.validate()
        self.initialize()

    def set_parameters(self, params: ParameterValues) -> None:
        checked = self._checked(params)
        fixed = sorted(set(checked) - self._tunable)
        if fixed:
            raise PlantError(f"{self.spec.name}: parameters {fixed} are not tunable; they can only be set at reset")
        old = {k: self.p[k] for k in checked}
        self.p.update(checked)
        try:
            self.validate()
        except PlantError:
            self.p.update(old)
            raise
        self.parameters_changed(sorted(checked))

    def step(self, u: float, dt: float) -> None:
        if not dt > 0:
            raise PlantError(f"{self.spec.name}: communication step must be > 0 s, got {dt!r}")
        if not math.isfinite(u):
            raise PlantError(f"{self.spec.name}: input {self._input_name} is {u!r}")
        h = self.p["substep"]
        if dt / h > MAX_SUBSTEPS_PER_STEP:  # as check_step in fmus/framework/framework.c
            raise PlantError(f"{self.spec.name}: step {dt!r} s would need more than 1e9 substeps of {h!r} s")
        self.u = float(u)
        t0 = self._time
        n = max(1, math.ceil(dt / h - 1e-9))  # as fw_do_step in fmus/framework/framework.c
        try:
            self._substeps(t0, dt, h, n)
        except (ValueError, ArithmeticError) as exc:  # math.sqrt of a diverged state, an overflow
            raise PlantError(f"{self.spec.name}: the integration failed in the step from t = {t0:.6g} s "
                             f"({type(exc).__name__}: {exc}; the run diverged: the input or a parameter is "
                             "beyond what the plant takes)") from None
        self._time = t0 + dt
        self._check_state()

    def _substeps(self, t0: float, dt: float, h: float, n: int) -> None:
        f, begin, end = self.derivatives, self.begin_substep, self.end_substep
        for i in range(n):
            hi = h if i < n - 1 else dt - (n - 1) * h
            ti = t0 + i * h
            begin(ti, hi)
            self.x = rk4(f, ti, self.x, hi)
            end(ti + hi, hi)

    def outputs(self) -> tuple[float, ...]:
        return self.output_values()

    def _check_state(self) -> None:
        """PlantError if a state is NaN or beyond :data:`STATE_BOUND` (the C framework's
        ``FW_STATE_BOUND`` is the same bound, with the same message: fmus/framework/framework.c)."""
        bound = STATE_BOUND
        for i, v in enumerate(self.x):
            if not -bound <= v <= bound:
                raise PlantError(f"{self.spec.name}: state x[{i}] = {v!r} is beyond the bound of {bound:.0e} at "
                                 f"t = {self._time:.6g} s (the run diverged: the input or a parameter is beyond "
                                 "what the plant takes)")

    def close(self) -> None:
        pass

    # --- what a model implements --------------------------------------------------------
    def validate(self) -> None:
        """Raise PlantError for a parameter value the physics refuses (eq. ranges)."""
        if not self.p["substep"] > 0:
            raise PlantError(f"{self.spec.name}: substep must be > 0 s, got {self.p['substep']!r}")

    def initialize(self) -> None:
        """Set ``self.x`` (and any extra state) from the parameters at t = 0."""
        raise NotImplementedError

    def parameters_changed(self, names: Sequence[str]) -> None:
        """Hook: tunable parameters ``names`` changed during a run (and were validated);
        the twin of ``model_parameters_changed``, called by the C framework's ``fw_end_set``."""

    def begin_substep(self, t: float, h: float) -> None:
        """Hook before each substep (draw random inputs)."""

    def derivatives(self, t: float, x: Sequence[float]) -> Sequence[float]:
        """dx/dt at (t, x) with the held input ``self.u``."""
        raise NotImplementedError

    def end_substep(self, t: float, h: float) -> None:
        """Hook after each substep (end stops, impacts); ``t`` is the substep's end."""

    def output_values(self) -> tuple[float, ...]:
        """The outputs in ``spec.output_names`` order, from ``self.x``."""
        raise NotImplementedError

    # --- helpers ----------------------------------------------------------------------------
    def _checked(self, params: ParameterValues) -> dict[str, float | int]:
        check_parameter_names(self.spec, params)  # names first, as the FMU back end
        out: dict[str, float | int] = {}
        for name, value in params.items():
            value = integer_value(self.spec.name, name, value) if name in self._integer else float(value)
            if name in self._integer and not INT32[0] <= value <= INT32[1]:  # the FMUs' Int32
                raise PlantError(f"{self.spec.name}: Integer parameter {name} = {value!r} is outside the Int32 range "
                                 f"[{INT32[0]}, {INT32[1]}]")
            if not math.isfinite(value):  # as the FMUs' check_range: NaN and +-inf
                raise PlantError(f"{self.spec.name}: parameter {name} = {value!r} is not a finite number")
            lo, hi = self._bounds.get(name, (None, None))
            if (lo is not None and value < lo) or (hi is not None and value > hi):
                raise PlantError(f"{self.spec.name}: parameter {name} = {value!r} is outside [{lo}, {hi}]")
            out[name] = value
        return out


def rk4(f, t: float, x: Sequence[float], h: float) -> list[float]:
    """One classic Runge–Kutta step, written exactly as the C framework's (docs/architecture.md).

    x(t + h) = x + h/6 (k1 + 2 k2 + 2 k3 + k4),
    k1 = f(t, x), k2 = f(t + h/2, x + h/2 k1), k3 = f(t + h/2, x + h/2 k2), k4 = f(t + h, x + h k3).
    """
    h2 = 0.5 * h
    k1 = f(t, x)
    k2 = f(t + h2, [xi + h2 * ki for xi, ki in zip(x, k1)])
    k3 = f(t + h2, [xi + h2 * ki for xi, ki in zip(x, k2)])
    k4 = f(t + h, [xi + h * ki for xi, ki in zip(x, k3)])
    h6 = h / 6.0
    return [xi + h6 * (a + 2.0 * b + 2.0 * c + d) for xi, a, b, c, d in zip(x, k1, k2, k3, k4)]
