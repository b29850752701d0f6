"""The Plant protocol shared by both back ends, and the registry that picks a back end by name.

A back end is registered in one place::

    @PLANT_BACKENDS.register("python")
    def python_plant(name: str, **options) -> Plant: ...

and made with ``make_plant("RotaryPendulum", backend="fmu2")``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from typing import Protocol, runtime_checkable

from afc_hil.registry import Registry

from .variables import PlantSpec

ParameterValues = Mapping[str, float | int]


class PlantError(RuntimeError):
    """A plant refused a value or a step; the message names the plant and what is wrong."""


@runtime_checkable
class Plant(Protocol):
    """One plant, one actuator input, several outputs.

    Both back ends (the FMU through fmpy, the Python model) implement this and give the same
    numbers to 1e-9 (tests compare them).

    Attributes
    ----------
    spec : PlantSpec
        The plant's variables table: names, defaults, units.
    time : float
        Simulated time (s) since ``reset``.
    """

    spec: PlantSpec

    @property
    def time(self) -> float: ...

    def reset(self, params: ParameterValues | None = None, x0: Mapping[str, float] | None = None) -> None:
        """Start again at t = 0 with ``params`` over the table's defaults.

        ``x0`` maps output names to initial values; it sets the ``<output>_0`` parameters.
        Raises PlantError (or ValueError for an unknown name) on a bad value.
        """

    def set_parameters(self, params: ParameterValues) -> None:
        """Change tunable parameters during a run (scenario events); others raise PlantError."""

    def step(self, u: float, dt: float) -> None:
        """Hold ``u`` (the plant's one input) and advance exactly ``dt`` seconds."""

    def outputs(self) -> tuple[float, ...]:
        """The outputs, in ``spec.output_names`` order."""

    def close(self) -> None:
        """Release what the back end holds (the FMU's shared library)."""


def integer_value(plant: str, name: str, value: object) -> int:
    """The value of Integer parameter ``name`` as an int, refusing what is not an integer.

    An integral number of any type is taken (``2``, ``numpy.int32(2)``, ``2.0``); a fraction
    (``1.5``), a NaN or an infinity, a bool and anything that is not a number raise
    :class:`PlantError` naming the plant, the parameter and the value (an FMI Integer holds
    whole numbers; truncating ``1.5`` to ``1`` would run a plant nobody asked for).
    """
    if isinstance(value, bool):
        raise PlantError(f"{plant}: Integer parameter {name} must be a whole number, got the bool {value!r}")
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real) and math.isfinite(value) and float(value).is_integer():
        return int(value)
    raise PlantError(f"{plant}: Integer parameter {name} must be a whole number, got {value!r}")


def check_parameter_names(spec: PlantSpec, params: Mapping[str, object]) -> None:
    """Raise :class:`PlantError` for the first name in ``params`` that is no parameter of
    ``spec`` (naming the known ones); every back end checks names with this before values."""
    known = spec.parameter_defaults
    for name in params:
        if name not in known:
            raise PlantError(f"{spec.name} has no parameter {name!r} (known: {', '.join(known)})")


#: Back ends by name: "python", "fmu2", "fmu3". Each is a factory ``(plant_name, **options) -> Plant``.
PLANT_BACKENDS: Registry = Registry("plant back end")


def make_plant(name: str, backend: str = "python", **options) -> Plant:
    """Make plant ``name`` with the back end registered as ``backend``."""
    _load_backends()
    return PLANT_BACKENDS.get(backend)(name, **options)


def _load_backends() -> None:
    # Importing the modules registers their back ends.
    from importlib import import_module

    for module in (f"{__package__}.models", f"{__package__}.fmu.backend"):
        import_module(module)
