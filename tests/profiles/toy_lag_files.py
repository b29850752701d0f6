"""The four things a fifth plant is, as docs/architecture.md ("Adding a plant") tells a user
to write them: a first-order lag ``ToyLag``,

    τ ẏ = g u − y,   y(0) = level_0,

input ``voltage`` (V), output ``level`` (m), parameters ``tau`` (s) and ``gain`` (m/V).
Its step response from rest to a held u is y(t) = g (1 − e^(−t/τ)) u.

Each text below is one file of the plant; :func:`write_toy_lag` lays them out under a folder
as they would lie in the repository (``fmus/ToyLag/``, ``plant_emulators/models/toy_lag.py``,
``afc_hil/profiles/toy_lag.py``, ``experiments/toy_lag_step.toml``), plus the experiment's
controller (a constant voltage: the user's, not the plant's).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

VARIABLES_TOML = '''\
# The variables table of ToyLag, a first-order lag tau y' = gain u - y (the test's fifth plant).
[model]
name = "ToyLag"
description = "First-order lag: tau dy/dt = gain voltage - level"

[[variables]]
name = "voltage"
causality = "input"
type = "Real"
start = 0.0
unit = "V"
description = "input voltage u"

[[variables]]
name = "level"
causality = "output"
type = "Real"
start = 0.0
unit = "m"
description = "output level y"

[[variables]]
name = "tau"
causality = "parameter"
variability = "tunable"
type = "Real"
start = 0.5
unit = "s"
min = 0.0
description = "time constant (must be > 0)"
provenance = "[proposed] a toy"

[[variables]]
name = "gain"
causality = "parameter"
variability = "tunable"
type = "Real"
start = 2.0
unit = "m/V"
description = "static gain"
provenance = "[proposed] a toy"

[[variables]]
name = "substep"
causality = "parameter"
variability = "fixed"
type = "Real"
start = 0.001
unit = "s"
min = 0.0
description = "internal RK4 substep"
provenance = "[proposed] as the other plants"

[[variables]]
name = "level_0"
causality = "parameter"
variability = "fixed"
type = "Real"
start = 0.0
unit = "m"
description = "initial level"
provenance = "[proposed] at rest"
'''

CONFIG_H = '''\
/* config.h - ToyLag: one state, x[0] = level (m). */
#ifndef TOY_LAG_CONFIG_H
#define TOY_LAG_CONFIG_H

#define N_STATES 1

typedef struct {
    int unused;
} ModelExtra;

#endif
'''

MODEL_C = '''\
/* model.c - ToyLag: tau dy/dt = gain u - y (the Python twin: plant_emulators/models/toy_lag.py). */
#include "framework.h"

Status model_validate(ModelInstance *m) {
    if (m->v.tau > 0.0) return OK;
    logError(m, "ToyLag: tau = %.17g must be > 0 (time constant, s)", m->v.tau);
    return Error;
}

void model_initialize(ModelInstance *m) { m->x[0] = m->v.level_0; }

void model_parameters_changed(ModelInstance *m) { (void)m; }

void model_begin_substep(ModelInstance *m, double t, double h) { (void)m, (void)t, (void)h; }

void model_derivatives(ModelInstance *m, double t, const double x[], double dx[]) {
    (void)t;
    dx[0] = (m->v.gain * m->v.voltage - x[0]) / m->v.tau;
}

void model_end_substep(ModelInstance *m, double t, double h) { (void)m, (void)t, (void)h; }

void model_update_outputs(ModelInstance *m) { m->v.level = m->x[0]; }
'''

EMULATOR_PY = '''\
"""ToyLag in Python: the twin of fmus/ToyLag/model.c (same expression, same order)."""

from plant_emulators.models import PYTHON_MODELS
from plant_emulators.models.base import PythonPlant
from plant_emulators.plant import PlantError
from plant_emulators.variables import plant_spec


@PYTHON_MODELS.register("ToyLag")
class ToyLag(PythonPlant):
    """tau dy/dt = gain u - y."""

    spec = plant_spec("ToyLag")

    def validate(self):
        super().validate()
        if not self.p["tau"] > 0.0:
            raise PlantError(f"ToyLag: tau = {self.p['tau']!r} must be > 0 (time constant, s)")

    def initialize(self):
        self.x = [self.p["level_0"]]

    def derivatives(self, t, x):
        return [(self.p["gain"] * self.u - x[0]) / self.p["tau"]]

    def output_values(self):
        return (self.x[0],)
'''

PROFILE_PY = '''\
"""ToyLag as the bench sees it: the level read exactly, 10 ms, the voltage within +-10 V."""

from afc_hil.experiment.conditions import Condition, Disturbance, PlantConditions, conditions_pair, exact, frozen, saturation
from afc_hil.profiles.plant_profile import PlantProfile

PROFILE = PlantProfile(
    name="ToyLag",
    conditions=PlantConditions(
        plant="ToyLag",
        conditions=conditions_pair(
            ideal=Condition("ideal", period_s=0.01, sensors=exact("level"), notes="exact level; 10 ms"),
            implementation=Condition("implementation", period_s=0.01, sensors=exact("level"),
                                     actuator=(saturation(-10.0, 10.0),), notes="exact level; 10 ms; +-10 V"),
        ),
        disturbances=frozen(nominal=Disturbance("nominal")),
        output="level", output_units="m",
    ),
    report_columns=("iae", "settling_time", "max_abs_u"),
)
'''

EXPERIMENT_TOML = '''\
# ToyLag's step response: a held voltage from rest.
name = "toy_lag_step"
description = "ToyLag: open-loop step of {voltage} V"
paper_figure = "none"
duration_s = 3.0
seed = 1

[plant]
name = "ToyLag"
backend = "{backend}"

[plant.params]
tau = {tau}
gain = {gain}

[controller]
class = "toy_step:HeldVoltage"
python_path = "."

[controller.params]
voltage = {voltage}

[reference]
kind = "constant"
value = {final}
'''

CONTROLLER_PY = '''\
"""The toy experiment's controller: a held voltage, whatever the plant does."""

from dataclasses import dataclass

from afc_hil.controllers.base import Controller


@dataclass(frozen=True)
class HeldVoltageParams:
    voltage: float = 1.0


class HeldVoltage(Controller):
    plant = "ToyLag"
    Params = HeldVoltageParams

    def reset(self):
        pass

    def compute(self, k, t, sensors, reference):
        return self.params.voltage
'''


@dataclass(frozen=True)
class ToyLagFiles:
    """Where :func:`write_toy_lag` put the toy's four things (and its controller)."""

    fmu_sources: Path  # holds ToyLag/ beside the repository's framework/ and plants
    emulators: Path    # a folder of plant_emulators.models: toy_lag.py
    profiles: Path     # a folder of afc_hil.profiles: toy_lag.py
    experiment: Path   # experiments/toy_lag_step.toml (its controller beside it)


def write_toy_lag(root: Path, repo_fmus: Path, *, tau: float, gain: float, voltage: float,
                  backend: str) -> ToyLagFiles:
    """Write the toy plant's files under ``root``; ``root/fmus`` also links every entry of the
    repository's ``repo_fmus`` (the framework and the four plants), so the fifth plant's folder
    sits beside the others as it would in the repository."""
    fmus = root / "fmus"
    (fmus / "ToyLag").mkdir(parents=True)
    for entry in repo_fmus.iterdir():
        (fmus / entry.name).symlink_to(entry, target_is_directory=entry.is_dir())
    (fmus / "ToyLag" / "variables.toml").write_text(VARIABLES_TOML)
    (fmus / "ToyLag" / "config.h").write_text(CONFIG_H)
    (fmus / "ToyLag" / "model.c").write_text(MODEL_C)
    for folder, text in (("emulators", EMULATOR_PY), ("profiles", PROFILE_PY)):
        (root / folder).mkdir()
        (root / folder / "toy_lag.py").write_text(text)
    experiments = root / "experiments"
    experiments.mkdir()
    (experiments / "toy_step.py").write_text(CONTROLLER_PY)
    experiment = experiments / "toy_lag_step.toml"
    experiment.write_text(EXPERIMENT_TOML.format(tau=tau, gain=gain, voltage=voltage, final=gain * voltage,
                                                 backend=backend))
    return ToyLagFiles(fmus, root / "emulators", root / "profiles", experiment)
