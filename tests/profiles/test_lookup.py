"""The profiles' lazy table (afc_hil/profiles/__init__.py): names to modules by rule, first use
imports, unknown names listed, and the lower wings reading a plant's data only at run time."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

import afc_hil.profiles
from afc_hil import profiles
from afc_hil.experiment.conditions import CONDITIONS
from afc_hil.profiles import ModuleTable, ProfileError, camel_case, snake_case
from afc_hil.reproduction.sections import DEFAULT_COLUMNS, REPORT_COLUMNS
from afc_hil.review.figures import FIGURE_STYLES, FigureStyle
from afc_hil.review.metrics import PLANT_METRICS
from plant_emulators.models import python_model

ROOT = Path(__file__).resolve().parents[2]
BENCH_PLANTS = ["BallBeam", "CartPole", "RotaryPendulum", "TankProcess"]


@pytest.mark.parametrize("name, module", [("RotaryPendulum", "rotary_pendulum"), ("TankProcess", "tank_process"),
                                          ("BallBeam", "ball_beam"), ("CartPole", "cart_pole"), ("ToyLag", "toy_lag"),
                                          ("Pt1Lag", "pt1_lag")])
def test_the_rule_maps_camel_case_to_snake_case_and_back(name: str, module: str) -> None:
    assert snake_case(name) == module and camel_case(module) == name


def test_each_bench_plant_has_one_profile_holding_all_its_pieces() -> None:
    assert profiles.profile_names() == BENCH_PLANTS
    for name in BENCH_PLANTS:
        p = profiles.profile(name)
        assert type(p).__name__ == "PlantProfile" and p.name == name and p.conditions.plant == name
        assert CONDITIONS.get(name) is p.conditions and FIGURE_STYLES.get(name) is p.figure_style
        assert REPORT_COLUMNS.get(name) is p.report_columns
        assert p.bus_frames == ROOT / "afc_hil" / "can" / "dbc" / f"{snake_case(name)}.dbc"
    # what the five registries held before, now in the profiles
    assert PLANT_METRICS.names() == ["CartPole", "RotaryPendulum", "TankProcess"]  # the ball has none
    assert "BallBeam" not in PLANT_METRICS and REPORT_COLUMNS.get("BallBeam") == DEFAULT_COLUMNS
    assert REPORT_COLUMNS.get("TankProcess")[-2:] == ("input_total_variation", "beta_hat_relative_error")
    assert FIGURE_STYLES.get("RotaryPendulum") == FigureStyle(horizon_s=6.0, wrapped=("pend_angle",))
    assert FIGURE_STYLES.get("TankProcess") == FigureStyle()
    assert PLANT_METRICS.get("RotaryPendulum").units["base_rate_final"] == "{base_rate}"


@pytest.mark.parametrize("name", ["NoSuchPlant", "ball_beam", "PlantProfile", "", "../x", "Ball.Beam"])
def test_an_unknown_name_lists_the_profiles_there_are(name: str) -> None:
    with pytest.raises(KeyError, match=r"unknown plant profile .*\(known: BallBeam, CartPole, RotaryPendulum, "
                                       r"TankProcess;"):
        profiles.profile(name)
    assert name not in CONDITIONS and profiles.find_profile(name) is None
    with pytest.raises(KeyError, match=r"unknown plant conditions .*known: BallBeam, CartPole, RotaryPendulum, "
                                       r"TankProcess\)"):
        CONDITIONS.get(name)


def test_an_unknown_emulator_lists_the_emulators_there_are() -> None:
    with pytest.raises(KeyError, match=r"unknown Python plant model 'Base' \(known: BallBeam, CartPole, "
                                       r"RotaryPendulum, TankProcess; a plant's name is CamelCase"):
        python_model("Base")  # models/base.py is the common part, not a plant
    assert python_model("TankProcess").__name__ == "TankProcess"


def test_a_module_whose_profile_names_another_plant_is_refused(tmp_path: Path,
                                                               monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "wrong_name.py").write_text("from afc_hil.profiles.tank_process import PROFILE\n")
    (tmp_path / "no_profile.py").write_text("X = 1\n")
    monkeypatch.setattr(afc_hil.profiles, "__path__", [*afc_hil.profiles.__path__, str(tmp_path)])
    try:
        with pytest.raises(ProfileError, match=r"wrong_name\.py: PROFILE must be the PlantProfile of 'WrongName', "
                                               r"got 'TankProcess'"):
            profiles.profile("WrongName")
        with pytest.raises(ProfileError, match=r"no_profile\.py: PROFILE must be the PlantProfile of 'NoProfile'"):
            "NoProfile" in CONDITIONS
    finally:
        for name in ("afc_hil.profiles.wrong_name", "afc_hil.profiles.no_profile"):
            sys.modules.pop(name, None)


def test_a_table_reads_its_package_path_at_each_call(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    table = ModuleTable("afc_hil.profiles", "plant profile", helpers=("plant_profile",))
    assert "ExtraPlant" not in table
    (tmp_path / "extra_plant.py").write_text("VALUE = 42\n")
    monkeypatch.setattr(afc_hil.profiles, "__path__", [*afc_hil.profiles.__path__, str(tmp_path)])
    try:
        assert table.module("ExtraPlant").VALUE == 42 and "ExtraPlant" in table.names()
        assert "PlantProfile" not in table.names() and "PlantProfile" not in table
    finally:
        sys.modules.pop("afc_hil.profiles.extra_plant", None)


def test_the_lower_wings_import_no_profile_until_a_plant_is_asked_for() -> None:
    code = ("import sys\n"
            "import afc_hil.experiment.loading, afc_hil.experiment.runner, afc_hil.review.outputs\n"
            "from afc_hil.experiment.conditions import CONDITIONS\n"
            "print(sorted(m for m in sys.modules if m.startswith('afc_hil.profiles.')))\n"
            "CONDITIONS.get('BallBeam')\n"
            "print(sorted(m for m in sys.modules if m.startswith('afc_hil.profiles.')))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    before, after = done.stdout.splitlines()
    assert before == "[]"  # experiment and review hold no plant's data until they ask
    assert after == "['afc_hil.profiles.ball_beam', 'afc_hil.profiles.plant_profile']"


def test_the_photodiode_pitch_is_written_once() -> None:
    from afc_hil.profiles.ball_beam import diode_units
    from plant_emulators.models.ball_beam import DIODE_PITCH_M

    assert diode_units(5 * DIODE_PITCH_M) == 5.0
    value = re.compile(r"^\s*\w+(\s*:[^=\n]+)?\s*=\s*0\.01905\b", re.MULTILINE)  # a name bound to the number
    literal = [str(p.relative_to(ROOT)) for pkg in ("afc_hil", "plant_emulators") for p in (ROOT / pkg).rglob("*.py")
               if value.search(p.read_text())]
    assert literal == ["plant_emulators/models/ball_beam.py"]
