"""Reference signals y_r(t) with their first two derivatives, built from an experiment file's
``[reference]`` table by ``kind``.

Kinds: ``constant`` (the pendulum's upright, 0 rad), ``steps`` (the ball's 12 then 8 diodes,
models.md C.4), ``exponential`` (the tank's first segment, B.2), ``sine`` (H13's
(π/30) sin t, D.1), and ``piecewise`` (segments of the others in time, the tank's V_r).
A new kind is added by registering a builder in :data:`REFERENCES`.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from afc_hil.registry import Registry, UnknownNameError

#: A reference: t (s) -> (value, rate, accel) in the output's units.
ReferenceFn = Callable[[float], tuple[float, float, float]]

#: Builders by kind: (options mapping) -> ReferenceFn.
REFERENCES: Registry[Callable[[Mapping[str, Any]], ReferenceFn]] = Registry("reference kind")


class ReferenceError(ValueError):
    """A reference table is wrong; the message names the key."""


def build_reference(table: Mapping[str, Any]) -> ReferenceFn:
    """The reference described by ``table`` (``{"kind": ..., ...}``)."""
    kind = table.get("kind")
    if kind is None:
        raise ReferenceError(f"[reference] has no 'kind' (known: {', '.join(REFERENCES.names())})")
    try:
        builder = REFERENCES.get(kind)
    except UnknownNameError as exc:
        raise ReferenceError(f"[reference] {exc}") from None
    return builder({k: v for k, v in table.items() if k != "kind"})


def _number(options: Mapping[str, Any], key: str, default: float | None = None) -> float:
    value = options.get(key, default)
    if value is None:
        raise ReferenceError(f"[reference] needs {key!r}")
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ReferenceError(f"[reference] {key!r} must be a finite number, got {value!r}")
    return float(value)


def _only(options: Mapping[str, Any], kind: str, keys: Sequence[str]) -> None:
    unknown = sorted(set(options) - set(keys))
    if unknown:
        raise ReferenceError(f"[reference] kind {kind!r} has no key {unknown[0]!r} (known: kind, {', '.join(keys)})")


@dataclass(frozen=True)
class Constant:
    """y_r(t) = value."""

    value: float

    def __call__(self, t: float) -> tuple[float, float, float]:
        return (self.value, 0.0, 0.0)


@REFERENCES.register("constant")
def constant(options: Mapping[str, Any]) -> ReferenceFn:
    _only(options, "constant", ("value",))
    return Constant(_number(options, "value"))


@dataclass(frozen=True)
class Steps:
    """y_r(t) = values[i] for times[i] ≤ t < times[i+1] (times[0] = 0); derivatives 0."""

    times: tuple[float, ...]
    values: tuple[float, ...]

    def __call__(self, t: float) -> tuple[float, float, float]:
        i = max(bisect.bisect_right(self.times, t + 1e-12) - 1, 0)
        return (self.values[i], 0.0, 0.0)


@REFERENCES.register("steps")
def steps(options: Mapping[str, Any]) -> ReferenceFn:
    """``times_s = [0, 10]``, ``values = [12, 8]``: models.md C.4 [seed]."""
    _only(options, "steps", ("times_s", "values"))
    times, values = options.get("times_s"), options.get("values")
    if not isinstance(times, list) or not isinstance(values, list) or len(times) != len(values) or not times:
        raise ReferenceError("[reference] 'times_s' and 'values' must be lists of the same non-zero length")
    times_f = tuple(_number({"t": t}, "t") for t in times)
    if times_f[0] != 0.0 or any(b <= a for a, b in zip(times_f, times_f[1:])):
        raise ReferenceError(f"[reference] 'times_s' must start at 0 and increase, got {times}")
    return Steps(times_f, tuple(_number({"v": v}, "v") for v in values))


@dataclass(frozen=True)
class Exponential:
    """y_r = y0 + (y1 − y0)(1 − e^{−(t − t0)/τ}); rate and accel its derivatives (models.md B.2)."""

    initial: float
    final: float
    tau_s: float
    t0_s: float = 0.0

    def __call__(self, t: float) -> tuple[float, float, float]:
        decay = math.exp(-(t - self.t0_s) / self.tau_s)
        span = self.final - self.initial
        return (self.initial + span * (1.0 - decay), span * decay / self.tau_s, -span * decay / self.tau_s**2)


@REFERENCES.register("exponential")
def exponential(options: Mapping[str, Any]) -> ReferenceFn:
    _only(options, "exponential", ("initial", "final", "tau_s", "t0_s"))
    tau = _number(options, "tau_s")
    if tau <= 0:
        raise ReferenceError(f"[reference] 'tau_s' must be > 0, got {tau}")
    return Exponential(_number(options, "initial"), _number(options, "final"), tau, _number(options, "t0_s", 0.0))


@dataclass(frozen=True)
class Sine:
    """y_r = offset + A sin(ω t + φ) (H13: (π/30) sin t, models.md D.1 [seed])."""

    amplitude: float
    omega_rad_s: float
    phase_rad: float = 0.0
    offset: float = 0.0

    def __call__(self, t: float) -> tuple[float, float, float]:
        arg = self.omega_rad_s * t + self.phase_rad
        a, w = self.amplitude, self.omega_rad_s
        return (self.offset + a * math.sin(arg), a * w * math.cos(arg), -a * w * w * math.sin(arg))


@REFERENCES.register("sine")
def sine(options: Mapping[str, Any]) -> ReferenceFn:
    _only(options, "sine", ("amplitude", "omega_rad_s", "phase_rad", "offset"))
    return Sine(_number(options, "amplitude"), _number(options, "omega_rad_s"),
                _number(options, "phase_rad", 0.0), _number(options, "offset", 0.0))


@dataclass(frozen=True)
class Piecewise:
    """Segment i for starts[i] ≤ t < starts[i+1] (each segment sees the absolute time t)."""

    starts: tuple[float, ...]
    segments: tuple[ReferenceFn, ...]

    def __call__(self, t: float) -> tuple[float, float, float]:
        i = max(bisect.bisect_right(self.starts, t + 1e-12) - 1, 0)
        return self.segments[i](t)


@REFERENCES.register("piecewise")
def piecewise(options: Mapping[str, Any]) -> ReferenceFn:
    """``segments = [{from_s = 0, kind = "exponential", ...}, {from_s = 200, kind = "constant", ...}]``.

    The tank's V_r = 3 + 3(1 − e^{−t/40}) gal on [0, 200] s, then 4 gal [proposed] (B.2).
    """
    _only(options, "piecewise", ("segments",))
    segs = options.get("segments")
    if not isinstance(segs, list) or not segs or not all(isinstance(s, Mapping) for s in segs):
        raise ReferenceError("[reference] 'segments' must be a non-empty list of tables")
    starts = tuple(_number(s, "from_s") for s in segs)
    if starts[0] != 0.0 or any(b <= a for a, b in zip(starts, starts[1:])):
        raise ReferenceError(f"[reference] segments' 'from_s' must start at 0 and increase, got {list(starts)}")
    fns = tuple(build_reference({k: v for k, v in s.items() if k != "from_s"}) for s in segs)
    return Piecewise(starts, fns)
