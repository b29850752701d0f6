"""Instruments of the emulated labs: encoders, photodiode array, ADC, DAC, amplifier
saturation, dead zones, delays, sample-and-hold, noise, the tank float's bobbing.

Each is registered in :data:`INSTRUMENTS` by kind and built from a configuration mapping
with :func:`build_instrument`; importing this package registers them all.
"""

from . import converters, encoder, noise, nonlinear, photodiode, timing  # noqa: F401  (registers)
from .base import (
    INSTRUMENTS,
    Chain,
    DigitalInstrument,
    Instrument,
    InstrumentError,
    NormalStream,
    UniformStream,
    build_instrument,
    instrument_fields,
    instrument_rng,
    register_instrument,
)

__all__ = [
    "INSTRUMENTS",
    "Chain",
    "DigitalInstrument",
    "Instrument",
    "InstrumentError",
    "NormalStream",
    "UniformStream",
    "build_instrument",
    "instrument_fields",
    "instrument_rng",
    "register_instrument",
]
