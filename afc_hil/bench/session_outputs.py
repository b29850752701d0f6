"""What a finished session leaves behind: ``metrics.json``, the figure, a metrics table.

Shared by ``afc-hil run``, ``afc-hil review`` and the reproduction report, so the three
show the same numbers in the same way.
"""

from __future__ import annotations

import math
from pathlib import Path

from rich.table import Table

from .figures import session_figure
from .metrics import compute_metrics, metrics_json
from .session_data import SessionData

#: Units of the metrics, for tables (``out`` = the output's units, ``in`` = the input's).
_UNITS = {
    "iae": "out·s", "ise": "out²·s", "rms_error": "out", "max_abs_error": "out", "settling_time": "s",
    "overshoot": "of step", "steady_state_error": "out", "control_energy": "in²·s", "max_abs_u": "in",
    "mean_u": "in", "saturated_fraction": "of ticks", "time_to_first_saturation": "s", "caught_at": "s",
    "base_drift": "rad", "base_excursion_final": "rad", "base_rate_final": "rad/s", "window_start": "s", "max_abs_angle_after_catch": "rad",
}


def format_metric(value: object) -> str:
    """A metric for a table: booleans as yes/no, NaN as "—", floats to 4 significant digits."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "—" if math.isnan(value) else f"{value:.4g}"
    return str(value)


def metrics_table(metrics: dict, title: str = "metrics") -> Table:
    """The metrics as a rich table (name, value, unit)."""
    table = Table(title=title)
    table.add_column("metric")
    table.add_column("value", justify="right")
    table.add_column("unit")
    for name in sorted(metrics):
        table.add_row(name, format_metric(metrics[name]), _UNITS.get(name, ""))
    return table


def write_outputs(data: SessionData, out_dir: Path) -> tuple[dict, Path, Path]:
    """Compute the metrics, write ``metrics.json`` and ``figure.png`` into ``out_dir``.

    Returns
    -------
    (metrics, metrics_path, figure_path)
    """
    metrics = compute_metrics(data)
    metrics_path = out_dir / "metrics.json"
    metrics_path.write_text(metrics_json(metrics) + "\n")
    figure_path = session_figure(data, out_dir / "figure.png")
    return metrics, metrics_path, figure_path
