"""The implementation encoders of the rotary pendulum and the cart-pole power on at a random
fraction of a count, drawn from each encoder's own seeded stream (docs/instruments.md)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import run_experiment
from plant_emulators.instruments import instrument_rng

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
STEP_RAD = 2 * math.pi / 4096  # one count of the 4096-count encoder [proposed] models.md A.11


def _reading_error(file: str, sensor: str, seed: int, disturbance: str = "nominal") -> np.ndarray:
    """Encoder reading minus the true angle change since power-on (rad), tick by tick."""
    data = run_experiment(load_experiment(EXPERIMENTS / file), "implementation", disturbance,
                          duration=0.3, seed=seed)
    truth = np.asarray(data.channel("/plant/state")[sensor])
    return np.asarray(data.channel("/sensors")[sensor]) - truth


@pytest.mark.parametrize("file, sensor, disturbance", [
    ("p97_rip_lqr.toml", "pend_angle", "water"),
    ("p97_rip_lqr.toml", "base_angle", "water"),
    ("h13_cartpole_dfls.toml", "pole_angle", "nominal"),
])
def test_the_reading_error_lies_in_the_count_set_by_the_seeded_phase(file, sensor, disturbance):
    errors = {}
    for seed in (1, 2):
        phase = instrument_rng(seed, f"sensor/{sensor}/encoder#0").random()  # rebuilt independently
        err = _reading_error(file, sensor, seed, disturbance)
        assert np.all(err > (phase - 1.0) * STEP_RAD - 1e-12) and np.all(err <= phase * STEP_RAD + 1e-12)
        assert np.max(np.abs(err)) < STEP_RAD  # within one count of the true angle change
        errors[seed] = err
    assert not np.array_equal(errors[1], errors[2])  # the water run now has a random source
    assert np.array_equal(errors[1], _reading_error(file, sensor, 1, disturbance))  # reproducible
