"""The ball and beam of [P97] Sec. IV, as the bench sees it (models.md C.1, C.2, C.4, C.7).

Its conditions table (every value with its models.md tag; docs/experiments.md repeats it), its
reference in photodiode units and its one-photodiode settling band, its figure style (the
measured photodiode index over the true position). No metrics of its own; the report's default
columns. The physics is ``fmus/BallBeam/`` and ``plant_emulators/models/ball_beam.py``, whose
``DIODE_PITCH_M`` is the one photodiode pitch.
"""

from __future__ import annotations

from afc_hil.experiment.conditions import Condition, Disturbance, PlantConditions, Sensor, conditions_pair, dac, frozen
from afc_hil.profiles.plant_profile import PlantProfile
from afc_hil.review.figure_style import FigureStyle
from plant_emulators.models.ball_beam import DIODE_PITCH_M


def diode_units(position_m: float) -> float:
    """Ball position from the left end in photodiode units, r / DIODE_PITCH_M (0.01905 m, models.md C.2)."""
    return position_m / DIODE_PITCH_M


PLANT_CONDITIONS = PlantConditions(
    plant="BallBeam",
    conditions=conditions_pair(
        ideal=Condition(
            "ideal", period_s=0.001,  # [seed] RK4 at 1 ms (C.1)
            plant_params=frozen(level_offset=0.0),
            sensors=(Sensor("ball_diode", "ball_position", (frozen(kind="photodiode_array"),)),),  # [seed] C.1
            notes="model (26) with its servo; 1 ms; photodiode index; no spikes, no offset",
        ),
        implementation=Condition(
            "implementation", period_s=0.01,  # [seed] 0.01 s (C.1)
            plant_params=frozen(level_offset=0.01),  # [proposed] beam levelling offset (C.7)
            sensors=(Sensor("ball_diode", "ball_position", (
                frozen(kind="photodiode_array", spike_rate_hz=0.2, spike_size=4),  # [proposed] Fig. 14(b)
            )),),
            actuator=(dac(-0.2, 0.2),),  # 16-bit DAC of the beam-angle reference on ±0.2 rad [proposed]
            notes="100 Hz; photodiode index with spikes [proposed]; 0.01 rad levelling offset [proposed] (C.7)",
        ),
    ),
    disturbances=frozen(nominal=Disturbance("nominal")),
    output="ball_position", output_units="diode", to_reference_units=diode_units,
    settling_band=1.0,  # ±1 photodiode for every step [source: the metrics contract]
)

PROFILE = PlantProfile(
    name="BallBeam",
    conditions=PLANT_CONDITIONS,
    figure_style=FigureStyle(measured=("ball_diode",)),  # the index the controller gets [seed] C.1
)
