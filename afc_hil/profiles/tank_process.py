"""The two tanks of [P97] Sec. III, as the bench sees it (models.md B.1, B.2, B.5).

Its conditions table (every value with its models.md tag; docs/experiments.md repeats it), its
metrics (docs/metrics.md "Tank"), its report columns. The physics is ``fmus/TankProcess/`` and
``plant_emulators/models/tank_process.py``.
"""

from __future__ import annotations

import json
import math
import tomllib

from afc_hil.experiment.conditions import (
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
from afc_hil.profiles.plant_profile import DEFAULT_REPORT_COLUMNS, PlantProfile
from afc_hil.sessions.data import SessionData
from plant_emulators.variables import plant_spec

TANK_PUMP_RANGE = saturation(-8.5, 10.0)  # [seed] "-8.5 to +10.0 V" (B.1)

PLANT_CONDITIONS = PlantConditions(
    plant="TankProcess",
    conditions=conditions_pair(
        ideal=Condition(
            "ideal", period_s=0.25,  # [seed] 0.25 s in simulation and implementation (B.1)
            sensors=exact("volume"),
            actuator=(TANK_PUMP_RANGE,),
            disturbances=("nominal", "pump"),
            notes="model (24)-(25); 0.25 s; exact level; -8.5...10 V",
        ),
        implementation=Condition(
            "implementation", period_s=0.25,
            # the rig is about 5 % off the model [proposed] (B.5)
            plant_params=frozen(delta1=2.1, k1=0.0114, k3=0.0063, leak=0.0015),
            sensors=(Sensor("volume", "volume", (
                frozen(kind="float_bobbing", base_gal=0.02, gal_per_flow=0.6, freq_hz=0.8),  # [proposed] B.5
                frozen(kind="adc", bits=12, lo=0.0, hi=10.0, noise_sigma=0.01),  # [proposed] B.5
            )),),
            actuator=(dac(-10.0, 10.0), frozen(kind="delay", samples=2), TANK_PUMP_RANGE),  # 16-bit ±10 V DAC [proposed]; 2-sample pump delay [proposed] B.5
            disturbances=("nominal", "pump"),
            notes="rig constants ~5 % off (B.5); 0.25 s; 12-bit ADC, noise, float bobbing; 2-sample delay",
        ),
    ),
    disturbances=frozen(
        nominal=Disturbance("nominal", frozen(pump_degraded=0)),
        pump=Disturbance("pump", frozen(pump_degraded=1), notes="[seed] P3 running, u3 = 5 + 0.4 V [inferred] (B.2)"),
    ),
    output="volume", output_units="gal",
)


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
        k1 = true_parameter(data, "TankProcess", "k1")
        return {"beta_hat_final": beta, "k1_true": k1, "beta_hat_relative_error": abs(beta - k1) / k1}


def true_parameter(data: SessionData, plant: str, name: str) -> float:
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
    return float(plant_spec(plant).parameter_defaults[name])


PROFILE = PlantProfile(
    name="TankProcess",
    conditions=PLANT_CONDITIONS,
    metrics=TankProcessMetrics(),
    report_columns=DEFAULT_REPORT_COLUMNS + ("input_total_variation", "beta_hat_relative_error"),
)
