"""What every controller is: the base class, its configuration, and the registry by id.

A controller sees only what a real one would: sampled, quantized measurements and the
reference, at its own period; it returns the commanded input. It keeps its adaptive state
inside and reports diagnostics. Its *prior* (known-plant information) is part of its own
parameters, never the plant's true parameters.

A new controller is added in one place::

    @register_controller("rip_lqr")
    class LqrBalance(Controller):
        plant = "RotaryPendulum"
        Params = LqrParams          # a dataclass; its defaults are the design's defaults
        def compute(self, k, t, sensors, reference): ...
"""

from __future__ import annotations

import dataclasses
import math
from numbers import Real
import typing
from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any, ClassVar

from afc_hil.registry import Registry, field_types

#: Controllers by id (``rip_lqr``, ``tank_iafc``, ...), filled by ``register_controller``.
CONTROLLERS: Registry[type["Controller"]] = Registry("controller")


def register_controller(controller_id: str):
    """Class decorator: register a Controller subclass under ``controller_id``."""

    def add(cls: type[Controller]) -> type[Controller]:
        cls.id = controller_id
        return CONTROLLERS.register(controller_id)(cls)

    return add


class ConfigError(ValueError):
    """A controller parameter is unknown or has the wrong type; the message names it."""


@dataclasses.dataclass(frozen=True)
class Reference:
    """The reference y_r and its first two derivatives at one tick (units of the output)."""

    value: float = 0.0
    rate: float = 0.0
    accel: float = 0.0


def _is_dataclass_type(tp: Any) -> bool:
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


def params_from_mapping(cls: type, values: Mapping[str, Any], where: str = "") -> Any:
    """Build dataclass ``cls`` from ``values`` over its defaults, nested dataclasses included.

    Raises
    ------
    ConfigError
        For a key ``cls`` does not have, or a value of the wrong type; the message names
        the dotted key (``where`` is its prefix).
    """
    hints = field_types(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    kwargs: dict[str, Any] = {}
    for key, value in values.items():
        dotted = f"{where}{key}"
        if key not in names:
            raise ConfigError(f"unknown parameter {dotted!r} (known: {', '.join(sorted(names))})")
        tp = hints[key]
        if _is_dataclass_type(tp):
            if not isinstance(value, Mapping):
                raise ConfigError(f"parameter {dotted!r} must be a table")
            kwargs[key] = params_from_mapping(tp, value, dotted + ".")
        else:
            kwargs[key] = _coerce(value, tp, dotted)
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except ValueError as exc:  # a Params __post_init__ refusing a value (a negative gain, ...)
        raise ConfigError(f"{where}{exc}") from None


def _coerce(value: Any, tp: Any, dotted: str) -> Any:
    origin = typing.get_origin(tp)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"parameter {dotted!r} must be a number, got {value!r}")
        if value != value:  # NaN: no gain, limit or constant of a controller is "not a number"
            raise ConfigError(f"parameter {dotted!r} must be a number, got nan")
        return float(value)
    if tp in (int, bool, str) and not (isinstance(value, tp) and not (tp is int and isinstance(value, bool))):
        raise ConfigError(f"parameter {dotted!r} must be {tp.__name__}, got {value!r}")
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"parameter {dotted!r} must be a list, got {value!r}")
        args = typing.get_args(tp)
        inner = args[0] if args else float
        return tuple(_coerce(v, inner, f"{dotted}[{i}]") for i, v in enumerate(value))
    return value


class Controller(ABC):
    """Base class of every control law.

    Subclasses set the class attributes and implement :meth:`compute`. The bench calls
    :meth:`update` once per tick; it guards against invalid measurements so that a NaN or
    infinite sensor value never raises inside the loop: the controller then outputs
    :attr:`safe_output`, flags ``invalid_measurement = 1`` in its diagnostics, and resumes
    when the measurements are valid again.

    Attributes
    ----------
    id : str
        Registry id, set by :func:`register_controller`.
    plant : str
        The plant (FMU name) it controls.
    Params : type
        Dataclass of its parameters; the defaults are the design's defaults.
    safe_output : float
        The input it holds when it cannot compute one (0 V, pumps off, zero force).
    """

    id: ClassVar[str] = ""
    plant: ClassVar[str] = ""
    Params: ClassVar[type] = type(None)
    safe_output: ClassVar[float] = 0.0

    def __init__(self, params: Any = None, period: float = 0.01) -> None:
        if period <= 0:
            raise ConfigError(f"controller {self.id!r}: period must be > 0 s, got {period}")
        self.params = params if params is not None else self.Params()
        self.period = period
        self.mode = "run"
        self._mode_before_safe = "run"
        self._invalid = 0
        self.reset()

    @classmethod
    def from_config(cls, values: Mapping[str, Any], period: float) -> "Controller":
        """Make the controller from an experiment file's ``[controller.params]`` table."""
        return cls(params_from_mapping(cls.Params, values), period)

    @abstractmethod
    def reset(self) -> None:
        """Forget all state (adaptive parameters back to their initial values)."""

    @abstractmethod
    def compute(self, k: int, t: float, sensors: Mapping[str, float], reference: Reference) -> float:
        """The control law: the commanded input at tick ``k`` (time ``t = k * period``)."""

    def diagnostics(self) -> dict[str, float]:
        """Named scalars for ``/controller/diagnostics``; same keys at every tick.

        A controller may also define ``diagnostics_row()``: the same values as a tuple in the
        keys' order, made without the dict. The master then calls it every tick instead (it
        reads the keys once, from this, at reset); tests/controllers/test_diagnostics_rows.py
        checks the two agree at every tick of every experiment."""
        return {}

    def update(self, k: int, t: float, sensors: Mapping[str, float], reference: Reference) -> float:
        """One tick: check the measurements, run :meth:`compute`, check its output."""
        if not all(map(math.isfinite, sensors.values())):
            return self._go_safe()
        if self.mode == "safe":
            self.mode = self._mode_before_safe
        u = self.compute(k, t, sensors, reference)
        if not _finite_command(u):
            return self._go_safe()
        self._invalid = 0
        return u

    def _go_safe(self) -> float:
        if self.mode != "safe":
            self._mode_before_safe = self.mode
        self._invalid = 1
        self.mode = "safe"
        return self.safe_output

    @property
    def invalid_measurement(self) -> int:
        """1 if the last tick had an invalid measurement or output, else 0."""
        return self._invalid


def _finite_command(u) -> bool:
    """A command (a number, or one per plant input as a tuple or a mapping) with every value finite."""
    if type(u) is float:  # the usual command, without the ABC check of Real (about 0.4 us a tick)
        return math.isfinite(u)
    if isinstance(u, Real):
        return math.isfinite(u)
    values = u.values() if isinstance(u, Mapping) else u
    return all(map(math.isfinite, values))
