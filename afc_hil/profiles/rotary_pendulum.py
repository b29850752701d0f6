"""The rotary pendulum of [P97] Sec. II, as the bench sees it (models.md A.1, A.10-A.12).

Its conditions table (every value with its models.md tag; docs/experiments.md repeats it), its
metrics ([P97] Sec. II; docs/metrics.md "Rotary pendulum"), its report columns and its figure
style. The physics is ``fmus/RotaryPendulum/`` and ``plant_emulators/models/rotary_pendulum.py``.
"""

from __future__ import annotations

import math

import numpy as np

from afc_hil.experiment.conditions import (
    ENCODER_4096,
    Condition,
    Disturbance,
    PlantConditions,
    Release,
    Sensor,
    conditions_pair,
    exact,
    frozen,
    dac,
    saturation,
    wrap_pi,
)
from afc_hil.profiles.plant_profile import PlantProfile
from afc_hil.review.figure_style import FigureStyle
from afc_hil.review.metrics import final_stretch, ls_slope, wrap_angle
from afc_hil.sessions.data import SessionData

#: The pendulum counts as caught-and-settled this long after the first "balance" tick.
SETTLE_AFTER_CATCH_S = 1.0
#: Length of the final stretch over which balance and the base's rate are judged.
FINAL_STRETCH_S = 2.0
#: The base's excursion is judged over the run's last 5 s (half of [P97]'s 10 s runs).
BASE_EXCURSION_STRETCH_S = 5.0
#: |wrapped pendulum angle| below this over the final stretch counts as balanced.
BALANCED_ANGLE_RAD = 0.1
#: |wrapped pendulum angle| above this after the catch has settled is a fall [proposed]: beyond
#: the catch region (theta_sw = 0.3 rad) and five times the balanced band, where no balancing
#: design of [P97] holds the pendulum without a large transient; each excursion above it counts once.
FALL_ANGLE_RAD = 0.5

#: The hand that lets the hanging pendulum go (issue 10) [proposed]: the release angle
#: pi + U[-0.05, 0.05] rad and rate U[-0.1, 0.1] rad/s, per run from the seed's "release"
#: stream (afc_hil.experiment.conditions.Release): a lab's pendulum never hangs exactly still.
RELEASE_ANGLE_SPREAD_RAD = 0.05
RELEASE_RATE_SPREAD_RAD_S = 0.1

PLANT_CONDITIONS = PlantConditions(
    plant="RotaryPendulum",
    conditions=conditions_pair(
        ideal=Condition(
            "ideal", period_s=0.001,  # [seed] RK4 at 1 ms, controller every step (A.1)
            plant_params=frozen(model=1),  # the paper's identified model (3) (A.12)
            sensors=exact("pend_angle", "pend_rate", "base_angle", "base_rate"),
            actuator=(),  # [seed] "no such bound was used" in simulation (A.1)
            notes="model (3); 1 ms; exact states; no input limit",
        ),
        implementation=Condition(
            "implementation", period_s=0.01,  # [seed] Ts = 0.01 s (A.1)
            plant_params=frozen(model=2),  # the rig (A.12) [proposed]
            sensors=(Sensor("pend_angle", "pend_angle", (ENCODER_4096,)),
                     Sensor("base_angle", "base_angle", (ENCODER_4096,))),
            actuator=(dac(-10.0, 10.0), saturation(-5.0, 5.0)),  # 16-bit ±10 V DAC [proposed]; [seed] ±5 V amplifier (A.1)
            disturbances=("nominal", "bolts", "water"),  # [seed] A.10; only in the lab
            notes="rig (A.12); 100 Hz; 4096-count encoders, random power-on phase [proposed]; rates by the controller; ±5 V",
        ),
    ),
    disturbances=frozen(
        nominal=Disturbance("nominal"),
        bolts=Disturbance("bolts", frozen(disturbance=1), notes="[seed] A.10; surrogate [proposed] A.11-A.12"),
        water=Disturbance("water", frozen(disturbance=2), notes="[seed] A.10; surrogate [proposed] A.11-A.12"),
    ),
    output="pend_angle", output_units="rad", to_reference_units=wrap_pi,
    release=Release("pend_angle", "pend_rate", angle_spread=RELEASE_ANGLE_SPREAD_RAD,
                    rate_spread=RELEASE_RATE_SPREAD_RAD_S),
)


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
    ``max_abs_angle_after_catch`` = max_{t ≥ t_w} |wrap(pend_angle)|: the largest angle after
    the catch has settled.
    ``falls``: the number of excursions of |wrap(pend_angle)| above ``FALL_ANGLE_RAD`` (0.5 rad)
    for t ≥ t_w (upward crossings, one at t_w if it starts above; NaN if never caught): a
    pendulum that falls and is caught again by the balancing law counts one fall.
    ``catch_time_s`` = caught_at; ``catch_base_rate_rad_s`` and ``catch_pend_rate_rad_s``: the
    plant's true base and pendulum rates at the catch tick (the hand-over; NaN if never caught).
    ``max_abs_u_balance`` = max_{t ≥ caught_at} |u_applied| (V): the balancing law's peak,
    its catch transient included, the swing-up's input excluded (NaN if never caught); the
    window's ``max_abs_u`` misses the catch, which is where [P97]'s "peak of 6 V" of FL in
    simulation is.
    """

    units = {"caught_at": "s", "balanced": "", "base_drift": "{base_angle}", "base_excursion_final": "{base_angle}",
             "base_rate_final": "{base_rate}", "max_abs_angle_after_catch": "{pend_angle}",
             "max_abs_u_balance": "{in}", "mean_u_final": "{in}", "falls": "", "catch_time_s": "s",
             "catch_base_rate_rad_s": "{base_rate}", "catch_pend_rate_rad_s": "{pend_rate}"}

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
        final = final_stretch(t, FINAL_STRETCH_S)
        window = t >= t_window - 1e-12
        k_w = int(np.argmax(window))
        return {
            "caught_at": self.caught_at(data),
            "balanced": bool(np.all(np.abs(angle[final]) < BALANCED_ANGLE_RAD)),
            "base_drift": float(abs(base[-1] - base[k_w])),
            "base_excursion_final": float(np.ptp(base[final_stretch(t, BASE_EXCURSION_STRETCH_S)])),
            "base_rate_final": ls_slope(t[final], base[final]),
            "max_abs_angle_after_catch": float(np.max(np.abs(angle[window]))),
            "max_abs_u_balance": self.max_abs_u_balance(data),
            "mean_u_final": self.mean_u_final(data),
            "falls": self.falls(data, angle[window]),
            **self.hand_over(data),
        }

    def falls(self, data: SessionData, settled_angle: np.ndarray) -> float:
        """Excursions of |angle| above FALL_ANGLE_RAD after the catch has settled (NaN if never caught)."""
        if math.isnan(self.caught_at(data)):
            return math.nan
        above = np.abs(settled_angle) > FALL_ANGLE_RAD
        return float(np.count_nonzero(above[1:] & ~above[:-1]) + int(above[:1].any()))

    def hand_over(self, data: SessionData) -> dict[str, float]:
        """The catch: its time and the plant's true base and pendulum rates at that tick."""
        caught = self.caught_at(data)
        if math.isnan(caught):
            return {"catch_time_s": math.nan, "catch_base_rate_rad_s": math.nan, "catch_pend_rate_rad_s": math.nan}
        state = data.channel("/plant/state")
        k = min(int(np.searchsorted(state["t"], caught - 1e-12)), len(state["t"]) - 1)
        return {"catch_time_s": caught, "catch_base_rate_rad_s": float(state["base_rate"][k]),
                "catch_pend_rate_rad_s": float(state["pend_rate"][k])}

    def mean_u_final(self, data: SessionData) -> float:
        """Mean of u_applied over the ticks of the last 2 s."""
        control = data.channel("/control")
        return float(np.mean(control["u_applied"][final_stretch(control["t"], FINAL_STRETCH_S)]))

    def max_abs_u_balance(self, data: SessionData) -> float:
        """max |u_applied| over the ticks from the catch on (NaN if never caught)."""
        control = data.channel("/control")
        caught = self.caught_at(data)
        if math.isnan(caught):
            return math.nan
        return float(np.max(np.abs(control["u_applied"][control["t"] >= caught - 1e-12])))


PROFILE = PlantProfile(
    name="RotaryPendulum",
    conditions=PLANT_CONDITIONS,
    metrics=RotaryPendulumMetrics(),
    report_columns=("caught_at", "catch_base_rate_rad_s", "catch_pend_rate_rad_s", "balanced", "falls", "base_drift", "base_excursion_final", "base_rate_final", "iae",
                    "max_abs_error", "max_abs_u", "mean_u", "saturated_fraction", "time_to_first_saturation"),
    # [P97] plots the first 6 s, swing-up included (models.md A.1); the angle is continuous
    figure_style=FigureStyle(horizon_s=6.0, wrapped=("pend_angle",)),
)
