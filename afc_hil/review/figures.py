"""One figure per session, in the style of [P97]'s result figures (Figs. 2–3, 5–8, 10–11,
14–15): the output and its reference on top, the other states below, the control input
(commanded and applied, with the actuator limits) at the bottom; time on a shared axis.

[P97] plots the pendulum's first 6 s, swing-up included (models.md A.1); a plant sets such
choices by registering a :class:`FigureStyle` in ``FIGURE_STYLES``. Every axis is labelled
with its variable and unit (from the plant's variables table; the output in the reference's
units, e.g. diode for the ball). The ball and beam also shows the measured photodiode index
(``/sensors`` ``ball_diode``) over the true position, so its quantization and spikes show.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from afc_hil.registry import Registry  # noqa: E402

from afc_hil.review.metrics import wrap_angle  # noqa: E402
from afc_hil.sessions.data import SessionData  # noqa: E402


@dataclass(frozen=True)
class FigureStyle:
    """How a plant's sessions are drawn.

    Attributes
    ----------
    horizon_s : float or None
        Draw only ``t <= horizon_s`` (None: the whole run).
    wrapped : tuple of str
        ``/plant/state`` fields drawn wrapped to (−π, π] (continuous angles).
    measured : tuple of str
        ``/sensors`` fields drawn (as held samples) on the output's axes, in its units.
    """

    horizon_s: float | None = None
    wrapped: tuple[str, ...] = ()
    measured: tuple[str, ...] = ()


#: Figure styles by plant name; a plant without one gets ``FigureStyle()``.
FIGURE_STYLES: Registry = Registry("figure style")
FIGURE_STYLES.register("RotaryPendulum")(FigureStyle(horizon_s=6.0, wrapped=("pend_angle",)))
FIGURE_STYLES.register("BallBeam")(FigureStyle(measured=("ball_diode",)))


@dataclass(frozen=True)
class PlantLabels:
    """Units of a plant's variables by name and the name of its input, from its variables table."""

    units: dict[str, str]
    input_name: str = "u"

    @classmethod
    def of(cls, plant: str) -> "PlantLabels":
        """The labels of ``plant`` (no units, input "u", for a plant without a variables table)."""
        from plant_emulators.variables import plant_spec

        try:
            spec = plant_spec(plant)
        except (KeyError, FileNotFoundError, ValueError):
            return cls({})
        inputs = spec.input_names
        return cls({v.name: v.unit for v in spec.variables if v.unit}, inputs[0] if inputs else "u")

    def label(self, name: str) -> str:
        return axis_label(name, self.units.get(name, ""))


def axis_label(name: str, unit: str) -> str:
    """``name (unit)``, or the bare name when the unit is unknown."""
    return f"{name} ({unit})" if unit else name


def session_heading(metadata: Mapping[str, str]) -> str:
    """``plant · controller · conditions · disturbance`` of a session ("?" for a missing one)."""
    return " · ".join(metadata.get(k, "?") for k in ("plant", "controller", "conditions", "disturbance"))


def figure_title(data: SessionData) -> str:
    """:func:`session_heading` and the paper figure reproduced."""
    md = data.metadata
    head = session_heading(md)
    paper = md.get("paper_figure", "")
    return f"{head}\n(cf. {paper})" if paper and paper != "none" else head


def _style(data: SessionData) -> FigureStyle:
    plant = data.metadata.get("plant", "")
    return FIGURE_STYLES.get(plant) if plant in FIGURE_STYLES else FigureStyle()


def _limit(data: SessionData, key: str) -> float:
    try:
        return float(data.metadata.get(key, "nan"))
    except ValueError:
        return math.nan


def _plot_output(ax, data: SessionData, keep: np.ndarray, style: FigureStyle) -> None:
    ref = data.channel("/reference")
    name, units = data.metadata.get("output_name", "y"), data.metadata.get("output_units", "")
    y = wrap_angle(ref["y"]) if name in style.wrapped else ref["y"]
    ax.plot(ref["t"][keep], y[keep], lw=1.2, label=f"{name} (true)")
    _plot_measured(ax, data, style)
    ax.plot(ref["t"][keep], ref["value"][keep], "--", lw=1.0, label="reference")
    ax.set_ylabel(axis_label(name, units), fontsize=8)
    ax.legend(loc="best", fontsize=7)


def _plot_measured(ax, data: SessionData, style: FigureStyle) -> None:
    """The sensors of ``style.measured`` as held samples (what the controller received)."""
    sensors = data.channel("/sensors") if "/sensors" in data.channels else {}
    keep = _keep(sensors["t"], style) if "t" in sensors else None
    for name in style.measured:
        if name in sensors:
            ax.plot(sensors["t"][keep], sensors[name][keep], lw=0.7, drawstyle="steps-post", alpha=0.8,
                    label=f"{name} (measured)")


def _plot_states(axes, data: SessionData, style: FigureStyle, labels: PlantLabels) -> None:
    state = data.channel("/plant/state")
    keep = _keep(state["t"], style)
    others = [f for f in state if f not in ("t", data.metadata.get("output_name"))]
    for ax, name in zip(axes, others):
        values = wrap_angle(state[name]) if name in style.wrapped else state[name]
        ax.plot(state["t"][keep], values[keep], lw=1.0)
        ax.set_ylabel(labels.label(name), fontsize=8)


def _plot_input(ax, data: SessionData, style: FigureStyle, labels: PlantLabels) -> None:
    control = data.channel("/control")
    keep = _keep(control["t"], style)
    t = control["t"][keep]
    ax.plot(t, control["u"][keep], lw=0.8, alpha=0.7, label="u commanded")
    ax.plot(t, control["u_applied"][keep], lw=1.0, label="u applied")
    for key in ("u_min", "u_max"):
        limit = _limit(data, key)
        if math.isfinite(limit):
            ax.axhline(limit, color="0.5", lw=0.6, ls=":")
    _shade_modes(ax, t, control["mode"][keep])
    ax.set_ylabel(labels.label(labels.input_name), fontsize=8)
    ax.set_xlabel("time (s)")
    ax.legend(loc="best", fontsize=7)


def _shade_modes(ax, t: np.ndarray, modes: np.ndarray) -> None:
    """Grey background where the mode is not the main one (swing-up, safe)."""
    shaded = np.isin(modes, ("swing_up", "safe"))
    if not shaded.any():
        return
    ax.fill_between(t, 0, 1, where=shaded, color="0.85", transform=ax.get_xaxis_transform(),
                    label="swing-up / safe")


def _keep(t: np.ndarray, style: FigureStyle) -> np.ndarray:
    return t <= style.horizon_s + 1e-9 if style.horizon_s is not None else np.ones(len(t), dtype=bool)


def session_figure(data: SessionData, path: str | Path) -> Path:
    """Draw one session (see the module docstring) and save it to ``path`` (PNG, SVG, PDF).

    Returns
    -------
    Path
        The file written.
    """
    style = _style(data)
    state = data.channel("/plant/state")
    n_states = len([f for f in state if f not in ("t", data.metadata.get("output_name"))])
    fig, axes = plt.subplots(2 + n_states, 1, sharex=True, figsize=(7.0, 2.0 + 1.3 * (2 + n_states)),
                             constrained_layout=True)
    try:
        ref_t = data.channel("/reference")["t"]
        _plot_output(axes[0], data, _keep(ref_t, style), style)
        labels = PlantLabels.of(data.metadata.get("plant", ""))
        _plot_states(axes[1:-1], data, style, labels)
        _plot_input(axes[-1], data, style, labels)
        for ax in axes:
            ax.grid(True, lw=0.3)
        fig.suptitle(figure_title(data), fontsize=9)
        path = Path(path)
        fig.savefig(path, dpi=110)
    finally:
        plt.close(fig)
    return path
