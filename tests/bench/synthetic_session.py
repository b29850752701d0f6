"""Synthetic sessions with closed-form metrics, shared by the bench tests.

A first-order step response y(t) = A (1 − exp(−t/τ)) tracking a constant reference A has
error e(t) = A exp(−t/τ), so over [0, T]:

* IAE = A τ (1 − exp(−T/τ)),  ISE = A² τ/2 (1 − exp(−2T/τ));
* settling time into a band of half-width b: τ ln(A/b) (τ ln(1/0.02) for b = 0.02 A);
* no overshoot, steady-state error A exp(−T/τ) ≈ 0.

Its input is the first-order plant's u = y + τ ẏ = A, constant.
"""

from __future__ import annotations

import numpy as np

from afc_hil.sessions.data import SessionData


def session_from_arrays(t, y, ref, u, u_applied=None, mode="run", plant="TankProcess",
                        u_min=-10.0, u_max=10.0, band=0.02, state=None, diagnostics=None,
                        extra_metadata=None, rate=0.0, sensors=None, band_fraction=None) -> SessionData:
    """A SessionData with every channel of design.md, built from arrays over ticks.

    ``rate`` is the reference's own rate ṙ (0: a piecewise-constant reference); ``sensors``
    replaces the default ``/sensors`` fields (``y_meas`` = y). The settling band is the
    absolute ``band`` (``settling_band``), or, if ``band_fraction`` is given, that fraction of
    each step's size (``settling_band_fraction``, as the runner writes for most plants).
    """
    t = np.asarray(t, dtype=float)
    n = len(t)
    u = np.asarray(u, dtype=float) * np.ones(n)
    u_applied = u if u_applied is None else np.asarray(u_applied, dtype=float)
    ref = np.asarray(ref, dtype=float) * np.ones(n)
    y = np.asarray(y, dtype=float)
    modes = np.asarray(mode if not isinstance(mode, str) else [mode] * n, dtype=object)
    state = {"y_true": y} if state is None else state
    diagnostics = {"theta_norm": np.linspace(0.0, 1.0, n)} if diagnostics is None else diagnostics
    channels = {
        "/plant/state": {"t": t, **{k: np.asarray(v, dtype=float) for k, v in state.items()}},
        "/sensors": {"t": t, **({"y_meas": y.copy()} if sensors is None else sensors)},
        "/reference": {"t": t, "value": ref, "rate": np.asarray(rate, dtype=float) * np.ones(n), "accel": np.zeros(n),
                       "y": y, "error": ref - y},
        "/control": {"t": t, "u": u, "u_applied": u_applied, "mode": modes},
        "/controller/diagnostics": {"t": t, **{k: np.asarray(v, dtype=float) for k, v in diagnostics.items()}},
    }
    period = float(t[1] - t[0]) if n > 1 else 0.01
    metadata = {
        "plant": plant, "controller": "synthetic", "conditions": "ideal", "disturbance": "nominal",
        "seed": "0", "period_s": repr(period), "duration_s": repr(float(t[-1])), "u_min": repr(u_min),
        "u_max": repr(u_max), "output_name": "y_true", "output_units": "gal",
        "experiment_toml": 'name = "synthetic"\n[plant]\nname = "TankProcess"\n', "paper_figure": "none",
        "afc_hil_version": "0.1.0",
    }
    metadata.update({"settling_band_fraction": repr(band_fraction)} if band_fraction is not None
                    else {"settling_band": repr(band)})
    metadata.update(extra_metadata or {})
    return SessionData(channels, metadata)


def first_order_step(amplitude=2.0, tau_s=1.5, duration_s=20.0, dt_s=0.001, band_fraction=0.02) -> SessionData:
    """The first-order step response of the module docstring, sampled every ``dt_s``."""
    k = np.arange(int(round(duration_s / dt_s)) + 1)
    t = k * dt_s
    y = amplitude * (1.0 - np.exp(-t / tau_s))
    return session_from_arrays(t, y, amplitude, amplitude, band_fraction=band_fraction)
