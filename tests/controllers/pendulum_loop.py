"""A small closed loop for the rotary-pendulum controller tests: the Python emulator of
``RotaryPendulum`` stepped at the controller's period, with either the ideal sensors
(exact states, no input limit) or a simple local model of the lab's instruments
(4096-count encoders, +-5 V clip, zero-order hold at the controller's period)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from afc_hil.controllers.base import Controller, Reference
from plant_emulators.models.rotary_pendulum import RotaryPendulum

COUNTS_PER_REV = 4096
HANGING = {"pend_angle": math.pi, "pend_rate": 0.0, "base_angle": 0.0, "base_rate": 0.0}


@dataclass
class LoopResult:
    """Per tick: t, the true outputs after the tick's input was applied, u, mode, diagnostics."""

    t: np.ndarray
    x: np.ndarray  # (n, 4): pend_angle, pend_rate, base_angle, base_rate at t + period
    x_at_tick: np.ndarray  # (n, 4): the true state the controller sampled at t
    u: np.ndarray
    modes: list[str]
    diagnostics: list[dict[str, float]] = field(default_factory=list)

    def diag(self, key: str) -> np.ndarray:
        return np.array([d[key] for d in self.diagnostics])

    @property
    def x1_wrapped(self) -> np.ndarray:
        return np.mod(self.x[:, 0] + np.pi, 2 * np.pi) - np.pi

    @property
    def caught_at(self) -> float:
        balancing = [i for i, m in enumerate(self.modes) if m == "balance"]
        return float(self.t[balancing[0]]) if balancing else math.nan

    def balanced(self, last_s: float = 1.0, tol_rad: float = 0.1) -> bool:
        tail = self.t >= self.t[-1] - last_s
        return bool(np.all(np.abs(self.x1_wrapped[tail]) < tol_rad))


def quantize(angle_rad: float) -> float:
    """An incremental encoder of COUNTS_PER_REV counts: floor to the count below."""
    step = 2 * math.pi / COUNTS_PER_REV
    return math.floor(angle_rad / step) * step


def run_loop(controller: Controller, duration_s: float, plant_params: Mapping[str, float] | None = None,
             x0: Mapping[str, float] | None = None, implementation: bool = False,
             corrupt: Mapping[int, float] | None = None,
             before_tick: Callable[[Controller, int, tuple[float, ...]], None] | None = None) -> LoopResult:
    """Run ``controller`` against the emulator for ``duration_s``.

    ``corrupt`` maps tick -> value given to every sensor at that tick (NaN injection);
    ``before_tick(controller, k, true_outputs)`` is called before each tick's update.
    """
    plant = RotaryPendulum()  # the "python" back end of make_plant, without loading the others
    plant.reset(params=dict(plant_params or {"model": 1}), x0=dict(x0 or HANGING))
    period = controller.period
    n = round(duration_s / period)
    ref = Reference()
    t = np.arange(n) * period
    xs, xk, us, modes, diags = np.empty((n, 4)), np.empty((n, 4)), np.empty(n), [], []
    for k in range(n):
        y = plant.outputs()
        xk[k] = y
        if before_tick is not None:
            before_tick(controller, k, y)
        sensors = _sensors(y, implementation)
        if corrupt and k in corrupt:
            sensors = {name: corrupt[k] for name in sensors}
        u = controller.update(k, k * period, sensors, ref)
        applied = max(-5.0, min(5.0, u)) if implementation else u
        plant.step(applied, period)
        xs[k], us[k] = plant.outputs(), u
        modes.append(controller.mode)
        diags.append(controller.diagnostics())
        if not np.all(np.isfinite(xs[k])) or abs(xs[k, 3]) > 1e4:
            return LoopResult(t[: k + 1], xs[: k + 1], xk[: k + 1], us[: k + 1], modes, diags)
    plant.close()
    return LoopResult(t, xs, xk, us, modes, diags)


def _sensors(y: tuple[float, ...], implementation: bool) -> dict[str, float]:
    pend_angle, pend_rate, base_angle, base_rate = y[:4]
    if implementation:
        return {"pend_angle": quantize(pend_angle), "base_angle": quantize(base_angle)}
    return {"pend_angle": pend_angle, "pend_rate": pend_rate, "base_angle": base_angle, "base_rate": base_rate}


def model3_constants(J: float, C: float, K: float, tau: float, K_m: float, m_p: float, l_p: float,
                     g: float) -> dict[str, float]:
    """a1..b2 of model (3) from its physical constants (models.md A.2), written out here
    independently of the controllers' prior."""
    return {"a1": C / J, "a2": m_p * g * l_p / J, "a3": K / (J * tau), "a4": K * K_m / (J * tau),
            "b1": 1 / tau, "b2": K_m / tau}


if __name__ == "__main__":  # the rig measurement of the report, as JSON
    import json

    from afc_hil.controllers import CONTROLLERS

    rows = {}
    for cid in CONTROLLERS.names():
        cls = CONTROLLERS.get(cid)
        if not cid.startswith("rip_"):
            continue
        params = cls.Params.implementation_defaults() if hasattr(cls.Params, "implementation_defaults") else cls.Params()
        result = run_loop(cls(params, period=0.01), 10.0, {"model": 2}, implementation=True)
        rows[cid] = {"caught_at_s": result.caught_at, "balanced_last_1s": result.balanced(),
                     "max_abs_u_V": float(np.max(np.abs(result.u))),
                     "final_base_rate_rad_s": float(result.x[-1, 3])}
    print(json.dumps(rows, indent=1))
