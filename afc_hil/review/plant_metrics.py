"""Per-plant metrics, registered by plant (FMU) name in ``metrics.PLANT_METRICS``.

* ``RotaryPendulum`` ([P97] Sec. II): the window starts 1 s after the catch; ``caught_at``,
  ``balanced``, ``base_drift``, ``base_rate_final``, ``max_abs_angle_after_catch``,
  ``max_abs_u_balance`` (the input's peak from the catch on, catch transient included).
* ``CartPole`` ([H13]): tracking after the transient and the observer's estimation errors.
* ``TankProcess`` ([P97] Sec. III): the final input-gain estimate against the true pump gain.

Definitions in docs/metrics.md.
"""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np

from afc_hil.review.metrics import ls_slope, register_plant_metrics, wrap_angle
from afc_hil.sessions.data import SessionData

#: The pendulum counts as caught-and-settled this long after the first "balance" tick.
SETTLE_AFTER_CATCH_S = 1.0
#: Length of the final stretch over which balance and the base's rate are judged.
FINAL_STRETCH_S = 2.0
#: The base's excursion is judged over the run's last 5 s (half of [P97]'s 10 s runs).
BASE_EXCURSION_STRETCH_S = 5.0
#: |wrapped pendulum angle| below this over the final stretch counts as balanced.
BALANCED_ANGLE_RAD = 0.1
#: [H13] tracking and estimation are judged after the transient: t ≥ 10 s.
H13_AFTER_TRANSIENT_S = 10.0
#: Estimation errors are judged over the run's last 5 s.
H13_FINAL_STRETCH_S = 5.0


def _final(t: np.ndarray, stretch_s: float) -> np.ndarray:
    return t >= t[-1] - stretch_s - 1e-12


@register_plant_metrics("RotaryPendulum")
class RotaryPendulumMetrics:
    """The pendulum's metrics ([P97] Sec. II; docs/metrics.md "Rotary pendulum").

    ``caught_at``: time of the first tick whose ``/control`` mode is ``"balance"`` (NaN if
    never). Window start t_w = caught_at + 1 s (the swing-up and the catch transient do not
    count); t_w = 0 if never caught. ``balanced``: |wrap(pend_angle)| < 0.1 rad at every tick
    of the last 2 s. ``base_drift`` = |θ0(T) − θ0(t_w)| (rad, T the last tick).
    ``base_excursion_final`` = max θ0 − min θ0 over the last 5 s (rad): the base's motion once
    the catch transient is over (an LQR returning the base to its start after the catch
    has a large ``base_drift`` but a small excursion).
    ``base_rate_final``: least-squares slope of θ0 over the last 2 s (rad/s).
    ``mean_u_final``: mean of u_applied over the ticks of the last 2 s (V), the input that
    holds the final base rate.
    ``max_abs_angle_after_catch`` = max_{t ≥ t_w} |wrap(pend_angle)|.
    ``max_abs_u_balance`` = max_{t ≥ caught_at} |u_applied| (V): the balancing law's peak,
    its catch transient included, the swing-up's input excluded (NaN if never caught); the
    window's ``max_abs_u`` misses the catch, which is where [P97]'s "peak of 6 V" of FL in
    simulation is.
    """

    units = {"caught_at": "s", "balanced": "", "base_drift": "{base_angle}", "base_excursion_final": "{base_angle}",
             "base_rate_final": "{base_rate}", "max_abs_angle_after_catch": "{pend_angle}",
             "max_abs_u_balance": "{in}", "mean_u_final": "{in}"}

    #: (the /control mode array, its caught_at): compute_metrics asks three times per session
    #: (window_start, extras, max_abs_u_balance); the scan of the mode column is done once.
    _caught: tuple[np.ndarray, np.ndarray, float] | None = None

    def caught_at(self, data: SessionData) -> float:
        control = data.channel("/control")
        mode, t = control["mode"], control["t"]
        cached = self._caught
        if cached is not None and cached[0] is mode and cached[1] is t:
            return cached[2]
        balance = np.nonzero(mode == "balance")[0]
        caught = float(t[balance[0]]) if len(balance) else math.nan
        self._caught = (mode, t, caught)
        return caught

    def window_start(self, data: SessionData) -> float:
        caught = self.caught_at(data)
        t = data.channel("/control")["t"]
        return float(t[0]) if math.isnan(caught) else min(caught + SETTLE_AFTER_CATCH_S, float(t[-1]))

    def extras(self, data: SessionData, t_window: float) -> dict[str, float]:
        state = data.channel("/plant/state")
        t, angle, base = state["t"], wrap_angle(state["pend_angle"]), state["base_angle"]
        final = _final(t, FINAL_STRETCH_S)
        window = t >= t_window - 1e-12
        k_w = int(np.argmax(window))
        return {
            "caught_at": self.caught_at(data),
            "balanced": bool(np.all(np.abs(angle[final]) < BALANCED_ANGLE_RAD)),
            "base_drift": float(abs(base[-1] - base[k_w])),
            "base_excursion_final": float(np.ptp(base[_final(t, BASE_EXCURSION_STRETCH_S)])),
            "base_rate_final": ls_slope(t[final], base[final]),
            "max_abs_angle_after_catch": float(np.max(np.abs(angle[window]))),
            "max_abs_u_balance": self.max_abs_u_balance(data),
            "mean_u_final": self.mean_u_final(data),
        }

    def mean_u_final(self, data: SessionData) -> float:
        """Mean of u_applied over the ticks of the last 2 s."""
        control = data.channel("/control")
        return float(np.mean(control["u_applied"][_final(control["t"], FINAL_STRETCH_S)]))

    def max_abs_u_balance(self, data: SessionData) -> float:
        """max |u_applied| over the ticks from the catch on (NaN if never caught)."""
        control = data.channel("/control")
        caught = self.caught_at(data)
        if math.isnan(caught):
            return math.nan
        return float(np.max(np.abs(control["u_applied"][control["t"] >= caught - 1e-12])))


@register_plant_metrics("CartPole")
class CartPoleMetrics:
    """[H13]'s metrics (docs/metrics.md "Cart-pole").

    ``max_abs_error_after_10s`` and ``rms_error_after_10s``: of e1 = y_d − y over t ≥ 10 s.
    ``max_abs_pole_angle``: max |pole_angle| over the run (the pole fell if ≥ π/2).
    ``estimation_error_e1``, ``estimation_error_e2``: max |e_i − ê_i| over the last 5 s,
    with the observer's ê from the diagnostics ``e1_hat``, ``e2_hat`` and the true tracking
    error e = x − Y_d = (pole_angle − y_d, pole_rate − ẏ_d) ([H13] (21), (25));
    ``estimation_error_max`` is the larger (NaN if the controller exposes no estimate).
    """

    units = {"max_abs_error_after_10s": "{out}", "rms_error_after_10s": "{out}", "max_abs_pole_angle": "{pole_angle}",
             "estimation_error_e1": "{pole_angle}", "estimation_error_e2": "{pole_rate}",
             "estimation_error_max": "{pole_angle} or {pole_rate}"}

    def window_start(self, data: SessionData) -> float:
        return float(data.channel("/reference")["t"][0])

    def extras(self, data: SessionData, t_window: float) -> dict[str, float]:
        ref, state = data.channel("/reference"), data.channel("/plant/state")
        after = ref["t"] >= H13_AFTER_TRANSIENT_S - 1e-12
        e = ref["error"][after]
        out = {
            "max_abs_error_after_10s": float(np.max(np.abs(e))) if len(e) else math.nan,
            "rms_error_after_10s": float(np.sqrt(np.mean(e * e))) if len(e) else math.nan,
            "max_abs_pole_angle": float(np.max(np.abs(state["pole_angle"]))) if "pole_angle" in state else math.nan,
        }
        out.update(self.estimation_errors(data))
        return out

    def estimation_errors(self, data: SessionData) -> dict[str, float]:
        """max |e_i − ê_i| over the last 5 s, e = x − Y_d = (pole_angle − y_d, pole_rate − ẏ_d)."""
        diag, state, ref = data.channel("/controller/diagnostics"), data.channel("/plant/state"), data.channel("/reference")
        final = _final(diag["t"], H13_FINAL_STRETCH_S)
        truth = {"e1_hat": ("pole_angle", "value"), "e2_hat": ("pole_rate", "rate")}
        errors = {}
        for name, (x, y_d) in truth.items():
            if name in diag and x in state:
                e_true = state[x][final] - ref[y_d][final]
                errors[f"estimation_error_{name[:2]}"] = float(np.max(np.abs(e_true - diag[name][final])))
        errors["estimation_error_max"] = max(errors.values()) if errors else math.nan
        return errors


@register_plant_metrics("TankProcess")
class TankProcessMetrics:
    """The tank's extra metrics (docs/metrics.md "Tank").

    ``beta_hat_final``: the controller's input-gain estimate β̂ (diagnostics ``beta_hat``)
    at the last tick; ``k1_true``: the true pump gain of the run (the session's effective
    ``plant_params``, i.e. the condition's with the file's over them, else the variables
    table's default; sessions without ``plant_params``: the file's ``[plant.params] k1``, else
    the default);
    ``beta_hat_relative_error`` = |β̂ − k1| / k1 (NaN if the controller has no β̂).
    """

    units = {"beta_hat_final": "{k1}", "k1_true": "{k1}", "beta_hat_relative_error": "of k1"}

    def window_start(self, data: SessionData) -> float:
        return float(data.channel("/reference")["t"][0])

    def extras(self, data: SessionData, t_window: float) -> dict[str, float]:
        diag = data.channel("/controller/diagnostics")
        beta = float(diag["beta_hat"][-1]) if "beta_hat" in diag else math.nan
        k1 = _true_parameter(data, "TankProcess", "k1")
        return {"beta_hat_final": beta, "k1_true": k1, "beta_hat_relative_error": abs(beta - k1) / k1}


def _true_parameter(data: SessionData, plant: str, name: str) -> float:
    """A true plant parameter: the run's effective ``plant_params`` (metadata JSON: the
    condition's, then the file's), else the variables table's default. Sessions written before
    ``plant_params`` was recorded: the experiment file's [plant.params], else the default."""
    if "plant_params" in data.metadata:
        params = json.loads(data.metadata["plant_params"])
    else:
        try:
            params = tomllib.loads(data.metadata.get("experiment_toml", "")).get("plant", {}).get("params", {})
        except tomllib.TOMLDecodeError:
            params = {}
    if name in params:
        return float(params[name])
    from plant_emulators.variables import plant_spec

    return float(plant_spec(plant).parameter_defaults[name])
