"""Helpers for plant tests that every plant's tests can reuse (FMU and Python back ends).

    from plant_emulators.fmu.testing import run_inputs, one_step_vs_substeps, assert_close

They only drive the Plant protocol, so they work for any back end.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np

from ..plant import Plant


def run_inputs(plant: Plant, inputs: Sequence[float], dt: float, params: Mapping | None = None,
               x0: Mapping | None = None) -> np.ndarray:
    """Reset ``plant`` and step it through ``inputs`` (one per step of ``dt``).

    Returns
    -------
    numpy.ndarray
        ``(len(inputs) + 1, n_outputs)``: the outputs at t = 0, dt, 2 dt, ...
    """
    plant.reset(params, x0)
    rows = [plant.outputs()]
    for u in inputs:
        plant.step(u, dt)
        rows.append(plant.outputs())
    return np.asarray(rows, dtype=float)


def chirp(duration_s: float, dt: float, amplitude: float, f0_hz: float = 0.05, f1_hz: float = 2.0) -> np.ndarray:
    """A linear chirp u_k = A sin(2π (f0 t + (f1 − f0) t² / (2 T))), t = k dt, one per step."""
    n = int(round(duration_s / dt))
    t = np.arange(n) * dt
    return amplitude * np.sin(2.0 * np.pi * (f0_hz * t + (f1_hz - f0_hz) * t**2 / (2.0 * duration_s)))


def one_step_vs_substeps(make: Callable[[], Plant], u: float, big_step: float, n: int,
                         params: Mapping | None = None, x0: Mapping | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Outputs after one step of ``big_step`` and after ``n`` steps of ``big_step / n``.

    With ``substep = big_step / n`` both take the same substeps, so they agree to rounding.
    """
    one, many = make(), make()
    try:
        one.reset(params, x0)
        one.step(u, big_step)
        many.reset(params, x0)
        for _ in range(n):
            many.step(u, big_step / n)
        return np.asarray(one.outputs()), np.asarray(many.outputs())
    finally:
        one.close()
        many.close()


def assert_close(actual, expected, atol: float = 1e-9, rtol: float = 1e-9, what: str = "") -> None:
    """|actual − expected| <= atol + rtol |expected| element-wise, with the worst case in the message."""
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    err = np.abs(actual - expected) - (atol + rtol * np.abs(expected))
    worst = np.unravel_index(np.argmax(err), err.shape) if err.size else ()
    assert err.size == 0 or err[worst] <= 0.0, (
        f"{what}: worst at {worst}: {actual[worst]!r} vs {expected[worst]!r} "
        f"(|diff| = {abs(actual[worst] - expected[worst]):.3g})"
    )
