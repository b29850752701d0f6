"""The rig's side of the tick: scenario events, the plant, the sensors' instruments up to their
raw readings, the actuator's instruments from the raw command to the applied input.

One tick k (t = k·dt) on the rig::

    readings = rig.measure(k)       # events due at k, y = plant.outputs(), raw readings
    (tick 0: rig.calibration() goes with the measurement)
    u_applied = rig.apply(k, command)   # the raw command -> actuator chain -> u_applied
                                        # (several inputs: a tuple each way, in input order)
    rig.step()                      # plant.step(u_applied, dt)

``rig.outputs`` (y of the last ``measure``) and ``u_applied`` are the rig's record of the tick
(:mod:`afc_hil.loop.rows`). Everything in and out is a plain value (:mod:`afc_hil.loop.messages`),
so the rig can run in its own process.

The watchdog (issue 8) lives here, around :meth:`RigSide.apply`: with no valid command for
three ticks it calls ``apply(k, safe_command)`` with the controller side's
:attr:`~afc_hil.loop.controller_side.ControllerSide.safe_command` (handed over as a plain value)
until it is re-armed.
"""

from __future__ import annotations

import operator
from collections.abc import Mapping, Sequence
from itertools import repeat

from plant_emulators.instruments import Chain, instrument_rng
from plant_emulators.instruments.split import ActuatorSplit, SensorSplit
from plant_emulators.plant import Plant

from afc_hil.loop import fanout
from afc_hil.loop.messages import Calibration, Measurement
from afc_hil.loop.scenario import Scenario
from afc_hil.loop.wiring import ActuatorPath, Loop, SensorPath, actuator_paths, chain_paths, sensor_prefix


class RigSide:
    """The plant and the instruments on the rig's end of the bus.

    Parameters
    ----------
    plant : Plant
    sensors : sequence of SensorPath
        In the order of the measurement's readings.
    actuator : Chain or sequence of ActuatorPath
        The plant's one input's chain, or each input's (``Loop.actuator``).
    period_s : float
        dt; the plant is stepped by exactly dt per tick, t = k·dt.
    seed : int
        The experiment seed (each instrument's stream by its path).
    scenario : Scenario
    plant_params, x0 : Mapping
        What ``plant.reset`` gets.
    """

    def __init__(self, plant: Plant, sensors: Sequence[SensorPath], actuator: Chain | Sequence[ActuatorPath],
                 period_s: float, seed: int,
                 scenario: Scenario, plant_params: Mapping[str, float | int] = {}, x0: Mapping[str, float] = {}) -> None:
        self.plant = plant
        self.scenario = scenario
        self.period_s = period_s
        self.seed = seed
        self.plant_params, self.x0 = dict(plant_params), dict(x0)
        self._sensors = tuple((s, SensorSplit.of(s.chain)) for s in sensors)
        self._actuators = tuple((prefix, chain, ActuatorSplit.of(chain)) for prefix, chain in actuator_paths(actuator))
        self._several = not isinstance(actuator, Chain)
        self._read = fanout.readings([(s.output_index, split.reading()) for s, split in self._sensors])
        #: y at the last :meth:`measure` (the rig's ``/plant/state`` row).
        self.outputs: tuple[float, ...] = ()

    @classmethod
    def of(cls, loop: Loop) -> "RigSide":
        """The rig's side of ``loop``."""
        return cls(loop.plant, loop.sensors, loop.actuator, loop.period_s, loop.seed, loop.scenario,
                   loop.plant_params, loop.x0)

    def reset(self) -> None:
        """Start afresh: plant reset, the rig's instruments on their own streams, scenario rewound;
        then arm the tick (:meth:`measure`, :meth:`apply` and :meth:`step` work from here on)."""
        self.plant.reset(self.plant_params, self.x0)
        for sensor, split in self._sensors:  # the rig's stages open the chain
            mine = split.rig_instruments()
            _reset(mine, chain_paths(sensor_prefix(sensor.name), sensor.chain)[:len(mine)], self.seed)
        for prefix, chain, split in self._actuators:  # and close the actuator chains
            mine = split.rig_instruments()
            _reset(mine, chain_paths(prefix, chain)[len(chain) - len(mine):], self.seed)
        self.scenario.reset()
        self.outputs = ()
        self.measure, self.apply, self.step = self._armed()

    # The tick's three calls. reset() replaces them on the instance by closures over locals
    # (the hot path: no attribute look-ups per tick); these say what they do, and that reset
    # comes first.
    def measure(self, k: int) -> tuple[int | float, ...]:
        """Tick ``k``'s raw readings (sensor order), after the events due at ``k``; keeps y in
        :attr:`outputs`."""
        raise RuntimeError("RigSide.reset() must come before the first tick")

    def apply(self, k: int, command: int | float | tuple) -> float | tuple[float, ...]:
        """The raw command (float u, or the DAC code) through the actuator chain: returns u_applied
        (several inputs: a tuple of raw commands in input order, each through its own chain)."""
        raise RuntimeError("RigSide.reset() must come before the first tick")

    def step(self) -> None:
        """plant.step(u_applied, dt) with the last :meth:`apply`'s u_applied: to the next tick."""
        raise RuntimeError("RigSide.reset() must come before the first tick")

    def _armed(self):
        side, plant, scenario, dt = self, self.plant, self.scenario, self.period_s
        read, outputs, plant_step = self._read, plant.outputs, plant.step
        next_event, u_applied = scenario.next_tick, 0.0
        actuate = self._application()

        def measure(k: int) -> tuple[int | float, ...]:
            nonlocal next_event
            if k == next_event:
                scenario.apply(k, plant)
                next_event = scenario.next_tick
            y = side.outputs = outputs()
            return read(y, k * dt)

        def apply(k: int, command):
            nonlocal u_applied
            u_applied = actuate(command, k * dt)
            return u_applied

        def step() -> None:
            plant_step(u_applied, dt)

        return measure, apply, step

    def _application(self):
        """``(raw command, t) -> u_applied``: the one chain's, or each input's chain on its own
        command (a tuple in input order)."""
        applications = tuple(split.application() for _, _, split in self._actuators)
        if not self._several:
            return applications[0]
        call, n = operator.call, len(applications)
        return lambda commands, t: tuple(map(call, applications, commands, repeat(t, n)))

    def power_cycle(self) -> None:
        """A reboot of the rig's electronics: each rig-side sensor instrument's ``power_cycle``
        (an incremental encoder's counter loses its count); the plant and the actuator chain are
        not touched (the physics goes on)."""
        for _, split in self._sensors:
            for instrument in split.rig_instruments():
                instrument.power_cycle()

    def calibration(self) -> Calibration:
        """Per sensor, its converter's power-on constants (valid after ``measure(0)``)."""
        return tuple(split.reader.calibration() if split.reader is not None else () for _, split in self._sensors)

    def measurement(self, k: int) -> Measurement:
        """:meth:`measure` as the bus message (tick 0 with the calibration)."""
        readings = self.measure(k)
        return Measurement(k, readings, self.calibration() if k == 0 else None)


def _reset(instruments, paths: Sequence[str], seed: int) -> None:
    for instrument, path in zip(instruments, paths, strict=True):
        instrument.reset(instrument_rng(seed, path))
