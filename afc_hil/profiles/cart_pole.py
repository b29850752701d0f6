"""The cart-pole of [H13], as the bench sees it (models.md D.1, D.6, D.7).

Its conditions table (every value with its models.md tag; docs/experiments.md repeats it), its
metrics (tracking after the transient, the observer's estimation errors; docs/metrics.md
"Cart-pole"), its report columns. The physics is ``fmus/CartPole/`` and
``plant_emulators/models/cart_pole.py``.
"""

from __future__ import annotations

import math

import numpy as np

from afc_hil.experiment.conditions import (
    ENCODER_4096,
    Condition,
    Disturbance,
    PlantConditions,
    Sensor,
    conditions_pair,
    exact,
    frozen,
    dac,
    saturation,
)
from afc_hil.profiles.plant_profile import PlantProfile
from afc_hil.review.metrics import final_stretch
from afc_hil.sessions.data import SessionData

#: [H13] tracking and estimation are judged after the transient: t ≥ 10 s.
H13_AFTER_TRANSIENT_S = 10.0
#: Estimation errors are judged over the run's last 5 s.
H13_FINAL_STRETCH_S = 5.0

PLANT_CONDITIONS = PlantConditions(
    plant="CartPole",
    conditions=conditions_pair(
        ideal=Condition(
            "ideal", period_s=0.001,  # [proposed] D.6: RK4 at 1 ms
            sensors=exact("pole_angle"),
            actuator=(saturation(-2000.0, 2000.0),),  # [proposed] D.6
            notes="model (45); 1 ms; exact output; |u| <= 2000 N [proposed]",
        ),
        implementation=Condition(
            "implementation", period_s=0.01,  # [proposed] D.7
            sensors=(Sensor("pole_angle", "pole_angle", (ENCODER_4096,)),),
            actuator=(dac(-200.0, 200.0), saturation(-200.0, 200.0)),  # 16-bit DAC scaled to ±200 N [proposed]; [proposed] D.7: 100 Hz needs ~200 N
            notes="100 Hz; 4096-count angle encoder, random power-on phase [proposed]; |u| <= 200 N [proposed] (D.7)",
        ),
    ),
    disturbances=frozen(nominal=Disturbance("nominal")),
    output="pole_angle", output_units="rad",
)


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
        final = final_stretch(diag["t"], H13_FINAL_STRETCH_S)
        truth = {"e1_hat": ("pole_angle", "value"), "e2_hat": ("pole_rate", "rate")}
        errors = {}
        for name, (x, y_d) in truth.items():
            if name in diag and x in state:
                e_true = state[x][final] - ref[y_d][final]
                errors[f"estimation_error_{name[:2]}"] = float(np.max(np.abs(e_true - diag[name][final])))
        errors["estimation_error_max"] = max(errors.values()) if errors else math.nan
        return errors


PROFILE = PlantProfile(
    name="CartPole",
    conditions=PLANT_CONDITIONS,
    metrics=CartPoleMetrics(),
    report_columns=("all_finite", "max_abs_error_after_10s", "rms_error_after_10s", "estimation_error_e1",
                    "estimation_error_e2", "max_abs_u", "max_abs_pole_angle"),
)
