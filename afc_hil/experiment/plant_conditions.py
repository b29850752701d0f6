"""design.md's conditions table, as implemented, for the bench's four plants.

Every value carries its models.md tag; docs/experiments.md repeats the table.
"""

from __future__ import annotations


from afc_hil.experiment.conditions import (
    Condition,
    Disturbance,
    PlantConditions,
    Sensor,
    conditions_pair,
    diode_units,
    exact,
    frozen,
    register_conditions,
    saturation,
    wrap_pi,
)

# 4096 counts [proposed] models.md A.11, D.7; the disc's power-on phase φ ~ U[0, 1) count, drawn
# per run from the encoder's own seeded stream [proposed]: a real incremental encoder starts
# wherever its disc happens to stand, while the lab reads that start as π (hanging) or 0 (A.1)
ENCODER_4096 = frozen(kind="encoder", counts_per_rev=4096, initial_phase="random")

# --- rotary pendulum (models.md A.1, A.10-A.12) ------------------------------------------------
register_conditions(PlantConditions(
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
            actuator=(saturation(-5.0, 5.0),),  # [seed] ±5 V amplifier (A.1)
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
))

# --- tank (models.md B.1, B.2, B.5) ------------------------------------------------------------
TANK_PUMP_RANGE = saturation(-8.5, 10.0)  # [seed] "-8.5 to +10.0 V" (B.1)
register_conditions(PlantConditions(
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
            actuator=(frozen(kind="delay", samples=2), TANK_PUMP_RANGE),  # 2-sample pump delay [proposed] B.5
            disturbances=("nominal", "pump"),
            notes="rig constants ~5 % off (B.5); 0.25 s; 12-bit ADC, noise, float bobbing; 2-sample delay",
        ),
    ),
    disturbances=frozen(
        nominal=Disturbance("nominal", frozen(pump_degraded=0)),
        pump=Disturbance("pump", frozen(pump_degraded=1), notes="[seed] P3 running, u3 = 5 + 0.4 V [inferred] (B.2)"),
    ),
    output="volume", output_units="gal",
))

# --- ball and beam (models.md C.1, C.4, C.7) ---------------------------------------------------
register_conditions(PlantConditions(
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
            notes="100 Hz; photodiode index with spikes [proposed]; 0.01 rad levelling offset [proposed] (C.7)",
        ),
    ),
    disturbances=frozen(nominal=Disturbance("nominal")),
    output="ball_position", output_units="diode", to_reference_units=diode_units,
    settling_band=1.0,  # ±1 photodiode for every step [source: the metrics contract]
))

# --- cart-pole of H13 (models.md D.1, D.6, D.7) ------------------------------------------------
register_conditions(PlantConditions(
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
            actuator=(saturation(-200.0, 200.0),),  # [proposed] D.7: 100 Hz needs ~200 N
            notes="100 Hz; 4096-count angle encoder, random power-on phase [proposed]; |u| <= 200 N [proposed] (D.7)",
        ),
    ),
    disturbances=frozen(nominal=Disturbance("nominal")),
    output="pole_angle", output_units="rad",
))

