"""The two columns of design.md's conditions table, per plant: "ideal" (the paper's
simulation) and "implementation" (its lab), plus the disturbances each plant knows.

A plant's conditions are its profile's (``afc_hil/profiles/<snake_name>.py``,
``PROFILE.conditions``), read by name at run time through :data:`CONDITIONS`.

A condition says: the controller period, the plant parameters it sets at reset (the rig
vs the identified model, the rig's mismatch to the model), the sensors the controller gets
(each a plant output through an instrument chain), the actuator chain, and which
disturbances may act in it. Provenance tags follow models.md.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from afc_hil.profiles import ProfileField

InstrumentConfig = Mapping[str, Any]


def frozen(mapping: Mapping[str, Any] | None = None, **items: Any) -> Mapping[str, Any]:
    """A read-only mapping (for the fields of frozen dataclasses)."""
    return MappingProxyType({**(mapping or {}), **items})


_TWO_PI, _PI, _remainder = 2.0 * math.pi, math.pi, math.remainder  # once, not in every call


def wrap_pi(angle_rad: float) -> float:
    """The angle wrapped to (−π, π] (models.md A.3: "use x1 wrapped to (−π, π]"):
    remainder(θ, 2π), with −π taken to π."""
    wrapped = _remainder(angle_rad, _TWO_PI)
    return _PI if wrapped == -_PI else wrapped


class ConditionsError(ValueError):
    """A condition or disturbance that a plant does not have, or not in that condition."""


def identity(value: float) -> float:
    return value


@dataclass(frozen=True)
class Sensor:
    """What the controller receives under ``name``: plant output ``output`` through ``instruments``."""

    name: str
    output: str
    instruments: tuple[InstrumentConfig, ...] = ()


@dataclass(frozen=True)
class Condition:
    """One column of the conditions table for one plant.

    Attributes
    ----------
    name : str
        ``"ideal"`` or ``"implementation"``.
    period_s : float
        Controller period (s); the plant is stepped by exactly this between ticks.
    plant_params : Mapping
        Parameters set at reset (over the variables table's defaults).
    sensors : tuple[Sensor, ...]
        The controller's measurements (architecture.md "What the bench hands a controller").
    actuator : tuple[InstrumentConfig, ...]
        Instruments between the commanded and the applied input, in order.
    actuators : Mapping[str, tuple[InstrumentConfig, ...]]
        A plant with several inputs: input name -> its own chain (an input not named here
        takes ``actuator``).
    disturbances : tuple[str, ...]
        Disturbance names allowed in this condition.
    notes : str
        Where the values come from, with their tags.
    """

    name: str
    period_s: float
    plant_params: Mapping[str, float | int] = field(default_factory=frozen)
    sensors: tuple[Sensor, ...] = ()
    actuator: tuple[InstrumentConfig, ...] = ()
    actuators: Mapping[str, tuple[InstrumentConfig, ...]] = field(default_factory=frozen)
    disturbances: tuple[str, ...] = ("nominal",)
    notes: str = ""


@dataclass(frozen=True)
class Disturbance:
    """A named scenario: the tunable plant parameters it switches, from ``at_s`` on (s)."""

    name: str
    params: Mapping[str, float | int] = field(default_factory=frozen)
    at_s: float = 0.0
    notes: str = ""


@dataclass(frozen=True)
class Release:
    """The hand that lets the plant go: a seeded spread of the initial state (issue 10).

    ``x0[angle] + U[-angle_spread, angle_spread]`` and ``x0[rate] + U[-rate_spread, rate_spread]``,
    drawn from the run's own stream ``derived_seed(seed, b"release")`` (afc_hil.loop.seeds), so
    that every run, nominal included, has its own realization and the same seed the same one.

    Attributes
    ----------
    angle : str
        The initial-value name of the released angle (``pend_angle``).
    rate : str
        The initial-value name of its rate (``pend_rate``).
    angle_spread : float
        Half-width of the angle's uniform spread (the angle's unit).
    rate_spread : float
        Half-width of the rate's uniform spread (the rate's unit).
    """

    angle: str
    rate: str
    angle_spread: float
    rate_spread: float

    def __post_init__(self) -> None:
        for name in ("angle_spread", "rate_spread"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ConditionsError(f"release {name} must be a finite number >= 0, got {value!r}")

    def released(self, x0: Mapping[str, float], seed: int) -> dict[str, float]:
        """``x0`` with the angle and rate moved by this run's draw (x0's other values unchanged)."""
        import numpy as np

        from afc_hil.loop.seeds import derived_seed

        rng = np.random.default_rng(derived_seed(seed, b"release"))
        d_angle, d_rate = rng.uniform(-1.0, 1.0, size=2)
        out = dict(x0)
        out[self.angle] = float(out.get(self.angle, 0.0) + self.angle_spread * d_angle)
        out[self.rate] = float(out.get(self.rate, 0.0) + self.rate_spread * d_rate)
        return out


@dataclass(frozen=True)
class PlantConditions:
    """A plant's conditions, its disturbances, and the output the reference is compared with.

    Attributes
    ----------
    plant : str
        FMU name (``RotaryPendulum`` ...).
    conditions : Mapping[str, Condition]
        By condition name.
    disturbances : Mapping[str, Disturbance]
        By disturbance name (always including ``nominal``).
    output : str
        The plant output the reference tracks.
    output_units : str
        Units of the reference (after ``to_reference_units``).
    to_reference_units : Callable[[float], float]
        Maps the true output to the reference's units (wrap, diode units).
    settling_band : float or None
        Absolute settling band in reference units, the same for every step (one photodiode
        for the ball and beam); None: ``settling_band_fraction`` of each step's size.
    settling_band_fraction : float
        The band of a step as a fraction of its size (docs/metrics.md), used when
        ``settling_band`` is None: 0.02 [source: design.md metrics contract, "±2 % band"].
    release : Release or None
        The seeded spread of the initial state every run of the plant gets (None: exactly
        ``[plant.initial]``); applied by :func:`released_initial`.
    """

    plant: str
    conditions: Mapping[str, Condition]
    disturbances: Mapping[str, Disturbance]
    output: str
    output_units: str
    to_reference_units: Callable[[float], float] = identity
    settling_band: float | None = None
    settling_band_fraction: float = 0.02  # [source: the metrics contract, "a ±2 % band of the step"]
    release: Release | None = None

    def __post_init__(self) -> None:
        if self.settling_band is not None and not (self.settling_band > 0 and math.isfinite(self.settling_band)):
            raise ConditionsError(f"{self.plant}: settling_band must be a finite number > 0, got {self.settling_band!r}")
        if not 0.0 < self.settling_band_fraction < 1.0:
            raise ConditionsError(f"{self.plant}: settling_band_fraction must be in (0, 1), "
                                  f"got {self.settling_band_fraction!r}")

    def settling_band_metadata(self, file_band: float | None = None) -> dict[str, str]:
        """The band's rule as session metadata: ``settling_band`` (absolute: the experiment
        file's, else the plant's) or ``settling_band_fraction`` (of each step's size)."""
        band = file_band if file_band is not None else self.settling_band
        if band is not None:
            return {"settling_band": repr(float(band))}
        return {"settling_band_fraction": repr(self.settling_band_fraction)}

    def condition(self, name: str) -> Condition:
        """The condition ``name``; ConditionsError lists the known ones."""
        try:
            return self.conditions[name]
        except KeyError:
            raise ConditionsError(f"{self.plant} has no conditions {name!r} (known: {', '.join(self.conditions)})") from None

    def disturbance(self, name: str, conditions: str) -> Disturbance:
        """Disturbance ``name``, checked to be allowed in ``conditions``."""
        cond = self.condition(conditions)
        if name not in self.disturbances:
            raise ConditionsError(f"{self.plant} has no disturbance {name!r} (known: {', '.join(self.disturbances)})")
        if name not in cond.disturbances:
            raise ConditionsError(
                f"{self.plant}: disturbance {name!r} acts only in {self._where(name)}, not in {conditions!r} "
                f"(allowed there: {', '.join(cond.disturbances)})"
            )
        return self.disturbances[name]

    def _where(self, disturbance: str) -> str:
        return ", ".join(c.name for c in self.conditions.values() if disturbance in c.disturbances) or "no conditions"


def released_initial(pc: PlantConditions, x0: Mapping[str, float], seed: int,
                     release: Release | None = None) -> dict[str, float]:
    """The run's initial state: ``x0`` released by ``release`` (default the plant's own,
    ``pc.release``) under ``seed``; ``x0`` unchanged when there is none."""
    release = pc.release if release is None else release
    return dict(x0) if release is None else release.released(x0, seed)


#: Conditions by plant name: each plant's profile's ``conditions`` (afc_hil.profiles).
CONDITIONS = ProfileField("plant conditions", "conditions")


def saturation(lo: float, hi: float) -> InstrumentConfig:
    return frozen(kind="saturation", lo=lo, hi=hi)


#: Bits of the lab's command DAC [proposed]: the Command frame's 16-bit code (docs/rig.md).
DAC_BITS = 16


def dac(lo: float, hi: float, bits: int = DAC_BITS) -> InstrumentConfig:
    """The interface card's command DAC on [lo, hi]: the controller computes its code, the rig
    outputs lo + code·q (what the Command frame carries) [proposed]."""
    return frozen(kind="dac", bits=bits, lo=lo, hi=hi)


def exact(*names: str) -> tuple[Sensor, ...]:
    """Sensors that hand the controller the true outputs ``names`` unchanged."""
    return tuple(Sensor(n, n) for n in names)


def conditions_pair(ideal: Condition, implementation: Condition) -> Mapping[str, Condition]:
    return frozen(ideal=ideal, implementation=implementation)


#: 4096 counts [proposed] models.md A.11, D.7; the disc's power-on phase φ ~ U[0, 1) count, drawn
#: per run from the encoder's own seeded stream [proposed]: a real incremental encoder starts
#: wherever its disc happens to stand, while the lab reads that start as π (hanging) or 0 (A.1).
#: The pendulum's and the cart-pole's implementation condition use it.
ENCODER_4096 = frozen(kind="encoder", counts_per_rev=4096, initial_phase="random")
