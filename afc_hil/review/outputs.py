"""What a finished session leaves behind: ``metrics.json``, the figure, a metrics table.

Shared by ``afc-hil run``, ``afc-hil review`` and the reproduction report, so the three
show the same numbers in the same way, in the units of the plant's variables table and the
condition (V, V²·s, rad·s, gal·s, diode·s, N ...: :class:`MetricUnits`).
"""

from __future__ import annotations

import json
import math
import re
import string
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from rich.table import Table

from afc_hil.review.metrics import compute_metrics, metrics_json
from afc_hil.sessions.data import SessionData

# afc_hil.review.figures (matplotlib, ~0.4 s to import) is imported where a figure or an old
# session's labels are needed, not with this module: a sweep worker only needs the units.

_STEP_SUFFIX = re.compile(r"_step\d+$")
_STEP_AT = re.compile(r"^step\d+_at$")


def _squared(unit: str) -> str:
    """``rad`` -> ``rad²``, ``rad/s`` -> ``(rad/s)²``."""
    return "" if not unit else f"{unit}²" if unit.isalnum() else f"({unit})²"


@dataclass(frozen=True)
class MetricUnits:
    """The units a session's metrics are in, from its metadata and the plant's variables table.

    ``output`` is the reference's unit (``output_units``: rad, gal, diode), ``input`` the
    plant input's (``input_units``: V, N, rad), ``variables`` every variable's unit
    (``variable_units``); a session written before these keys existed takes the input's and
    the variables' units from the plant's variables table.
    """

    output: str
    input: str
    variables: Mapping[str, str]
    plant_units: Mapping[str, str]

    @classmethod
    def of(cls, metadata: Mapping[str, str]) -> "MetricUnits":
        from afc_hil.review.metrics import PLANT_METRICS

        plant = metadata.get("plant", "")
        if metadata.get("variable_units") and "input_units" in metadata:
            variables, input_units = json.loads(metadata["variable_units"]), metadata["input_units"]
        else:  # a session written before these keys existed: the plant's variables table
            from afc_hil.review.figures import PlantLabels

            labels = PlantLabels.of(plant)
            variables = json.loads(metadata["variable_units"]) if metadata.get("variable_units") else labels.units
            input_units = metadata.get("input_units", labels.units.get(labels.input_name, ""))
        extra = PLANT_METRICS.get(plant) if plant in PLANT_METRICS else None
        return cls(metadata.get("output_units", ""), input_units, variables, dict(getattr(extra, "units", {})))

    def template(self, metric: str) -> str | None:
        from afc_hil.review.metrics import METRIC_UNITS

        if metric in self.plant_units:
            return self.plant_units[metric]
        base = "step_at" if _STEP_AT.match(metric) else _STEP_SUFFIX.sub("", metric)
        return METRIC_UNITS.get(base)

    def unit(self, metric: str) -> str:
        """The metric's unit ("" if it has none or a unit it needs is unknown)."""
        template = self.template(metric)
        if not template:
            return ""
        values = {**self.variables, "out": self.output, "in": self.input, "out2": _squared(self.output),
                  "in2": _squared(self.input)}
        fields = [f for _, f, _, _ in string.Formatter().parse(template) if f]
        if any(not values.get(f) for f in fields):
            return ""
        return template.format(**values)


def format_metric(value: object) -> str:
    """A metric for a table: booleans as yes/no, NaN as "—", floats to 4 significant digits."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "—" if math.isnan(value) else f"{value:.4g}"
    return str(value)


def metrics_table(metrics: dict, metadata: Mapping[str, str], title: str = "metrics") -> Table:
    """The metrics as a rich table (name, value, unit), units from the session's ``metadata``."""
    units = MetricUnits.of(metadata)
    table = Table(title=title)
    table.add_column("metric")
    table.add_column("value", justify="right")
    table.add_column("unit")
    for name in sorted(metrics):
        table.add_row(name, format_metric(metrics[name]), units.unit(name))
    return table


def write_outputs(data: SessionData, out_dir: Path) -> tuple[dict, Path, Path]:
    """Compute the metrics, write ``metrics.json`` and ``figure.png`` into ``out_dir``, each
    under a temporary name renamed into place when whole (:mod:`afc_hil.sessions.atomic`).

    Returns
    -------
    (metrics, metrics_path, figure_path)
    """
    from afc_hil.review.figures import session_figure
    from afc_hil.sessions.atomic import atomic_path, atomic_write_text

    metrics = compute_metrics(data)
    metrics_path = atomic_write_text(out_dir / "metrics.json", metrics_json(metrics) + "\n")
    figure_path = out_dir / "figure.png"
    with atomic_path(figure_path) as temporary:
        session_figure(data, temporary)
    return metrics, metrics_path, figure_path
