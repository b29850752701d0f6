"""The DBC files shipped in ``afc_hil/can/dbc/``, by plant (FMU) name: ``rotary_pendulum.dbc`` is
``RotaryPendulum``'s (the folder is read, no list names the plants). A plant's profile names the
DBC its nodes use (``PlantProfile.bus_frames``, by default this folder's file)."""

from __future__ import annotations

from pathlib import Path

from afc_hil.registry import Registry

DBC_DIR = Path(__file__).with_name("dbc")

PLANT_DBCS: Registry[Path] = Registry("plant DBC")
for _file in sorted(DBC_DIR.glob("*.dbc")):
    PLANT_DBCS.register("".join(word.capitalize() for word in _file.stem.split("_")))(_file)


def dbc_path(plant: str) -> Path:
    """The DBC file of ``plant`` (``"RotaryPendulum"``, ``"TankProcess"``, ``"BallBeam"``, ``"CartPole"``)."""
    return PLANT_DBCS.get(plant)
