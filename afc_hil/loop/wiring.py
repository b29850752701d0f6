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


@dataclass(frozen=True)
class ActuatorPath:
    """Plant input ``name``: its command through ``chain`` (a plant with several inputs)."""

    name: str
    chain: Chain


@dataclass
class Loop:
    """Everything one run wires together (built by :mod:`afc_hil.experiment.runner` or a test).

    Attributes
    ----------
    plant, controller : Plant, Controller
    sensors : sequence of SensorPath
    actuator : Chain or sequence of ActuatorPath
        One chain: the plant's one input (the controller returns one number). Several paths:
        the plant's inputs in its input order, each through its own chain (the controller
        returns a tuple in that order or a mapping by input name).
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
    actuator: Chain | Sequence[ActuatorPath]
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


#: The stream prefix of the actuator chain's instruments (one input; ``actuator/<input>`` for several).
ACTUATOR_PREFIX = "actuator"


def actuator_paths(actuator: Chain | Sequence[ActuatorPath]) -> tuple[tuple[str, Chain], ...]:
    """``(stream prefix, chain)`` per plant input: ``("actuator", chain)`` for one input,
    ``("actuator/<input>", chain)`` each for several."""
    if isinstance(actuator, Chain):
        return ((ACTUATOR_PREFIX, actuator),)
    return tuple((f"{ACTUATOR_PREFIX}/{path.name}", path.chain) for path in actuator)


def input_names(actuator: Chain | Sequence[ActuatorPath]) -> tuple[str, ...] | None:
    """The plant's input names when it has several (``Loop.actuator`` paths); None for one input."""
    return None if isinstance(actuator, Chain) else tuple(path.name for path in actuator)


def control_fields(names: Sequence[str] | None) -> tuple[str, ...]:
    """``/control``'s fields: ``u, u_applied, mode`` (one input), else ``u.<input>`` each,
    ``u_applied.<input>`` each, ``mode``."""
    if names is None:
        return ("u", "u_applied", "mode")
    return (*(f"u.{n}" for n in names), *(f"u_applied.{n}" for n in names), "mode")


def channel_fields(loop: Loop) -> dict[str, tuple[str, ...]]:
    """The constant field names of each channel (``t`` not included), for the JSON schemas."""
    return {
        "/plant/state": tuple(loop.plant.spec.output_names),
        "/sensors": tuple(s.name for s in loop.sensors),
        "/reference": ("value", "rate", "accel", "y", "error"),
        "/control": control_fields(input_names(loop.actuator)),
        "/controller/diagnostics": tuple(loop.controller.diagnostics()),
    }
