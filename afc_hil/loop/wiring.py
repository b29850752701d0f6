"""What one run wires together (:class:`Loop`), each instrument's stream path, and the
channels' constant field names: shared by the rig's side and the controller's side."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

from afc_hil.controllers.base import Controller
from plant_emulators.instruments import Chain
from plant_emulators.plant import Plant

from afc_hil.loop.references import ReferenceFn
from afc_hil.loop.scenario import Scenario


@dataclass(frozen=True)
class SensorPath:
    """Sensor ``name``: plant output number ``output_index`` through ``chain``."""

    name: str
    output_index: int
    chain: Chain


@dataclass
class Loop:
    """Everything one run wires together (built by :mod:`afc_hil.experiment.runner` or a test).

    Attributes
    ----------
    plant, controller : Plant, Controller
    sensors : sequence of SensorPath
    actuator : Chain
    reference : ReferenceFn
        t -> (value, rate, accel).
    reference_output_index : int
        Which plant output the reference tracks.
    to_reference_units : callable
        True output -> the reference's units (wrap, diode units).
    period_s : float
    n_ticks : int
    seed : int
        Seeds every instrument (by its path, see ``instrument_rng``).
    plant_params, x0 : Mapping
        What ``plant.reset`` gets at the start of the run.
    scenario : Scenario
    """

    plant: Plant
    controller: Controller
    sensors: Sequence[SensorPath]
    actuator: Chain
    reference: ReferenceFn
    reference_output_index: int
    period_s: float
    n_ticks: int
    seed: int
    to_reference_units: Callable[[float], float] = float
    plant_params: Mapping[str, float | int] = field(default_factory=dict)
    x0: Mapping[str, float] = field(default_factory=dict)
    scenario: Scenario = field(default_factory=lambda: Scenario((), 1.0))


def chain_paths(prefix: str, chain: Chain) -> list[str]:
    """Each instrument's stream path: ``<prefix>/<kind>#<how many of that kind came before>``.

    So a sensor's ADC keeps its noise stream when a float or another sensor is added.
    """
    seen: dict[str, int] = {}
    paths = []
    for instrument in chain.instruments:
        n = seen.get(instrument.kind, 0)
        seen[instrument.kind] = n + 1
        paths.append(f"{prefix}/{instrument.kind}#{n}")
    return paths


def sensor_prefix(name: str) -> str:
    """The stream prefix of sensor ``name``'s instruments."""
    return f"sensor/{name}"


#: The stream prefix of the actuator chain's instruments.
ACTUATOR_PREFIX = "actuator"


def channel_fields(loop: Loop) -> dict[str, tuple[str, ...]]:
    """The constant field names of each channel (``t`` not included), for the JSON schemas."""
    return {
        "/plant/state": tuple(loop.plant.spec.output_names),
        "/sensors": tuple(s.name for s in loop.sensors),
        "/reference": ("value", "rate", "accel", "y", "error"),
        "/control": ("u", "u_applied", "mode"),
        "/controller/diagnostics": tuple(loop.controller.diagnostics()),
    }
