"""Performance metrics of a recorded session (live or read back from MCAP): docs/metrics.md.

Every metric is computed from the channels of design.md: ``/reference`` (``value``, ``y``,
``error = value − y``), ``/control`` (``u``, ``u_applied``, ``mode``) and ``/plant/state``,
with the actuator limits ``u_min``/``u_max`` and the settling band's rule from the metadata
(``settling_band_fraction`` of each step's size, or an absolute ``settling_band``).

The *window* is where error and input metrics count: from ``t_w`` (0 s, or what a plant's
profile's metrics say: for the rotary pendulum 1 s after the catch) to the end of the run.
Integrals are trapezoidal over the ticks. A metric that does not exist for a run (no step,
never saturated, never settled) is NaN; ``metrics_json`` writes it as ``null``.

A plant adds its own metrics in its profile (``afc_hil/profiles/<snake_name>.py``,
``PROFILE.metrics``: a :class:`PlantMetrics`), read by name at run time through
``PLANT_METRICS``; nothing here tests a plant's name.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from afc_hil.profiles import ProfileField
from afc_hil.sessions.data import SessionData

#: Fraction of a step segment at its end over which the steady-state error is averaged.
STEADY_STATE_FRACTION = 0.1
#: Per-step metrics are written for at most this many step segments (the aggregates cover all).
MAX_STEPS_REPORTED = 10

#: Units of the metrics every plant has, as templates over the session's units: ``{out}`` the
#: output's (the reference's units: rad, gal, diode), ``{in}`` the input's (V, N, rad),
#: ``{out2}``/``{in2}`` their squares; "" = no unit. A per-step metric ``<name>_step<i>``
#: has ``<name>``'s unit. A plant's own metrics name theirs in its ``units`` (its profile's metrics).
METRIC_UNITS: dict[str, str] = {
    "window_start": "s", "iae": "{out}·s", "ise": "{out2}·s", "rms_error": "{out}", "max_abs_error": "{out}",
    "settling_time": "s", "overshoot": "of step", "steady_state_error": "{out}", "steps": "",
    "settling_band": "{out}", "step_at": "s", "control_energy": "{in2}·s", "max_abs_u": "{in}", "mean_u": "{in}",
    "input_total_variation": "{in}", "saturated_fraction": "of ticks", "time_to_first_saturation": "s",
    "all_finite": "",
}


class MetricsError(ValueError):
    """The session lacks what a metric needs; the message names the channel, field or key."""


class PlantMetrics(Protocol):
    """Per-plant metrics: where the window starts, and the plant's extra metrics."""

    def window_start(self, data: SessionData) -> float:
        """Experiment time (s) from which error and input metrics count."""

    def extras(self, data: SessionData, t_window: float) -> dict[str, float]:
        """The plant's own metrics (names documented in docs/metrics.md)."""

    #: Unit templates of the extras (as ``METRIC_UNITS``; ``{<variable>}`` is that variable's
    #: unit in the plant's variables table, e.g. ``{base_rate}`` = rad/s).
    units: dict[str, str]


#: Per-plant metrics by plant (FMU) name: each plant's profile's ``metrics`` (afc_hil.profiles).
PLANT_METRICS = ProfileField("plant metrics", "metrics")


@dataclass(frozen=True)
class Window:
    """The ticks where error and input metrics count: ``t >= t_start``."""

    t: np.ndarray
    mask: np.ndarray
    t_start: float

    @classmethod
    def of(cls, t: np.ndarray, t_start: float) -> "Window":
        mask = t >= t_start - 1e-12
        if not mask.any():
            raise MetricsError(f"the metrics window starts at {t_start} s, after the run's last tick ({t[-1]} s)")
        return cls(t, mask, t_start)


# ----------------------------------------------------------------------------- helpers


def _field(data: SessionData, channel: str, name: str) -> np.ndarray:
    cols = data.channel(channel)
    if name not in cols:
        raise MetricsError(f"channel {channel!r} has no field {name!r} (has: {sorted(cols)})")
    return cols[name]


def _meta_float(metadata: dict[str, str], key: str, default: float | None = None) -> float:
    text = metadata.get(key)
    if text is None:
        if default is None:
            raise MetricsError(f"session metadata has no {key!r}")
        return default
    try:
        return float(text)
    except ValueError:
        raise MetricsError(f"session metadata {key!r} = {text!r} is not a number") from None


def integral(t: np.ndarray, f: np.ndarray) -> float:
    """Trapezoidal ∫ f dt over the samples (0 for fewer than two)."""
    return float(np.trapezoid(f, t)) if len(t) > 1 else 0.0


def wrap_angle(angle_rad: np.ndarray) -> np.ndarray:
    """Angle wrapped to (−π, π]: the pendulum's distance from upright (models.md A.3)."""
    return np.pi - np.mod(np.pi - np.asarray(angle_rad, dtype=float), 2.0 * np.pi)


def final_stretch(t: np.ndarray, stretch_s: float) -> np.ndarray:
    """The ticks of the run's last ``stretch_s`` seconds: t ≥ t_last − stretch_s (a mask)."""
    return t >= t[-1] - stretch_s - 1e-12


def ls_slope(t: np.ndarray, y: np.ndarray) -> float:
    """Least-squares slope of y(t): Σ(t − t̄)(y − ȳ) / Σ(t − t̄)²."""
    if len(t) < 2:
        return math.nan
    dt = t - t.mean()
    return float(np.dot(dt, y - y.mean()) / np.dot(dt, dt))


# ----------------------------------------------------------------------------- error metrics


def error_metrics(t: np.ndarray, e: np.ndarray) -> dict[str, float]:
    """Integral and peak error over the window's samples.

    ``iae = ∫|e| dt``, ``ise = ∫e² dt``, ``rms_error = sqrt(ise / T)`` (T the window's
    length), ``max_abs_error = max |e|``.
    """
    ise = integral(t, e * e)
    length = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    return {
        "iae": integral(t, np.abs(e)),
        "ise": ise,
        "rms_error": math.sqrt(ise / length) if length > 0 else float(abs(e[0])),
        "max_abs_error": float(np.max(np.abs(e))),
    }


def step_starts(value: np.ndarray, rate: np.ndarray, dt: float, k_start: int,
                accel: np.ndarray | None = None) -> list[int]:
    """Tick indices where the reference's step segments start: ``k_start``, then every jump after it.

    A jump is a change between ticks that the reference's own motion does not explain:
    ``|Δr| > 1e-9 (1 + |r|) + 10 (|ṙ| dt + |r̈| dt²)`` (Taylor: Δr = ṙ dt + r̈ dt²/2 + …; the
    r̈ term keeps a sine's extremum, where ṙ = 0, from reading as a jump). A smooth reference
    (the tank's exponential rise, the cart-pole's sine) has no jump inside it, so it is one
    segment.
    """
    dv = np.abs(np.diff(value[k_start:]))
    motion = np.abs(rate[k_start + 1:]) * dt
    if accel is not None:
        motion = motion + np.abs(accel[k_start + 1:]) * dt * dt
    allowed = 1e-9 * (1.0 + np.abs(value[k_start + 1:])) + 10.0 * motion
    return [k_start] + [k_start + int(j) + 1 for j in np.nonzero(dv > allowed)[0]]


@dataclass(frozen=True)
class BandRule:
    """The settling band's rule, from the session metadata (docs/metrics.md "Settling band").

    Exactly one of the two is set:

    * ``fraction``: the band of step segment i is ``fraction · S_i``, S_i the size of its step
      (:func:`step_size`): ``settling_band_fraction`` in the metadata (2 % for every plant but
      the ball, design.md's metrics contract);
    * ``absolute``: one half-width for every step, in the output's units: ``settling_band``
      (one photodiode for the ball and beam; a file's ``[reference] settling_band``; and every
      session written before the band was per step).
    """

    fraction: float | None = None
    absolute: float | None = None

    @classmethod
    def of(cls, metadata: dict[str, str]) -> "BandRule":
        """The rule of a session; MetricsError names a missing, non-numeric or out-of-range key."""
        if "settling_band_fraction" in metadata:
            fraction = _meta_float(metadata, "settling_band_fraction")
            if not 0.0 < fraction < 1.0:
                raise MetricsError(f"session metadata 'settling_band_fraction' = {fraction!r} is not in (0, 1)")
            return cls(fraction=fraction)
        if "settling_band" in metadata:
            band = _meta_float(metadata, "settling_band")
            if not (band > 0.0 and math.isfinite(band)):
                raise MetricsError(f"session metadata 'settling_band' = {band!r} is not a finite number > 0")
            return cls(absolute=band)
        raise MetricsError("session metadata has neither 'settling_band_fraction' nor 'settling_band'")

    def band(self, step_size: float) -> float:
        """Half-width of the band of a step of size ``step_size`` (output units)."""
        return self.absolute if self.absolute is not None else self.fraction * step_size


def step_size(value: np.ndarray, k0: int, k1: int | None, previous_level: float) -> float:
    """S = max − min of {previous level} ∪ {r_k : k in [k0, k1)}: the size of a segment's step.

    For a constant segment this is |r_i − r_{i−1}|, the reference's jump; for a smooth one
    (the tank's rise) the span it covers from where the previous segment left the reference.
    The first segment's previous level is the output at the run's first tick, y(0): the
    pendulum's step is from hanging (π) to upright (0), whatever tick the window starts at.
    """
    seg = value[k0:k1]
    return float(max(seg.max(), previous_level) - min(seg.min(), previous_level))


def step_metrics(t: np.ndarray, value: np.ndarray, y: np.ndarray, k_step: int, band: float, *,
                 k_end: int | None = None) -> dict[str, float]:
    """Settling time, overshoot and steady-state error of the step segment [k_step, k_end).

    With e = r − y and the step Δ = r(t_s) − y(t_s) at t_s = t[k_step], over the segment's
    ticks (to ``k_end``, exclusive; the run's end if None):

    * ``settling_time`` = t_k − t_s for the first tick k ≥ k_step such that |e(t_j)| ≤ band
      for every later tick j of the segment (NaN if its last tick is outside the band; 0 if
      no tick is);
    * ``overshoot`` = max(0, max (y − r) sgn Δ) / |Δ|, a fraction of the step (NaN if
      |Δ| ≤ band: no step to overshoot, e.g. a reference that starts at the output);
    * ``steady_state_error`` = |mean e| over the last ``STEADY_STATE_FRACTION`` (10 %) of the
      segment's span [t_s, t_last].
    """
    e = value[k_step:k_end] - y[k_step:k_end]
    ts = t[k_step:k_end]
    outside = np.nonzero(np.abs(e) > band)[0]
    if len(outside) == 0:
        settling = 0.0
    elif outside[-1] == len(e) - 1:
        settling = math.nan
    else:
        settling = float(ts[outside[-1] + 1] - ts[0])
    delta = float(e[0])
    overshoot = math.nan
    if abs(delta) > band:
        overshoot = max(0.0, float(np.max(-e * math.copysign(1.0, delta)))) / abs(delta)
    tail = ts >= ts[-1] - STEADY_STATE_FRACTION * (ts[-1] - ts[0]) - 1e-12
    return {"settling_time": settling, "overshoot": overshoot, "steady_state_error": float(abs(e[tail].mean()))}


def _worst(values: list[float], nan_is_never: bool) -> float:
    """The largest value; NaN if ``nan_is_never`` and one is NaN ("never"), else NaN only if all are."""
    if nan_is_never and any(math.isnan(v) for v in values):
        return math.nan
    finite = [v for v in values if not math.isnan(v)]
    return max(finite) if finite else math.nan


def segment_bands(value: np.ndarray, starts: list[int], y0: float, rule: BandRule) -> list[float]:
    """The band of each segment: ``rule.band(S_i)``, S_i of :func:`step_size` (the previous level
    of segment i > 1 is the reference at the last tick of segment i − 1, of segment 1 ``y0``)."""
    ends = starts[1:] + [None]
    previous = [y0] + [float(value[k - 1]) for k in starts[1:]]
    return [rule.band(step_size(value, k0, k1, p)) for k0, k1, p in zip(starts, ends, previous)]


def segmented_step_metrics(t: np.ndarray, value: np.ndarray, rate: np.ndarray, y: np.ndarray, dt: float,
                           k_start: int, rule: BandRule | float, accel: np.ndarray | None = None) -> dict[str, float]:
    """:func:`step_metrics` of every step segment of the reference from ``k_start`` on, and the worst.

    Segments are those of :func:`step_starts` (the first starts at ``k_start``, so a reference
    that differs from the output there is a step); segment i is judged in its own band
    b_i (:func:`segment_bands`: 2 % of its step's size, or the absolute band; a bare float
    ``rule`` is an absolute band). For segment i (1-based) the result holds ``step<i>_at``
    (t_s, s), ``settling_band_step<i>`` (b_i), ``settling_time_step<i>``, ``overshoot_step<i>``
    and ``steady_state_error_step<i>`` (first ``MAX_STEPS_REPORTED`` segments), ``steps``
    (their number), and the aggregates of the metrics contract over all segments:
    ``overshoot`` = the largest overshoot (NaN if no segment is a step),
    ``settling_time`` = the largest settling time (NaN, "never", if any segment never settles),
    ``steady_state_error`` = the largest steady error.
    """
    rule = rule if isinstance(rule, BandRule) else BandRule(absolute=float(rule))
    starts = step_starts(value, rate, dt, k_start, accel)
    bands = segment_bands(value, starts, float(y[0]), rule)
    per_step = [step_metrics(t, value, y, k0, b, k_end=k1) for k0, k1, b in zip(starts, starts[1:] + [None], bands)]
    out: dict[str, float] = {"steps": float(len(starts))}
    for i, (k0, b, m) in enumerate(zip(starts[:MAX_STEPS_REPORTED], bands, per_step), start=1):
        out[f"step{i}_at"] = float(t[k0])
        out[f"settling_band_step{i}"] = b
        out.update({f"{name}_step{i}": v for name, v in m.items()})
    for name in ("settling_time", "overshoot", "steady_state_error"):
        out[name] = _worst([m[name] for m in per_step], nan_is_never=name == "settling_time")
    return out


# ----------------------------------------------------------------------------- input metrics


def input_metrics(t: np.ndarray, u: np.ndarray, u_min: float, u_max: float) -> dict[str, float]:
    """Input effort and saturation over the window, from the applied input u.

    ``control_energy = ∫u² dt``; ``max_abs_u = max |u|``; ``mean_u = ∫u dt / T``;
    ``input_total_variation = Σ|u_k − u_{k−1}|``; ``saturated_fraction`` = fraction of
    ticks with u ≥ u_max − tol or u ≤ u_min + tol (tol = 1e-6 (u_max − u_min), 0 when a
    limit is infinite); ``time_to_first_saturation`` = experiment time (s, from t = 0) of the
    first such tick in the window (NaN if none).
    """
    length = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    tol = 1e-6 * (u_max - u_min) if math.isfinite(u_max - u_min) else 0.0
    saturated = (u >= u_max - tol) | (u <= u_min + tol)
    first = np.nonzero(saturated)[0]
    return {
        "control_energy": integral(t, u * u),
        "max_abs_u": float(np.max(np.abs(u))),
        "mean_u": integral(t, u) / length if length > 0 else float(u[0]),
        "input_total_variation": float(np.sum(np.abs(np.diff(u)))),
        "saturated_fraction": float(saturated.mean()),
        "time_to_first_saturation": float(t[first[0]]) if len(first) else math.nan,
    }


#: Channels of the bench's own timing, not of the plant or the controller: ``all_finite`` skips
#: them. The rig's ``/timing`` ``command_latency_us`` is NaN on a tick without a command by
#: design (there is no latency to give), which says nothing about the loop's signals.
TIMING_CHANNELS = frozenset({"/timing", "/controller/timing"})


def all_finite(data: SessionData) -> float:
    """1.0 if every numeric field of every channel but the timing ones (:data:`TIMING_CHANNELS`)
    is finite at every tick, else 0.0."""
    for name, cols in data.channels.items():
        if name in TIMING_CHANNELS:
            continue
        for values in cols.values():
            if values.dtype != object and not np.all(np.isfinite(values)):
                return 0.0
    return 1.0


# ----------------------------------------------------------------------------- entry point


def compute_metrics(data: SessionData) -> dict[str, float]:
    """Every metric of docs/metrics.md for one session.

    Error metrics (``iae``, ``ise``, ``rms_error``, ``max_abs_error``) and input metrics
    (``control_energy``, ``max_abs_u``, ``mean_u``, ``input_total_variation``,
    ``saturated_fraction``, ``time_to_first_saturation``) count over the window
    t ≥ t_w (t_w = 0 unless the plant profile's metrics move it); the step metrics are
    computed per step segment of the reference in the window (:func:`segmented_step_metrics`:
    ``settling_time``, ``overshoot``, ``steady_state_error`` are the worst over the segments,
    ``*_step<i>`` each segment's), each segment into its own band (:class:`BandRule`:
    ``settling_band_fraction`` of its step's size, or the absolute ``settling_band``, in
    the output's units); ``all_finite``; then the plant's extras.

    Raises
    ------
    MetricsError
        If a channel, a field or a metadata key the metrics need is missing.
    """
    plant = data.metadata.get("plant", "")
    extra = PLANT_METRICS.get(plant) if plant in PLANT_METRICS else None
    ref = data.channel("/reference")
    t = ref["t"]
    if len(t) == 0:
        raise MetricsError("session has no ticks")
    window = Window.of(t, extra.window_start(data) if extra else float(t[0]))
    m = window.mask
    e = _field(data, "/reference", "error")
    u = _field(data, "/control", "u_applied")
    band = BandRule.of(data.metadata)
    dt = _meta_float(data.metadata, "period_s", float(t[1] - t[0]) if len(t) > 1 else 1.0)
    k_w = int(np.argmax(m))
    metrics = {"window_start": window.t_start, **error_metrics(t[m], e[m])}
    metrics.update(segmented_step_metrics(t, _field(data, "/reference", "value"), _field(data, "/reference", "rate"),
                                          _field(data, "/reference", "y"), dt, k_w, band, ref.get("accel")))
    metrics.update(input_metrics(t[m], u[m], _meta_float(data.metadata, "u_min", -math.inf),
                                  _meta_float(data.metadata, "u_max", math.inf)))
    metrics["all_finite"] = all_finite(data)
    if extra:
        metrics.update(extra.extras(data, window.t_start))
    from afc_hil.review.fault_metrics import fault_metrics  # {} for a run with no faults

    metrics.update(fault_metrics(data))
    return metrics


def metrics_for_json(metrics: Mapping[str, float]) -> dict[str, float | None]:
    """The metrics by name in sorted order, NaN and infinities (which JSON lacks) as None."""
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in sorted(metrics.items())}


def metrics_json(metrics: dict[str, float]) -> str:
    """The metrics as JSON text (NaN, which JSON lacks, as null)."""
    return json.dumps(metrics_for_json(metrics), indent=2, sort_keys=True)


def metrics_from_json(text: str) -> dict[str, float]:
    """Inverse of :func:`metrics_json` (null back to NaN)."""
    return {k: (math.nan if v is None else v) for k, v in json.loads(text).items()}
