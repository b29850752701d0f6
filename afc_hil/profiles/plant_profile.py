"""What a plant's profile holds: :class:`PlantProfile`.

Each plant's module in this package (``afc_hil/profiles/<snake_name>.py``) defines one,
``PROFILE = PlantProfile(...)``; :func:`afc_hil.profiles.profile` finds it by the plant's name.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from afc_hil.experiment.conditions import PlantConditions
from afc_hil.profiles import snake_case
from afc_hil.review.figure_style import FigureStyle
from afc_hil.review.metrics import PlantMetrics

#: Where the plants' bus frames are: ``<DBC_DIR>/<snake_name>.dbc`` (afc_hil/can/dbc/).
DBC_DIR = Path(__file__).resolve().parents[1] / "can" / "dbc"

#: Columns of a plant's table in the reproduction report, unless its profile names others.
DEFAULT_REPORT_COLUMNS = ("iae", "rms_error", "max_abs_error", "settling_time", "overshoot", "steady_state_error",
                          "control_energy", "max_abs_u", "mean_u", "saturated_fraction")


@dataclass(frozen=True)
class PlantProfile:
    """Everything the bench knows about one plant beyond its physics.

    Attributes
    ----------
    name : str
        The plant's name (``RotaryPendulum``): its FMU folder ``fmus/<name>/``, its emulator
        ``plant_emulators/models/<snake_name>.py``, this profile's module
        ``afc_hil/profiles/<snake_name>.py``.
    conditions : PlantConditions
        Its conditions table ("ideal", "implementation"), disturbances and reference output.
    metrics : PlantMetrics or None
        Where its metrics window starts and its own metrics (None: the common metrics only,
        window from t = 0).
    report_columns : tuple of str
        The metrics in its table of the reproduction report.
    figure_style : FigureStyle
        How its sessions are drawn.
    bus_frames : Path
        Its CAN frames (a DBC file); default ``afc_hil/can/dbc/<snake_name>.dbc``.
    """

    name: str
    conditions: PlantConditions
    metrics: PlantMetrics | None = None
    report_columns: tuple[str, ...] = DEFAULT_REPORT_COLUMNS
    figure_style: FigureStyle = FigureStyle()
    bus_frames: Path | None = None

    def __post_init__(self) -> None:
        if self.conditions.plant != self.name:
            raise ValueError(f"profile {self.name!r}: its conditions are {self.conditions.plant!r}'s")
        if self.bus_frames is None:
            object.__setattr__(self, "bus_frames", DBC_DIR / f"{snake_case(self.name)}.dbc")
