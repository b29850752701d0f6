"""The fault kinds by name (:data:`FAULTS`), one registration each, and the checks of their
parameters.

A kind is a dataclass whose fields are its parameters (with their defaults), registered with
its family and the parameter a campaign varies (its *strength*)::

    @register_fault("sensor_offset", family="sensor", strength="offset")
    @dataclass
    class SensorOffset(SensorFault):
        offset: float = 0.0
        ...

Families: ``sensor`` and ``actuator`` kinds are instrument stages spliced into a chain
(:mod:`afc_hil.faults.splice`); ``bus`` kinds act on the frames of a wrapped python-can bus
(:mod:`afc_hil.faults.bus`); ``process`` kinds act on a node's process.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from afc_hil.registry import Registry, field_types
from plant_emulators.instruments import InstrumentError

FAMILIES = ("sensor", "actuator", "bus", "process")

#: Fields of a kind's class that are not user parameters (the window, filled in by the splice).
FIXED_FIELDS = ("start_s", "duration_s")


class FaultError(InstrumentError):
    """A fault spec is wrong: one line naming the fault and what.

    An :class:`InstrumentError` (sensor and actuator faults are instrument stages), so the
    experiment loader reports it as one line like any instrument's error.
    """


@dataclass(frozen=True)
class FaultKind:
    """A registered fault kind: its name, family, parameter class and strength parameter."""

    name: str
    family: str
    cls: type
    strength: str | None

    def parameters(self) -> dict[str, object]:
        """The user parameters and their defaults."""
        return {f.name: f.default for f in dataclasses.fields(self.cls)
                if f.init and f.name not in FIXED_FIELDS and not f.name.startswith("_")}


#: Fault kinds by name.
FAULTS: Registry[FaultKind] = Registry("fault kind")


def register_fault(name: str, family: str, strength: str | None = None) -> Callable[[type], type]:
    """Class decorator: register the parameter dataclass ``cls`` as fault kind ``name``."""
    if family not in FAMILIES:
        raise ValueError(f"fault family {family!r} is not one of {FAMILIES}")

    def add(cls: type) -> type:
        FAULTS.register(name)(FaultKind(name, family, cls, strength))
        return cls

    return add


def check_params(kind: FaultKind, params: Mapping[str, object], where: str) -> dict[str, object]:
    """``params`` checked against ``kind``'s fields and completed with the defaults.

    The class is built once with them, so its own range checks run here.
    """
    known = kind.parameters()
    hints = field_types(kind.cls)
    out: dict[str, object] = dict(known)
    for key, value in params.items():
        if key not in known:
            names = ", ".join(known) or "none"
            raise FaultError(f"{where}: unknown parameter {key!r} (known: {names})")
        out[key] = _coerce(value, hints[key], f"{where}: {key!r}")
    try:
        kind.cls(**out)
    except (ValueError, TypeError) as exc:
        raise FaultError(f"{where}: {exc}") from None
    return out


def _coerce(value: object, tp: object, what: str) -> object:
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
            raise FaultError(f"{what} must be a number, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise FaultError(f"{what} must be an integer, got {value!r}")
        return value
    if not isinstance(value, str):
        raise FaultError(f"{what} must be a string, got {value!r}")
    return value
