"""The rig-controller link over CAN: the plant's DBC frames through a python-can bus.

The ``Sensors`` frame's signals (all but ``alive`` and ``crc``, in the DBC's bit order) carry the
measurement's raw readings in sensor order; the ``Command`` frame carries the DAC code, the
tick k mod 256 of the ``Sensors`` frame it answers (``tick``, 8 bits: a command replayed from
16 ticks ago does not match the rig's tick; the codec sets the frame's alive counter to tick mod 16,
so a lost Sensors frame moves both on alike) and the re-arm flag. Tick 0's
calibration goes first, as ``Calibration`` frames (each float64 constant as two 32-bit words).
Every frame passes the codec's checks (CRC-8/AUTOSAR, alive counter, length, id, ranges) before
it is used; a rejected frame is counted and dropped, never applied. The rig's codec accepts
alive steps up to its watchdog limit (:meth:`CanRigLink.set_alive_window`).

The controller rebuilds the tick index from the 4-bit alive counter of the ``Sensors`` frames
(the rig sends one per tick, so its alive value is k mod 16): the first one seen gives k = its
alive value, and k then advances by the counter's step mod 16, so lost frames move k on by
their number. After 16 or more ``Sensors`` frames lost in a row k is ambiguous by a multiple of
16; the rig then finds no command for its tick (``late_commands``) and stays safe.

Every frame sent and received is kept as ``(monotonic ns, id, data hex, decode result)`` in
``frames`` for the node's session (``/can/tx``, ``/can/rx``); the node takes them each tick
with :meth:`take_frames`.
"""

from __future__ import annotations

import struct
import time
from dataclasses import dataclass

import can

from afc_hil.can.alive import ALIVE_MODULUS
from afc_hil.can.codec import PlantCodec
from afc_hil.can.errors import FrameError
from afc_hil.can.transports import TRANSPORTS, BusConfig, open_bus
from afc_hil.profiles import profile
from afc_hil.rig.link import LINKS, LinkError, ReceivedCommand, RigStatus

#: The signals every frame has besides its payload.
_FRAME_SIGNALS = ("alive", "crc")
_WORDS = struct.Struct("<II")
_FLOAT = struct.Struct("<d")
#: The Command's ``tick`` range: k mod 256 (the DBC's 8-bit signal).
TICK_MODULUS = 256


def reading_signals(codec: PlantCodec) -> tuple[str, ...]:
    """The ``Sensors`` frame's reading signals in bit order (the measurement's sensor order)."""
    frame = codec.database.get_message_by_name("Sensors")
    signals = sorted(frame.signals, key=lambda s: s.start)
    return tuple(s.name for s in signals if s.name not in _FRAME_SIGNALS)


def float_words(value: float) -> tuple[int, int]:
    """A float64 as its two 32-bit words (low, high): bit for bit."""
    return _WORDS.unpack(_FLOAT.pack(value))


def words_float(low: int, high: int) -> float:
    """The float64 of :func:`float_words`' two words."""
    return _FLOAT.unpack(_WORDS.pack(low, high))[0]


@dataclass(frozen=True)
class CanLinkConfig:
    """How a node joins the bus: the transport (``slcan``, ``socketcan``, ``virtual``, ``remote``)
    and its :class:`~afc_hil.can.transports.BusConfig`."""

    transport: str
    bus: BusConfig


class _CanEnd:
    """What both ends share: the bus, the plant's codec for this node, the frame log."""

    node = ""

    def __init__(self, plant: str, bus: can.BusABC) -> None:
        self.codec = PlantCodec(profile(plant).bus_frames, node=self.node)
        self.bus = bus
        self.readings = reading_signals(self.codec)
        #: (monotonic ns, direction "tx"/"rx", id, data hex, decode result) of every frame.
        self.frames: list[tuple[int, str, int, str, str]] = []

    @property
    def rejected(self) -> int:
        return self.codec.rejected_total

    def take_frames(self) -> list[tuple[int, str, int, str, str]]:
        frames, self.frames = self.frames, []
        return frames

    def _send(self, name: str, signals: dict[str, int]) -> None:
        msg = self.codec.encode(name, signals)
        self.bus.send(msg)
        self.frames.append((time.monotonic_ns(), "tx", msg.arbitration_id, msg.data.hex(), name))

    def _decode(self, msg: can.Message) -> tuple[str, dict[str, int]] | None:
        now = time.monotonic_ns()
        try:
            name, signals = self.codec.decode(msg)
        except FrameError as exc:
            self.frames.append((now, "rx", msg.arbitration_id, bytes(msg.data).hex(), f"rejected: {exc.reason}"))
            return None
        self.frames.append((now, "rx", msg.arbitration_id, bytes(msg.data).hex(), name))
        return name, signals

    def close(self) -> None:
        """Shut the bus down; a peer that is already gone (EIO on the pty) is no error here."""
        try:
            self.bus.shutdown()
        except (can.CanError, OSError):
            pass


class CanRigLink(_CanEnd):
    """The rig's end: sends ``Calibration``, ``Sensors`` and ``Status``, takes ``Command``. Never blocks."""

    node = "RIG"
    #: A command's ``tick`` is the answered Sensors frame's tick: k mod 256.
    tick_modulus = TICK_MODULUS

    def __init__(self, plant: str, bus: can.BusABC) -> None:
        super().__init__(plant, bus)
        self._sensors_alive: list[int] = []

    def set_alive_window(self, max_delta: int) -> None:
        """Accept alive steps of 1..``max_delta`` (the watchdog's limit, at most 14)."""
        self.codec.alive_check.max_delta = max(1, min(max_delta, ALIVE_MODULUS - 2))

    def wait_peer(self, timeout_s: float) -> None:
        """Wait until the controller has joined (slcan: opened the adapter's channel)."""
        wait_open = getattr(self.bus, "wait_open", None)
        if wait_open is not None:
            try:
                wait_open(timeout_s)
            except TimeoutError as exc:
                raise LinkError(str(exc)) from None

    def send_calibration(self, calibration: tuple[tuple[float, ...], ...]) -> None:
        for i, items in enumerate(calibration):
            if not items:
                self._send("Calibration", dict(sensor=i, count=0, word=0, item=0, value=0))
            for j, value in enumerate(items):
                for word, bits in enumerate(float_words(value)):
                    self._send("Calibration", dict(sensor=i, count=len(items), word=word, item=j, value=bits))

    def send_measurement(self, k: int, readings: tuple[int, ...]) -> None:
        self._send("Sensors", dict(zip(self.readings, readings)))

    def poll_commands(self) -> list[ReceivedCommand]:
        commands = []
        while (msg := self.bus.recv(timeout=0)) is not None:
            decoded = self._decode(msg)
            if decoded is not None and decoded[0] == "Command":
                s = decoded[1]
                commands.append(ReceivedCommand(s["tick"], s["dac_code"], bool(s["rearm"]), time.monotonic_ns()))
        return commands

    def wait_command(self, timeout_s: float) -> list[ReceivedCommand]:
        """Block up to ``timeout_s`` for the next frame (lockstep), then take what has come."""
        msg = self.bus.recv(timeout=timeout_s)
        if msg is None:
            return []
        decoded = self._decode(msg)
        first = []
        if decoded is not None and decoded[0] == "Command":
            s = decoded[1]
            first.append(ReceivedCommand(s["tick"], s["dac_code"], bool(s["rearm"]), time.monotonic_ns()))
        return first + self.poll_commands()

    def send_status(self, status: RigStatus) -> None:
        self._send("Status", dict(mode=status.mode, fault=status.fault, overruns=min(status.overruns, 65535),
                                  rejected_frames=min(status.rejected, 65535), watchdog=int(status.watchdog_tripped)))


class CanControllerLink(_CanEnd):
    """The controller's end: takes ``Calibration``, ``Sensors`` and ``Status``, sends ``Command``."""

    node = "CONTROLLER"

    def __init__(self, plant: str, bus: can.BusABC) -> None:
        super().__init__(plant, bus)
        self._k = -1
        self._alive = -1
        #: The rig's last ``Status`` signals (empty before the first).
        self.status: dict[str, int] = {}
        self._calibration: dict[tuple[int, int], list[int | None]] = {}
        self._counts: dict[int, int] = {}

    def receive_calibration(self, n_sensors: int, timeout_s: float) -> tuple[tuple[float, ...], ...]:
        deadline = time.monotonic() + timeout_s
        while not self._calibrated(n_sensors):
            left = deadline - time.monotonic()
            msg = self.bus.recv(timeout=max(left, 0.0)) if left > 0 else None
            if msg is None:
                raise LinkError(f"no complete calibration from the rig within {timeout_s:g} s "
                                f"(have sensors {sorted(self._counts)} of {n_sensors})")
            self._take(msg)
        return tuple(tuple(words_float(*self._calibration[(i, j)]) for j in range(self._counts[i]))
                     for i in range(n_sensors))

    def _calibrated(self, n_sensors: int) -> bool:
        return all(i in self._counts and all(None not in self._calibration.get((i, j), [None])
                                             for j in range(self._counts[i])) for i in range(n_sensors))

    def receive_measurement(self, timeout_s: float) -> tuple[int, tuple[int, ...]] | None:
        deadline = time.monotonic() + timeout_s
        while True:
            left = deadline - time.monotonic()
            msg = self.bus.recv(timeout=max(left, 0.0))
            if msg is None:
                return None
            got = self._take(msg)
            if got is not None:
                return got

    def _take(self, msg: can.Message) -> tuple[int, tuple[int, ...]] | None:
        decoded = self._decode(msg)
        if decoded is None:
            return None
        name, s = decoded
        if name == "Sensors":
            alive = s["alive"]
            self._k = alive if self._alive < 0 else self._k + ((alive - self._alive) % ALIVE_MODULUS or ALIVE_MODULUS)
            self._alive = alive
            return self._k, tuple(s[r] for r in self.readings)
        if name == "Calibration":
            self._counts[s["sensor"]] = s["count"]
            if s["count"]:
                self._calibration.setdefault((s["sensor"], s["item"]), [None, None])[s["word"]] = s["value"]
        elif name == "Status":
            self.status = s
        return None

    @property
    def last_alive(self) -> int:
        """The alive value of the last ``Sensors`` frame (what a command echoes as ``tick``)."""
        return self._alive

    def send_command(self, k: int, value: int, rearm: bool) -> None:
        self._send("Command", dict(dac_code=value, tick=self._k % TICK_MODULUS, rearm=int(rearm)))


class CanLinks:
    """The CAN link on one python-can transport, as :data:`LINKS` holds it."""

    def __init__(self, transport: str) -> None:
        self.transport = transport

    def open(self, role: str, spec, loop, plant: str) -> CanRigLink | CanControllerLink:
        config = BusConfig(channel=spec.channel, bus_timing=spec.bus_timing)
        return self.rig(plant, config) if role == "rig" else self.controller(plant, config)

    def rig(self, plant: str, config: BusConfig) -> CanRigLink:
        return CanRigLink(plant, _open(self.transport, "rig", config))

    def controller(self, plant: str, config: BusConfig) -> CanControllerLink:
        return CanControllerLink(plant, _open(self.transport, "controller", config))


def _open(transport: str, role: str, config: BusConfig) -> can.BusABC:
    try:
        return open_bus(transport, role, config)
    except (OSError, can.CanError, ValueError, ImportError) as exc:
        raise LinkError(f"cannot open the {transport} bus for the {role} ({config.channel or 'default channel'}): "
                        f"{exc}") from exc


for _name in TRANSPORTS.names():  # every CAN transport is a rig link
    LINKS.register(_name)(CanLinks(_name))
