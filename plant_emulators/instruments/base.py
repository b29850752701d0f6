"""What every instrument is, the registry that builds one from its configuration by name,
the per-instrument random streams, and the chain that puts instruments in series.

An instrument sits between the physics and the controller (a sensor path) or between the
controller and the physics (the actuator path). It is a small class with two methods:

* ``reset(rng)``: forget all state and take a fresh random stream (a ``numpy`` Generator
  spawned for this instrument alone from the experiment's seed, see :func:`instrument_rng`);
* ``__call__(value, t) -> value``: one sample at experiment time ``t`` (s), called once per
  controller tick, in tick order.

A digital instrument (:class:`DigitalInstrument`: encoder, photodiode array, ADC, DAC) is also
cut where the bus goes: ``read(value, t) -> int`` (the raw code, with all the state and noise)
and ``convert(raw) -> float`` (configuration and :meth:`Instrument.calibration` only), with
``__call__`` = ``convert(read(...))``; :mod:`.split` cuts a chain there.

A new instrument is added in one place::

    @register_instrument("encoder")
    @dataclass
    class OpticalEncoder(Instrument):
        counts_per_rev: int = 4096
        ...
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import types
import typing
import zlib
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from afc_hil.registry import Registry, UnknownNameError, field_types

#: No number an instrument is configured with may be beyond ±VALUE_BOUND (in its unit: s, Hz,
#: V, rad, m, counts): 1e9 is far beyond any lab's (a sample-and-hold period of 32 years, a noise
#: of a GV), so a value beyond it is a mistake, refused where the instrument is made.
VALUE_BOUND = 1e9

#: Instruments by kind ("encoder", "photodiode_array", "adc", ...): dataclasses of Instrument.
INSTRUMENTS: Registry[type["Instrument"]] = Registry("instrument")


class InstrumentError(ValueError):
    """An instrument's configuration or input is wrong; the message names the instrument and what."""


def register_instrument(kind: str):
    """Class decorator: register an :class:`Instrument` dataclass under ``kind``."""

    def add(cls: type[Instrument]) -> type[Instrument]:
        cls.kind = kind
        return INSTRUMENTS.register(kind)(cls)

    return add


class Instrument:
    """Base class: a dataclass whose fields are its configuration; state lives in ``_``-attributes.

    Subclasses implement :meth:`reset` and :meth:`__call__` and may check their fields in
    :meth:`check` (called after construction), raising :class:`InstrumentError`.
    """

    kind: typing.ClassVar[str] = ""
    #: Number fields that may be ±inf or beyond :data:`VALUE_BOUND` (a saturation's limits).
    unbounded: typing.ClassVar[tuple[str, ...]] = ()

    def __post_init__(self) -> None:
        self._check_bounds()
        self.check()
        self.reset(np.random.default_rng(0))

    def _check_bounds(self) -> None:
        """Every number field finite and within ±:data:`VALUE_BOUND` (but :attr:`unbounded`)."""
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name in self.unbounded or isinstance(value, bool) or not isinstance(value, (int, float)):
                continue
            self._require(math.isfinite(value) and abs(value) <= VALUE_BOUND,
                          f"{f.name} = {value!r} must be a finite number within ±{VALUE_BOUND:.0e} "
                          "(in its unit; docs/experiments.md)")

    def check(self) -> None:
        """Raise InstrumentError for a field value outside its range."""

    def reset(self, rng: np.random.Generator) -> None:
        """Forget all state; ``rng`` is this instrument's own random stream."""

    def __call__(self, value: float, t: float) -> float:
        raise NotImplementedError

    def power_cycle(self) -> None:
        """What a reboot of the rig's electronics does to this instrument's state (nothing here;
        an incremental encoder's counter loses its count: :class:`~.encoder.OpticalEncoder`)."""

    def calibration(self) -> tuple[float, ...]:
        """What :meth:`convert` needs that the rig learns at power-on (plain floats; none here)."""
        return ()

    def calibrate(self, values: Sequence[float]) -> None:
        """Take the rig's :meth:`calibration` on the controller's copy of this instrument."""
        self._require(not tuple(values), f"takes no calibration, got {tuple(values)!r}")

    def _fail(self, what: str) -> typing.NoReturn:
        raise InstrumentError(f"instrument {self.kind!r}: {what}")

    def _require(self, ok: bool, what: str) -> None:
        if not ok:
            self._fail(what)


class DigitalInstrument(Instrument):
    """An instrument whose output is a code: encoder counts, a diode index, an ADC or DAC code.

    It is cut in two where a lab's interface card would hand its output over:

    * ``read(value, t) -> int``: the raw code at this sample (all the state, noise and
      randomness live here: the rig's side of the bus);
    * ``convert(raw) -> float``: the code's physical value, from the configuration and the
      :meth:`calibration` alone (the controller's side);

    and ``instrument(value, t)`` is ``convert(read(value, t))``, the same numbers bit for bit.
    """

    def read(self, value: float, t: float) -> int:
        raise NotImplementedError

    def convert(self, raw: int) -> float:
        raise NotImplementedError

    def __call__(self, value: float, t: float) -> float:
        return self.convert(self.read(value, t))


def instrument_rng(seed: int, path: str) -> np.random.Generator:
    """The random stream of the instrument at ``path`` for experiment seed ``seed``.

    The stream is ``SeedSequence(seed, spawn_key=(crc32(path),))``: it depends only on the
    seed and the instrument's own path (``"sensor/pend_angle/0"``), so adding, removing or
    reordering other instruments never changes this one's numbers.
    """
    key = zlib.crc32(path.encode("utf-8"))
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(key,)))


class NormalStream:
    """Standard normal draws from ``rng``, taken in blocks so the per-tick path avoids numpy.

    Equivalent in distribution to one ``rng.standard_normal()`` per call; the same seed gives
    the same sequence.
    """

    def __init__(self, rng: np.random.Generator, block: int = 512) -> None:
        self._rng = rng
        self._block = block
        self._buf: list[float] = []
        self._i = 0

    def __call__(self) -> float:
        if self._i >= len(self._buf):
            self._buf = self._refill(self._block).tolist()
            self._i = 0
        x = self._buf[self._i]
        self._i += 1
        return x

    def _refill(self, n: int) -> np.ndarray:
        """The next ``n`` draws (a subclass changes the distribution here)."""
        return self._rng.standard_normal(n)


class UniformStream(NormalStream):
    """Uniform draws on [0, 1) from ``rng``, in blocks (see :class:`NormalStream`)."""

    def _refill(self, n: int) -> np.ndarray:
        return self._rng.random(n)


class Chain:
    """Instruments in series: ``chain(value, t)`` passes the value through each in order."""

    def __init__(self, instruments: Sequence[Instrument] = ()) -> None:
        self.instruments = tuple(instruments)

    def reset(self, rngs: Sequence[np.random.Generator]) -> None:
        """Reset each instrument with its own stream (one per instrument, same order)."""
        for instrument, rng in zip(self.instruments, rngs, strict=True):
            instrument.reset(rng)

    def __call__(self, value: float, t: float) -> float:
        for instrument in self.instruments:
            value = instrument(value, t)
        return value

    def __len__(self) -> int:
        return len(self.instruments)


def build_instrument(config: Mapping[str, Any], where: str = "") -> Instrument:
    """Make an instrument from ``{"kind": ..., <field>: <value>, ...}``.

    Raises
    ------
    InstrumentError
        For an unknown kind, an unknown field (with a suggestion), a value of the wrong type
        or out of range; the message starts with ``where``.
    """
    prefix = f"{where}: " if where else ""
    if "kind" not in config:
        raise InstrumentError(f"{prefix}instrument has no 'kind' (known: {', '.join(INSTRUMENTS.names())})")
    if not isinstance(config["kind"], str):
        raise InstrumentError(f"{prefix}instrument 'kind' must be a string (known: {', '.join(INSTRUMENTS.names())}), "
                              f"got a {type(config['kind']).__name__}")
    try:
        cls = INSTRUMENTS.get(config["kind"])
    except UnknownNameError as exc:
        raise InstrumentError(f"{prefix}{exc}") from None
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    hints = field_types(cls)
    kwargs = {}
    for key, value in config.items():
        if key == "kind":
            continue
        if key not in fields:
            raise InstrumentError(f"{prefix}instrument {cls.kind!r} has no field {key!r}{_suggest(key, fields)}")
        kwargs[key] = _coerce(value, hints[key], f"{prefix}instrument {cls.kind!r} field {key!r}")
    try:
        return cls(**kwargs)
    except InstrumentError as exc:
        raise InstrumentError(f"{prefix}{exc}") from None


def _suggest(key: str, known: Mapping[str, Any]) -> str:
    close = difflib.get_close_matches(key, list(known), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"{hint} (known: {', '.join(known)})"


def _coerce(value: Any, tp: Any, what: str) -> Any:
    allowed = typing.get_args(tp) if typing.get_origin(tp) in (typing.Union, types.UnionType) else (tp,)
    if value is None and type(None) in allowed:
        return None
    if float in allowed and isinstance(value, (int, float)) and not isinstance(value, bool):
        value = float(value)
        if math.isnan(value):
            raise InstrumentError(f"{what} is NaN")
        return value
    if int in allowed and isinstance(value, int) and not isinstance(value, bool):
        return value
    if bool in allowed and isinstance(value, bool):
        return value
    if str in allowed and isinstance(value, str):
        return value
    names = " or ".join(getattr(a, "__name__", str(a)) for a in allowed)
    raise InstrumentError(f"{what} must be {names}, got {value!r}")


def instrument_fields(kind: str) -> dict[str, Any]:
    """The configurable fields of instrument ``kind`` and their defaults (for the docs)."""
    cls = INSTRUMENTS.get(kind)
    return {f.name: f.default for f in dataclasses.fields(cls) if f.init}
