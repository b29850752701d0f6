"""A chain cut where a lab's interface card hands its output over: the rig's part and the
controller's part of a sensor chain or an actuator chain.

Sensor chain ``[s0, …, s(n−1)]`` with its last digital stage at d (:class:`~.base.DigitalInstrument`):

* the rig runs ``s0 … s(d−1)`` (analogue stages, value -> value), then ``s_d.read``: the raw
  reading, an int (encoder counts, diode index, ADC code);
* the controller runs ``s_d.convert`` on its own copy of ``s_d`` (configuration plus the rig's
  calibration), then ``s(d+1) … s(n−1)`` (float stages after the converter);

so ``tail(convert(read(front(x))))`` is the chain's value bit for bit. A chain with no digital
stage is all rig: its raw reading is the chain's float output and the controller takes it as
it is (an exact sensor, no instruments: the plant's float value itself).

Actuator chain ``[a0, …]``: if ``a0`` is a DAC the controller reads the command's code on its copy
and the rig converts it to volts and runs ``a1 …``; otherwise the float command crosses and the
rig runs the whole chain.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

from .base import Chain, DigitalInstrument, Instrument
from .converters import Dac


def controller_copy(instrument: Instrument) -> Instrument:
    """A new instrument of the same configuration (its state fresh), for the controller's side."""
    return dataclasses.replace(instrument)


@dataclass(frozen=True)
class SensorSplit:
    """A sensor chain cut at its last digital stage.

    Attributes
    ----------
    front : tuple of Instrument
        The rig's stages before the converter (all of them when there is no converter).
    reader : DigitalInstrument or None
        The rig's converter: its ``read`` makes the raw reading.
    converter : DigitalInstrument or None
        The controller's copy of the same converter: its ``convert`` makes the value.
    tail : tuple of Instrument
        The controller's float stages after the converter.
    """

    front: tuple[Instrument, ...]
    reader: DigitalInstrument | None
    converter: DigitalInstrument | None
    tail: tuple[Instrument, ...]

    @classmethod
    def of(cls, chain: Chain) -> "SensorSplit":
        """Cut ``chain`` after its last digital stage (see the module docstring)."""
        stages = chain.instruments
        digital = [i for i, inst in enumerate(stages) if isinstance(inst, DigitalInstrument)]
        if not digital:
            return cls(stages, None, None, ())
        d = digital[-1]
        return cls(stages[:d], stages[d], controller_copy(stages[d]), stages[d + 1:])

    def rig_instruments(self) -> tuple[Instrument, ...]:
        """The rig's instruments in chain order (for their random streams)."""
        return self.front + ((self.reader,) if self.reader is not None else ())

    def controller_instruments(self) -> tuple[Instrument, ...]:
        """The controller's instruments in chain order (the converter's copy, then the tail)."""
        return ((self.converter,) if self.converter is not None else ()) + self.tail

    def reading(self) -> Callable[[float, float], int | float]:
        """The rig's ``(value, t) -> raw reading``, as few calls deep as the chain allows."""
        front = _one_callable(self.front)
        if self.reader is None:
            return front
        read = self.reader.read
        if not self.front:
            return read
        return lambda value, t: read(front(value, t), t)

    def conversion(self) -> Callable[[int | float, float], float] | None:
        """The controller's ``(raw, t) -> value``; None when the raw reading is the value.

        With no tail this is ``converter.convert(raw)`` (``t`` unused), which a caller may
        call directly.
        """
        if self.converter is None:
            return None
        convert = self.converter.convert
        if not self.tail:
            return lambda raw, t: convert(raw)
        tail = _one_callable(self.tail)
        return lambda raw, t: tail(convert(raw), t)


@dataclass(frozen=True)
class ActuatorSplit:
    """An actuator chain cut after its DAC, when it opens with one.

    Attributes
    ----------
    coder : Dac or None
        The controller's copy of the DAC: its ``read`` makes the command's code.
    decoder : Dac or None
        The rig's DAC: its ``convert`` makes the volts.
    rest : tuple of Instrument
        The rig's stages after the DAC (the whole chain when there is no DAC first).
    """

    coder: Dac | None
    decoder: Dac | None
    rest: tuple[Instrument, ...]

    @classmethod
    def of(cls, chain: Chain) -> "ActuatorSplit":
        """Cut ``chain`` after a DAC in first place; otherwise the float command crosses."""
        stages = chain.instruments
        if stages and isinstance(stages[0], Dac):
            return cls(controller_copy(stages[0]), stages[0], stages[1:])
        return cls(None, None, stages)

    def rig_instruments(self) -> tuple[Instrument, ...]:
        """The rig's instruments in chain order."""
        return ((self.decoder,) if self.decoder is not None else ()) + self.rest

    def command(self) -> Callable[[float, float], int | float] | None:
        """The controller's ``(u, t) -> raw command`` (the DAC code); None: u itself crosses."""
        return self.coder.read if self.coder is not None else None

    def application(self) -> Callable[[int | float, float], float]:
        """The rig's ``(raw command, t) -> u_applied``."""
        rest = _one_callable(self.rest)
        if self.decoder is None:
            return rest
        convert = self.decoder.convert
        if not self.rest:
            return lambda code, t: convert(code)
        return lambda code, t: rest(convert(code), t)


def _one_callable(stages: tuple[Instrument, ...]) -> Callable[[float, float], float]:
    """The stages as one ``(value, t) -> value``: the instrument's own ``__call__`` when there is
    one (a bound method is ~40 ns a call quicker than calling the instance), else their Chain's."""
    return (stages[0] if len(stages) == 1 else Chain(stages)).__call__
