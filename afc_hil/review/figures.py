"""One figure per session, in the style of [P97]'s result figures (Figs. 2–3, 5–8, 10–11,
14–15): the output and its reference on top, the other states below, the control input
(commanded and applied, with the actuator limits) at the bottom; time on a shared axis.

The whole run is drawn (the x axis spans 0 to the session's ``duration_s``). [P97] plots the
pendulum's first 6 s, swing-up included (models.md A.1); a plant says so by the ``horizon_s``
of its profile's ``figure_style`` (a :class:`FigureStyle`, read through ``FIGURE_STYLES``),
which is marked by a dotted vertical line and named on the time axis, never used to cut the run. Every axis is labelled
with its variable and unit (from the plant's variables table; the output in the reference's
units, e.g. diode for the ball). Angles drawn wrapped to (−π, π] are broken where they wrap
(:func:`break_at_wraps`), so the swing-up draws no vertical jumps at ±π. What the controller
received (``/sensors``) is drawn as a thin step line beside the true value: every sensor
field named like a state, and the style's ``measured`` fields (the ball's photodiode index)
on the output's axes. The input panel draws the applied input as a thick translucent line
under the commanded one, the actuator's limits (the session's ``u_min``/``u_max``) in the
legend. The title names the session's own panel of the paper figure (:func:`panel_figure`).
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

from afc_hil.profiles import ProfileField
from afc_hil.review.figure_style import FigureStyle  # noqa: E402,F401  (the profiles' type, re-exported)

from afc_hil.review.metrics import wrap_angle  # noqa: E402
from afc_hil.sessions.data import SessionData  # noqa: E402


#: Figure styles by plant name; a plant without one gets ``FigureStyle()``.
FIGURE_STYLES = ProfileField("figure style", "figure_style")  # each plant's profile's figure_style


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


def panel_figure(metadata: Mapping[str, str]) -> str:
    """The paper figure of this session's own panel, e.g. ``[P97] Fig. 6(c)``.

    The experiment file (the session's ``experiment_toml``) maps (conditions, disturbance)
    to a panel in its ``[[panels]]`` table (a panel without a disturbance is the nominal
    run's, as docs/experiments.md says); the panel's figure is prefixed with the paper's
    tag of ``paper_figure`` (``[P97]``). Without a matching panel: ``paper_figure`` as it is
    ("" when it is missing or "none").
    """
    import tomllib

    paper = metadata.get("paper_figure", "")
    paper = "" if paper == "none" else paper
    try:
        panels = tomllib.loads(metadata.get("experiment_toml", "")).get("panels", [])
    except tomllib.TOMLDecodeError:
        return paper
    key = (metadata.get("conditions"), metadata.get("disturbance"))
    figure = next((p.get("figure", "") for p in panels if isinstance(p, Mapping)
                   and (p.get("conditions"), p.get("disturbance", "nominal")) == key), "")
    if not figure:
        return paper
    tag = paper.split("]", 1)[0] + "]" if paper.startswith("[") and "]" in paper else ""
    return f"{tag} {figure}".strip() if tag and not figure.startswith("[") else figure


def figure_title(data: SessionData) -> str:
    """:func:`session_heading` and the paper figure of the session's own panel."""
    head = session_heading(data.metadata)
    paper = panel_figure(data.metadata)
    return f"{head}\n(cf. {paper})" if paper else head


def _style(data: SessionData) -> FigureStyle:
    plant = data.metadata.get("plant", "")
    return FIGURE_STYLES.get(plant) if plant in FIGURE_STYLES else FigureStyle()


def _limit(data: SessionData, key: str) -> float:
    try:
        return float(data.metadata.get(key, "nan"))
    except ValueError:
        return math.nan


def break_at_wraps(t: np.ndarray, y: np.ndarray, jump: float = math.pi) -> tuple[np.ndarray, np.ndarray]:
    """``(t, y)`` with a NaN sample inserted wherever consecutive samples jump by more than ``jump``.

    A wrapped angle y ∈ (−π, π] that crosses ±π jumps by about 2π between two samples; a
    NaN between them (at the midpoint time) breaks the drawn line there: a NaN follows
    sample k when ``|y[k+1] − y[k]| > jump``.

    Returns
    -------
    (t, y) : tuple of ndarray
        The samples with one NaN inserted per jump (float arrays; unchanged if none).
    """
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    jumps = np.flatnonzero(np.abs(np.diff(y)) > jump) + 1
    if not len(jumps):
        return t, y
    mid = 0.5 * (t[jumps - 1] + t[jumps])
    return np.insert(t, jumps, mid), np.insert(y, jumps, np.nan)


def _trace(t: np.ndarray, values: np.ndarray, wrapped: bool) -> tuple[np.ndarray, np.ndarray]:
    """A variable as drawn: wrapped to (−π, π] and broken at the wraps, or as recorded."""
    return break_at_wraps(t, wrap_angle(values)) if wrapped else (t, values)


def _sensors(data: SessionData) -> Mapping[str, np.ndarray]:
    return data.channel("/sensors") if "/sensors" in data.channels else {}


def _plot_measured(ax, data: SessionData, names, style: FigureStyle) -> None:
    """The sensors ``names`` as thin held samples: what the controller received."""
    sensors = _sensors(data)
    for name in names:
        if name in sensors and "t" in sensors:
            t, v = _trace(sensors["t"], sensors[name], name in style.wrapped)
            ax.plot(t, v, lw=0.6, drawstyle="steps-post", color="tab:red", alpha=0.9,
                    label=f"{name} (measured: /sensors)")


def _plot_output(ax, data: SessionData, style: FigureStyle) -> None:
    ref = data.channel("/reference")
    name, units = data.metadata.get("output_name", "y"), data.metadata.get("output_units", "")
    ax.plot(*_trace(ref["t"], ref["y"], name in style.wrapped), lw=1.4, color="tab:blue", label=f"{name} (true)")
    _plot_measured(ax, data, (name, *(m for m in style.measured if m != name)), style)
    ax.plot(ref["t"], ref["value"], "--", lw=1.0, color="tab:orange", label="reference")
    ax.set_ylabel(axis_label(name, units), fontsize=8)
    ax.legend(loc="best", fontsize=7)


def _plot_states(axes, data: SessionData, style: FigureStyle, labels: PlantLabels) -> None:
    state = data.channel("/plant/state")
    others = [f for f in state if f not in ("t", data.metadata.get("output_name"))]
    for ax, name in zip(axes, others):
        ax.plot(*_trace(state["t"], state[name], name in style.wrapped), lw=1.0, color="tab:blue", label=f"{name} (true)")
        if name in _sensors(data):
            _plot_measured(ax, data, (name,), style)
            ax.legend(loc="best", fontsize=7)
        ax.set_ylabel(labels.label(name), fontsize=8)


def limits_label(lo: float, hi: float, unit: str) -> str:
    """The legend entry of the actuator's limits: ``limits ±5 V``, or ``limits -1 … 4 V``."""
    u = f" {unit}" if unit else ""
    return f"limits ±{hi:g}{u}" if lo == -hi else f"limits {lo:g} … {hi:g}{u}"


def _plot_input(ax, data: SessionData, labels: PlantLabels) -> None:
    control = data.channel("/control")
    t = control["t"]
    ax.plot(t, control["u_applied"], lw=3.0, alpha=0.35, color="tab:orange", drawstyle="steps-post",
            label="u applied (after the actuator)")
    ax.plot(t, control["u"], lw=0.7, color="tab:blue", drawstyle="steps-post", label="u commanded (controller)")
    lo, hi = _limit(data, "u_min"), _limit(data, "u_max")
    unit = labels.units.get(labels.input_name, data.metadata.get("input_units", ""))
    finite = [v for v in (lo, hi) if math.isfinite(v)]
    for i, limit in enumerate(finite):
        ax.axhline(limit, color="0.35", lw=0.8, ls=":",
                   label=limits_label(lo, hi, unit) if len(finite) == 2 and i == 0 else None)
    if len(finite) == 1:
        ax.lines[-1].set_label(f"limit {finite[0]:g} {unit}".strip())
    _shade_modes(ax, t, control["mode"])
    ax.set_ylabel(labels.label(labels.input_name), fontsize=8)
    ax.legend(loc="best", fontsize=7)


def _shade_modes(ax, t: np.ndarray, modes: np.ndarray) -> None:
    """Grey background where the mode is not the main one (swing-up, safe)."""
    shaded = np.isin(modes, ("swing_up", "safe"))
    if not shaded.any():
        return
    ax.fill_between(t, 0, 1, where=shaded, color="0.85", transform=ax.get_xaxis_transform(),
                    label="swing-up / safe")


def run_duration(data: SessionData) -> float:
    """The run's length (s): the session's ``duration_s``, else its last recorded tick."""
    t_end = float(data.channel("/reference")["t"][-1])
    recorded = _limit(data, "duration_s")
    return recorded if math.isfinite(recorded) and recorded >= t_end else t_end


def _time_axis(axes, data: SessionData, style: FigureStyle) -> None:
    """Every axis over the whole run; the paper's window (``style.horizon_s``) marked and named."""
    duration = run_duration(data)
    label = "time (s)"
    if style.horizon_s is not None and style.horizon_s < duration:
        for ax in axes:
            ax.axvline(style.horizon_s, color="0.3", lw=0.8, ls=(0, (1, 2)))
        label += f"; the whole run is drawn, [P97] plots 0–{style.horizon_s:g} s (left of the dotted line)"
    axes[-1].set_xlim(0.0, duration)
    axes[-1].set_xlabel(label, fontsize=8)


def draw_session(data: SessionData):
    """The figure of one session (see the module docstring), not saved; the caller closes it
    (``matplotlib.pyplot.close(fig)``).

    Returns
    -------
    matplotlib.figure.Figure
        The output's axes first, the other states', the input's last.
    """
    style = _style(data)
    state = data.channel("/plant/state")
    n_states = len([f for f in state if f not in ("t", data.metadata.get("output_name"))])
    fig, axes = plt.subplots(2 + n_states, 1, sharex=True, figsize=(7.0, 2.0 + 1.3 * (2 + n_states)),
                             constrained_layout=True)
    try:
        _plot_output(axes[0], data, style)
        labels = PlantLabels.of(data.metadata.get("plant", ""))
        _plot_states(axes[1:-1], data, style, labels)
        _plot_input(axes[-1], data, labels)
        for ax in axes:
            ax.grid(True, lw=0.3)
        _time_axis(axes, data, style)
        fig.suptitle(figure_title(data), fontsize=9)
    except BaseException:
        plt.close(fig)
        raise
    return fig


def session_figure(data: SessionData, path: str | Path) -> Path:
    """Draw one session (:func:`draw_session`) and save it to ``path``; matplotlib picks the
    format from the suffix (``.png``, ``.svg``, ``.pdf``).

    Returns
    -------
    Path
        The file written.
    """
    fig = draw_session(data)
    try:
        path = Path(path)
        fig.savefig(path, dpi=110)
    finally:
        plt.close(fig)
    return path
