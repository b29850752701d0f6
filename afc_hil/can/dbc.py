"""Where each plant's DBC file lives, by the plant's FMU name (design.md "FMU names")."""

from __future__ import annotations

from pathlib import Path

from afc_hil.registry import Registry

DBC_DIR = Path(__file__).with_name("dbc")

PLANT_DBCS: Registry[Path] = Registry("plant DBC")
for _plant, _stem in (
    ("RotaryPendulum", "rotary_pendulum"),
    ("TankProcess", "tank_process"),
    ("BallBeam", "ball_beam"),
    ("CartPole", "cart_pole"),
):
    PLANT_DBCS.register(_plant)(DBC_DIR / f"{_stem}.dbc")


def dbc_path(plant: str) -> Path:
    """The DBC file of ``plant`` (``"RotaryPendulum"``, ``"TankProcess"``, ``"BallBeam"``, ``"CartPole"``)."""
    return PLANT_DBCS.get(plant)
