"""What crosses the bus between the rig's side and the controller's side: plain values only.

* :class:`Measurement` (rig -> controller), one per tick: the tick index ``k`` and the raw
  readings, one per sensor in the loop's sensor order, as a lab's interface card hands them
  over: an ``int`` for a chain ending in a digital stage (encoder counts, photodiode index,
  ADC code), the ``float`` value for a chain with none (an exact sensor: the plant's value).
  Tick 0's measurement also carries the :data:`Calibration`.
* :class:`Command` (controller -> rig), one per tick: ``k`` and the raw command: the float
  ``u``, or the DAC code (an ``int``) when the actuator chain opens with a DAC; for a plant
  with several inputs, a tuple of them, one per input in the plant's input order.
* :data:`Calibration`: per sensor, the constants its conversion needs that the rig learns only
  at power-on (the encoder's start reading y0; empty for every other instrument), a tuple of
  float tuples in sensor order. It is sent once; on a bus it becomes one frame at tick 0.

Co-simulation passes the same values by a direct call, without building these tuples.
"""

from __future__ import annotations

from typing import NamedTuple

#: Per sensor (in sensor order), the floats its conversion needs from the rig's power-on.
Calibration = tuple[tuple[float, ...], ...]


class Measurement(NamedTuple):
    """Tick ``k``'s raw readings (sensor order); ``calibration`` at tick 0 only."""

    k: int
    readings: tuple[int | float, ...]
    calibration: Calibration | None = None


class Command(NamedTuple):
    """Tick ``k``'s raw command: the float u, or the DAC code (several inputs: a tuple of
    them in input order)."""

    k: int
    value: int | float | tuple[int | float, ...]
