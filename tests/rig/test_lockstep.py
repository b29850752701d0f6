"""Lockstep: the rig and controller nodes over a bus give ``afc-hil run``'s numbers bit for bit.

Over python-can's in-process ``virtual`` bus for every experiment file (both nodes as threads of
the test process), and over ``slcan`` (two processes, the rig an emulated USB-CAN adapter on a
pty, the controller on python-can's own slcan interface) for one experiment of each plant.
Durations are cut to keep the suite short; every tick crosses the bus all the same.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from hil_helpers import EXPERIMENTS, differences, run_cosim, run_hil_subprocess
from afc_hil.cli import main

ALL = sorted(EXPERIMENTS.glob("*.toml"))
ONE_PER_PLANT = ("p97_rip_iafc_known.toml", "p97_tank_iafc.toml", "p97_ballbeam_dafc.toml", "h13_cartpole_dfls.toml")


def _duration(path: Path) -> str:
    return "20" if "tank" in path.name else "1.5"  # the tank's period is 0.25 s: 80 ticks


@pytest.mark.parametrize("experiment", ALL, ids=lambda p: p.stem)
def test_lockstep_over_virtual_equals_cosimulation(experiment: Path, tmp_path: Path) -> None:
    args = ["--duration", _duration(experiment), "--seed", "7"]
    cosim = run_cosim(experiment, tmp_path / "run", *args)
    assert main(["hil", str(experiment), "--transport", "virtual", "--lockstep", "--out", str(tmp_path / "hil"),
                 *args]) == 0
    assert differences(cosim, tmp_path / "hil" / "session.mcap") == []


@pytest.mark.parametrize("name", ONE_PER_PLANT)
def test_lockstep_over_slcan_equals_cosimulation(name: str, tmp_path: Path) -> None:
    experiment = EXPERIMENTS / name
    args = ["--duration", _duration(experiment)]
    cosim = run_cosim(experiment, tmp_path / "run", *args)
    done = run_hil_subprocess(experiment, tmp_path / "hil", "--transport", "slcan", "--lockstep", *args)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert differences(cosim, tmp_path / "hil" / "session.mcap") == []


def test_an_exact_sensor_is_refused_on_the_bus(tmp_path: Path, capsys) -> None:
    # ideal conditions hand the controller exact states: no frame carries them
    code = main(["hil", str(EXPERIMENTS / "p97_rip_lqr.toml"), "--conditions", "ideal", "--transport", "virtual",
                 "--lockstep", "--out", str(tmp_path / "x")])
    assert code == 2
    assert "no digital stage" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_the_tank_over_modbus_equals_cosimulation_and_tracks(tmp_path: Path) -> None:
    experiment = EXPERIMENTS / "p97_tank_iafc.toml"
    args = ["--duration", "40"]  # 160 ticks of 0.25 s
    cosim = run_cosim(experiment, tmp_path / "run", *args)
    done = run_hil_subprocess(experiment, tmp_path / "hil", "--transport", "modbus", "--lockstep", *args)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert differences(cosim, tmp_path / "hil" / "session.mcap") == []
    from afc_hil.sessions.mcap_log import read_session

    ref = read_session(tmp_path / "hil" / "session.mcap").channel("/reference")
    # the level follows V_r = 3 + 3(1 - exp(-t/40)) gal over the bus: 0.045 gal behind at 40 s, 0.074 at most
    assert abs(ref["error"]).max() < 0.1
