"""Adding a fifth plant touches four places only (issue 7's done-criterion): its FMU folder,
its Python emulator, its profile and its experiment file.

The toy lag of :mod:`toy_lag_files` is written to a temporary folder and the registries are
pointed at it through their search paths only: the plant sources root the build and the
variables tables are read from (``plant_emulators.variables.FMU_SOURCE_DIR``), and the
``__path__`` of ``plant_emulators.models`` and of ``afc_hil.profiles``. No registry is edited.
Its FMU is built by the project's build step, its experiment run by ``run_experiment`` in
both back ends, and the step response checked against y(t) = g (1 − e^(−t/τ)) u.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

import afc_hil.profiles
import plant_emulators.models
from afc_hil import profiles
from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import run_experiment
from afc_hil.review.metrics import compute_metrics
from plant_emulators import variables
from plant_emulators.fmu.build import FMI_VERSIONS, build_fmu, fmu_file, plant_names
from plant_emulators.models import python_model

sys.path.insert(0, str(Path(__file__).parent))
from toy_lag_files import ToyLagFiles, write_toy_lag  # noqa: E402

TAU_S, GAIN, VOLTAGE = 0.4, 1.5, 2.0
#: RK4 at 1 ms on a 0.4 s lag: the local error is ~(h/τ)^5/120 ≈ 1e-15 of the level.
CLOSED_FORM_TOL = 1e-10
TOY_MODULES = ("plant_emulators.models.toy_lag", "afc_hil.profiles.toy_lag", "toy_step")


@pytest.fixture
def toy_lag(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> ToyLagFiles:
    files = write_toy_lag(tmp_path / "repo", variables.FMU_SOURCE_DIR, tau=TAU_S, gain=GAIN, voltage=VOLTAGE,
                          backend="fmu2")
    monkeypatch.setattr(variables, "FMU_SOURCE_DIR", files.fmu_sources)
    monkeypatch.setattr(plant_emulators.models, "__path__", [*plant_emulators.models.__path__, str(files.emulators)])
    monkeypatch.setattr(afc_hil.profiles, "__path__", [*afc_hil.profiles.__path__, str(files.profiles)])
    monkeypatch.setenv("AFC_HIL_FMU_DIR", str(tmp_path / "built"))
    yield files
    for name in TOY_MODULES:
        sys.modules.pop(name, None)
    variables.plant_spec.cache_clear()  # it read ToyLag's table from the temporary root


def step_response(t: np.ndarray) -> np.ndarray:
    """y(t) = g (1 − e^(−t/τ)) u: the lag's response from rest to a held u."""
    return GAIN * (1.0 - np.exp(-t / TAU_S)) * VOLTAGE


def test_the_four_places_are_found_by_name(toy_lag: ToyLagFiles) -> None:
    assert "ToyLag" in plant_names()  # fmus/ToyLag/ beside the four plants
    assert {"RotaryPendulum", "TankProcess", "BallBeam", "CartPole"} <= set(plant_names())
    assert python_model("ToyLag").__module__ == "plant_emulators.models.toy_lag"
    toy = profiles.profile("ToyLag")
    assert toy.conditions.output == "level" and toy.metrics is None
    assert toy.report_columns == ("iae", "settling_time", "max_abs_u")
    assert toy.bus_frames.name == "toy_lag.dbc" and toy.bus_frames.parent.name == "dbc"
    assert profiles.profile_names() == ["BallBeam", "CartPole", "RotaryPendulum", "TankProcess", "ToyLag"]
    assert load_experiment(toy_lag.experiment).plant_conditions == toy.conditions


def test_its_fmu_builds_with_the_projects_build_step(toy_lag: ToyLagFiles, tmp_path: Path) -> None:
    out = tmp_path / "built"
    for version in FMI_VERSIONS:
        first = build_fmu("ToyLag", out, version)
        assert first.built and first.path == fmu_file(out, "ToyLag", version) and first.path.stat().st_size > 0
        assert not build_fmu("ToyLag", out, version).built  # up to date: the stamp matches


def _run(exp, backend: str):
    data = run_experiment(exp, conditions="implementation", backend=backend)
    state = data.channel("/plant/state")
    return data, state["t"], state["level"]


def test_both_back_ends_give_the_closed_form_step_response_and_agree(toy_lag: ToyLagFiles) -> None:
    exp = load_experiment(toy_lag.experiment)
    runs = {backend: _run(exp, backend) for backend in ("python", "fmu2", "fmu3")}
    for backend, (data, t, level) in runs.items():
        assert data.metadata["plant_backend"] == backend
        assert len(t) == 300 and t[-1] == pytest.approx(2.99)
        assert np.max(np.abs(level - step_response(t))) < CLOSED_FORM_TOL * GAIN * VOLTAGE, backend
        np.testing.assert_array_equal(data.channel("/control")["u_applied"], VOLTAGE)
    _, t_py, level_py = runs["python"]
    for backend in ("fmu2", "fmu3"):
        _, t_fmu, level_fmu = runs[backend]
        np.testing.assert_array_equal(t_fmu, t_py)
        assert np.max(np.abs(level_fmu - level_py)) <= 1e-14, backend


def test_its_metrics_follow_its_profile_and_the_closed_form(toy_lag: ToyLagFiles) -> None:
    data, t, _ = _run(load_experiment(toy_lag.experiment), "python")
    metrics = compute_metrics(data)
    # 2 % band of the step g·u: |e| = g u e^(−t/τ) <= 0.02 g u from t = τ ln 50 on (the first tick after)
    settle = TAU_S * math.log(50.0)
    assert settle <= metrics["settling_time"] < settle + 0.01
    assert metrics["max_abs_u"] == VOLTAGE and metrics["window_start"] == 0.0
    assert not any(k in metrics for k in ("caught_at", "beta_hat_final"))  # no other plant's extras
    # iae = ∫ g u e^(−t/τ) dt over [0, T] = g u τ (1 − e^(−T/τ)), trapezoidal at 10 ms
    exact_iae = GAIN * VOLTAGE * TAU_S * (1.0 - math.exp(-t[-1] / TAU_S))
    assert metrics["iae"] == pytest.approx(exact_iae, rel=1e-3)


def test_an_unknown_plant_lists_the_five(toy_lag: ToyLagFiles) -> None:
    with pytest.raises(KeyError, match=r"unknown plant profile 'ToyLog' \(known: BallBeam, CartPole, "
                                       r"RotaryPendulum, TankProcess, ToyLag; its module would be "
                                       r"afc_hil\.profiles\.toy_log\)"):
        profiles.profile("ToyLog")
    with pytest.raises(KeyError, match=r"unknown Python plant model 'ToyLog' \(known: .*TankProcess, ToyLag;"):
        python_model("ToyLog")
