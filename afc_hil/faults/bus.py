"""Bus faults (rig only): a python-can bus wrapper, :class:`FaultyBus`, that does to the rig's
frames what a misbehaving bus would, inside each fault's window.

The wrapper sits between the rig node's link and its bus (:func:`wrap_bus`); the nodes do not
change. Its clock is the rig's own tick count: the k-th ``Sensors`` frame the rig sends opens
tick k, t = k·dt (the rig sends one per tick, in real time and in lockstep alike), so a
window means the same ticks on every transport.

``direction`` says which frames a kind acts on: ``rx`` (what the rig receives: the
controller's commands; the default), ``tx`` (what the rig sends), ``both``. ``target`` is a
frame name of the plant's DBC (``Command``, ``Sensors``, ``Status`` ...) or ``any``; for
``bus_stop`` the node that goes silent (``controller``: the rig receives nothing; ``rig``: it
sends nothing).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # python-can is imported where a frame is made (an experiment load does not need it)
    import can

from afc_hil.faults.kinds import FAULTS, register_fault
from afc_hil.faults.spec import FaultSpec

DIRECTIONS = ("rx", "tx", "both")


@dataclass
class BusFault:
    """What every bus kind has: the direction it acts on and its random stream's seed.

    Parameters
    ----------
    direction : str
        ``rx``, ``tx`` or ``both``.
    seed : int
        Seed of the kind's own random stream (drops, jitter, which bit) [proposed: 0].
    """

    direction: str = "rx"
    seed: int = 0

    def __post_init__(self) -> None:
        if self.direction not in DIRECTIONS:
            raise ValueError(f"direction must be one of {', '.join(DIRECTIONS)}, got {self.direction!r}")

    def start(self, rng: np.random.Generator, period_s: float) -> None:
        """Arm the kind for a run (its stream, the tick period)."""
        self._rng, self._dt, self._count = rng, period_s, 0

    def frames(self, msg: can.Message, k: int) -> list[tuple[int, can.Message]]:
        """What becomes of ``msg`` at tick ``k``: (tick to deliver it at, frame) pairs; [] drops it."""
        return [(k, msg)]


def _probability(p: float, name: str = "probability") -> None:
    if not 0.0 <= p <= 1.0:
        raise ValueError(f"{name} must be in [0, 1], got {p}")


@register_fault("bus_drop", family="bus", strength="probability")
@dataclass
class BusDrop(BusFault):
    """Frames lost: each with ``probability``, or (``burst`` > 0) the first ``burst`` frames of
    the window.

    Parameters
    ----------
    probability : float
        Chance each frame is lost, in [0, 1]; 1 [proposed].
    burst : int
        Lose exactly this many frames from the window's start (0: use ``probability``).
    """

    probability: float = 1.0
    burst: int = 0

    def __post_init__(self) -> None:
        super().__post_init__()
        _probability(self.probability)
        if self.burst < 0:
            raise ValueError(f"burst must be >= 0 frames, got {self.burst}")

    def frames(self, msg, k):
        self._count += 1
        lost = self._count <= self.burst if self.burst else self._rng.random() < self.probability
        return [] if lost else [(k, msg)]


@register_fault("bus_delay", family="bus", strength="delay_s")
@dataclass
class BusDelay(BusFault):
    """Frames late by ``delay_s`` plus U[0, ``jitter_s``), delivered on the first tick at or
    after their arrival (so a delay of one period or more costs the controller that tick).

    Parameters
    ----------
    delay_s : float
        Fixed delay (s); 0.02 [proposed].
    jitter_s : float
        Width of the uniform jitter (s); 0 [proposed].
    """

    delay_s: float = 0.02
    jitter_s: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (0.0 <= self.delay_s < math.inf and 0.0 <= self.jitter_s < math.inf):
            raise ValueError(f"delay_s and jitter_s must be >= 0 s and finite, got {self.delay_s}, {self.jitter_s}")

    def frames(self, msg, k):
        late = self.delay_s + (self._rng.random() * self.jitter_s if self.jitter_s else 0.0)
        return [(k + math.ceil(late / self._dt - 1e-9), msg)]


@register_fault("bus_duplicate", family="bus", strength="probability")
@dataclass
class BusDuplicate(BusFault):
    """Frames delivered twice, each with ``probability`` (1 [proposed])."""

    probability: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        _probability(self.probability)

    def frames(self, msg, k):
        return [(k, msg), (k, _copy(msg))] if self._rng.random() < self.probability else [(k, msg)]


@register_fault("bus_reorder", family="bus")
@dataclass
class BusReorder(BusFault):
    """Consecutive frames swapped in pairs: the first of a pair is held and goes after the second."""

    def start(self, rng, period_s):
        super().start(rng, period_s)
        self._held: can.Message | None = None

    def frames(self, msg, k):
        if self._held is None:
            self._held = msg
            return []
        first, self._held = self._held, None
        return [(k, msg), (k, first)]


@register_fault("bus_bitflip", family="bus", strength="probability")
@dataclass
class BusBitflip(BusFault):
    """One bit of the payload flipped (a random one), each frame with ``probability``; the
    codec's CRC-8 catches every single-bit error, so the frame is rejected and counted.

    Parameters
    ----------
    probability : float
        Chance a frame is corrupted, in [0, 1]; 1 [proposed].
    """

    probability: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        _probability(self.probability)

    def frames(self, msg, k):
        if not msg.data or self._rng.random() >= self.probability:
            return [(k, msg)]
        bad = _copy(msg)
        bit = int(self._rng.integers(len(bad.data) * 8))
        bad.data[bit // 8] ^= 1 << (bit % 8)
        return [(k, bad)]


@register_fault("bus_babble", family="bus", strength="rate_hz")
@dataclass
class BusBabble(BusFault):
    """A babbling node: ``rate_hz`` frames per second of id ``arbitration_id`` and random
    payload arrive with the rig's traffic (on the rig's receive side).

    Parameters
    ----------
    rate_hz : float
        Frames per second; 5000 [proposed] (a quarter of a 500 kbit/s bus).
    arbitration_id : int
        Their id; 0 (the highest priority) [proposed].
    """

    rate_hz: float = 5000.0
    arbitration_id: int = 0

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0.0 <= self.rate_hz < math.inf:
            raise ValueError(f"rate_hz must be >= 0 and finite, got {self.rate_hz}")
        if not 0 <= self.arbitration_id < 0x800:
            raise ValueError(f"arbitration_id must be an 11-bit id, got {self.arbitration_id}")

    def babble(self, k: int, since: int) -> list[can.Message]:
        """The frames of tick ``k`` (``since`` ticks into the window)."""
        import can

        n = math.floor(self.rate_hz * self._dt * (since + 1)) - math.floor(self.rate_hz * self._dt * since)
        return [can.Message(arbitration_id=self.arbitration_id, is_extended_id=False,
                            data=bytes(self._rng.integers(0, 256, 8, dtype=np.uint8))) for _ in range(n)]


@register_fault("bus_stop", family="bus")
@dataclass
class BusStop(BusFault):
    """A node stopped for the window: ``target = "controller"`` (the rig receives nothing) or
    ``"rig"`` (it sends nothing)."""

    def frames(self, msg, k):
        return []


#: bus_stop targets -> the direction that goes silent.
STOP_DIRECTION = {"controller": "rx", "rig": "tx"}


@dataclass
class _Armed:
    spec: FaultSpec
    kind: BusFault
    ids: frozenset[int] | None  # None: any frame
    first: int
    end: float


class FaultyBus:
    """A python-can bus with bus faults (see the module docstring); everything else passes on.

    Parameters
    ----------
    bus : can.BusABC
        The rig node's bus.
    faults : sequence of FaultSpec
        The run's bus faults (others are ignored).
    period_s : float
        dt, the rig's tick period.
    frame_ids : callable
        Frame name -> its arbitration id (the plant's DBC).
    sensors_id : int
        The ``Sensors`` frame's id (the rig's clock).
    log : callable, optional
        ``log(t, event, spec)`` for the ``/faults`` channel (``start``, ``end``).
    """

    def __init__(self, bus: can.BusABC, faults: Sequence[FaultSpec], period_s: float,
                 frame_ids: Callable[[str], int], sensors_id: int,
                 log: Callable[[float, str, FaultSpec], None] | None = None) -> None:
        self.bus, self.period_s, self.sensors_id = bus, period_s, sensors_id
        self.k = -1
        self._log = log
        self._armed = [self._arm(spec, frame_ids) for spec in faults if spec.family == "bus"]
        self._rx: list[tuple[int, can.Message]] = []
        self._tx: list[tuple[int, can.Message]] = []
        self._state: dict[int, str] = {}
        #: (tick, fault kind) of every frame the faults acted on (for tests and the record).
        self.injected: list[tuple[int, str]] = []
        #: Received frames a fault dropped or held back so far (:func:`afc_hil.faults.rig.lockstep_losses`).
        self.swallowed = 0

    def _arm(self, spec: FaultSpec, frame_ids) -> _Armed:
        kind = FAULTS.get(spec.kind).cls(**spec.params)
        if isinstance(kind, BusStop):
            kind.direction = STOP_DIRECTION.get(spec.target, "rx")
            ids = None
        else:
            ids = None if spec.target == "any" else frozenset([frame_ids(spec.target)])
        kind.start(np.random.default_rng(np.random.SeedSequence(spec.params.get("seed", 0))), self.period_s)
        first = math.ceil(spec.start_s / self.period_s - 1e-9)
        end = math.ceil(spec.end_s / self.period_s - 1e-9) if math.isfinite(spec.end_s) else math.inf
        return _Armed(spec, kind, ids, first, end)

    def _live(self, direction: str, msg: can.Message | None = None):
        for i, armed in enumerate(self._armed):
            on = armed.first <= self.k < armed.end
            state = "start" if on else ("end" if self._state.get(i) == "start" else None)
            if state and self._state.get(i) != state:
                self._state[i] = state
                if self._log is not None:
                    self._log(self.k * self.period_s, state, armed.spec)
            if on and armed.kind.direction in (direction, "both") and (
                    msg is None or armed.ids is None or msg.arbitration_id in armed.ids):
                yield armed

    def _through(self, msg: can.Message, direction: str) -> list[tuple[int, can.Message]]:
        out = [(self.k, msg)]
        for armed in self._live(direction, msg):
            out = [pair for _, m in out for pair in armed.kind.frames(m, self.k)]
            self.injected.append((self.k, armed.spec.kind))
        return out

    # --- the python-can surface the links use ---------------------------------------------
    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if msg.arbitration_id == self.sensors_id:
            self.k += 1
            self._rx.extend(self._babble())
        self._tx.extend(self._through(msg, "tx"))
        due = [m for at, m in self._tx if at <= self.k]
        self._tx = [(at, m) for at, m in self._tx if at > self.k]
        for m in due:
            self.bus.send(m, timeout)

    def recv(self, timeout: float | None = None) -> can.Message | None:
        while True:
            for i, (at, m) in enumerate(self._rx):
                if at <= self.k:
                    del self._rx[i]
                    return m
            msg = self.bus.recv(timeout=timeout)
            if msg is None:
                return None
            out = self._through(msg, "rx")
            self._rx.extend(out)
            if not any(at <= self.k for at, _ in out):
                self.swallowed += 1
                return None  # the frame is gone (or late): say so now, do not wait for another

    def _babble(self) -> list[tuple[int, can.Message]]:
        out = []
        for armed in self._live("rx"):
            if isinstance(armed.kind, BusBabble):
                out += [(self.k, m) for m in armed.kind.babble(self.k, self.k - armed.first)]
        return out

    def shutdown(self) -> None:
        self.bus.shutdown()

    def __getattr__(self, name: str):  # wait_open, channel_info, ...
        return getattr(self.bus, name)


def _copy(msg: can.Message) -> can.Message:
    import can

    return can.Message(arbitration_id=msg.arbitration_id, is_extended_id=msg.is_extended_id,
                       data=bytearray(msg.data), dlc=msg.dlc, timestamp=msg.timestamp)


def wrap_bus(bus: can.BusABC, faults: Sequence[FaultSpec], period_s: float, database,
             log: Callable[[float, str, FaultSpec], None] | None = None) -> can.BusABC:
    """``bus`` wrapped in a :class:`FaultyBus` when ``faults`` has bus faults, else ``bus`` itself.

    ``database`` is the plant's cantools database (the link's ``codec.database``).
    """
    if not any(f.family == "bus" for f in faults):
        return bus
    return FaultyBus(bus, faults, period_s, lambda name: database.get_message_by_name(name).frame_id,
                     database.get_message_by_name("Sensors").frame_id, log)
