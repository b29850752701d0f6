"""The rig-controller link over CAN: the plant's DBC frames through a python-can bus.

The ``Sensors`` frame's signals (all but ``alive`` and ``crc``, in the DBC's bit order) carry the
measurement's raw readings in sensor order; the ``Command`` frame carries the DAC code, the
tick k mod 256 of the ``Sensors`` frame it answers (``tick``, 8 bits: a command replayed from
16 ticks ago does not match the rig's tick; the codec sets the frame's alive counter to tick mod 16,
so a lost Sensors frame moves both on alike) and the re-arm flag. The calibration goes as
``Calibration`` frames (each float64 constant as two 32-bit words) after each ``Join``.
Every frame passes the codec's checks (CRC-8/AUTOSAR, alive counter, length, id, ranges) before
it is used; a rejected frame is counted and dropped, never applied. The rig's codec accepts
alive steps up to its watchdog limit (:meth:`CanRigLink.set_alive_window`).

Joining (docs/rig.md, "Rejoining"). The rig opens each sequence with a ``Join`` frame carrying
the full tick k of the ``Sensors`` frame that follows, then the ``Calibration`` frames and a
``Status`` frame of the rig as it stands: at tick 0,
at the first tick after its own restart, and at the tick after a controller's boot-up
(``ControllerHeartbeat`` state 0, which the controller sends when it starts and every 16
``Sensors`` frames until it has joined). A Join's and a boot-up's alive counter is not checked
(each opens a new sequence: a restarted sender counts from 0 again); the controller forgets
every alive reference of the rig's frames when it takes a Join, the rig forgets the Command's
when it sends one. A ``Sensors`` frame that comes while the Join's calibration is not complete
(the frames win arbitration in id order under bus timing) is held and answered once it is.

Between Joins the controller advances k by the 4-bit alive counter of the ``Sensors`` frames
(the rig sends one per tick): each accepted step adds its size, so lost frames move k on by
their number. After 16 or more ``Sensors`` frames lost in a row k is ambiguous by a multiple of
16; the rig then finds no command for its tick (``late_commands``) and stays safe. (A link used
without :meth:`CanControllerLink.receive_calibration`, as the codec tests do, takes the first
``Sensors`` frame's alive value as k.)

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
#: ``ControllerHeartbeat.state`` of a controller that (re)started and asks for a Join (CANopen's boot-up).
BOOT_UP = 0
#: A controller not joined yet repeats its boot-up after this many Sensors frames [proposed].
JOIN_RETRY_FRAMES = 16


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

    #: The frame whose alive counter this end does not check (it opens a new sequence).
    unchecked = ""

    def __init__(self, plant: str, bus: can.BusABC) -> None:
        self.plant = plant
        self.codec = PlantCodec(profile(plant).bus_frames, node=self.node)
        self.bus = bus
        self.readings = reading_signals(self.codec)
        self._unchecked = self.frame_id(self.unchecked) if self.unchecked else None
        #: (monotonic ns, direction "tx"/"rx", id, data hex, decode result) of every frame.
        self.frames: list[tuple[int, str, int, str, str]] = []
        self._rejected_before = 0  # by codecs this end had before a power cycle

    def frame_id(self, name: str) -> int:
        """The id of frame ``name`` in the plant's DBC."""
        return self.codec.database.get_message_by_name(name).frame_id

    @property
    def rejected(self) -> int:
        return self._rejected_before + self.codec.rejected_total

    def take_frames(self) -> list[tuple[int, str, int, str, str]]:
        frames, self.frames = self.frames, []
        return frames

    def _send(self, name: str, signals: dict[str, int]) -> None:
        msg = self.codec.encode(name, signals)
        self.bus.send(msg)
        self.frames.append((time.monotonic_ns(), "tx", msg.arbitration_id, msg.data.hex(), name))

    def _decode(self, msg: can.Message) -> tuple[str, dict[str, int]] | None:
        now = time.monotonic_ns()
        if msg.arbitration_id == self._unchecked:
            self.codec.alive_check.resync(self._unchecked)  # accepted as a first frame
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
    """The rig's end: sends ``Join``, ``Calibration``, ``Sensors`` and ``Status``, takes ``Command``
    and the controller's boot-up. Never blocks (but ``wait_command``, ``wait_peer``, ``wait_join``)."""

    node = "RIG"
    unchecked = "ControllerHeartbeat"
    #: A command's ``tick`` is the answered Sensors frame's tick: k mod 256.
    tick_modulus = TICK_MODULUS

    def __init__(self, plant: str, bus: can.BusABC) -> None:
        super().__init__(plant, bus)
        self._command_id = self.frame_id("Command")
        #: A controller's boot-up came and no valid command since: Join due at the next tick.
        self.join_requested = False
        #: Frames that arrived while the rig's electronics were down (never decoded).
        self.dropped_while_down = 0
        self._spare_codecs: list[PlantCodec] = []
        self._alive_window: int | None = None

    def set_alive_window(self, max_delta: int) -> None:
        """Accept alive steps of 1..``max_delta`` (the watchdog's limit, at most 14)."""
        self._alive_window = max(1, min(max_delta, ALIVE_MODULUS - 2))
        self.codec.alive_check.max_delta = self._alive_window

    def wait_peer(self, timeout_s: float) -> None:
        """Wait until the controller has joined (slcan: opened the adapter's channel)."""
        wait_open = getattr(self.bus, "wait_open", None)
        if wait_open is not None:
            try:
                wait_open(timeout_s)
            except TimeoutError as exc:
                raise LinkError(str(exc)) from None

    def join_due(self) -> bool:
        """A controller asked to join (its boot-up) and has sent no valid command since."""
        return self.join_requested

    def wait_join(self, timeout_s: float) -> None:
        """Block until a controller's boot-up has come (lockstep: the restarted controller);
        LinkError after ``timeout_s``. Commands that come meanwhile are dropped."""
        deadline = time.monotonic() + timeout_s
        while not self.join_requested:
            left = deadline - time.monotonic()
            msg = self.bus.recv(timeout=left) if left > 0 else None
            if msg is None:
                raise LinkError(f"lockstep: no controller asked to join within {timeout_s:g} s "
                                "(the restarted controller node did not start)")
            self._received(msg)

    def send_join(self, k: int, calibration: tuple[tuple[float, ...], ...], status: RigStatus) -> None:
        """Open a sequence: ``Join`` (tick k), the ``Calibration`` frames and the rig's ``Status``
        as it stands (a joining controller knows at once whether the watchdog is tripped); the
        joining controller's Command counter starts over, so its reference is forgotten."""
        self._send("Join", {"k": k})
        self.send_calibration(calibration)
        self.send_status(status)
        self.codec.alive_check.resync(self._command_id)
        self.join_requested = False

    def send_calibration(self, calibration: tuple[tuple[float, ...], ...]) -> None:
        for i, items in enumerate(calibration):
            if not items:
                self._send("Calibration", dict(sensor=i, count=0, word=0, item=0, value=0))
            for j, value in enumerate(items):
                for word, bits in enumerate(float_words(value)):
                    self._send("Calibration", dict(sensor=i, count=len(items), word=word, item=j, value=bits))

    def prepare_power_cycles(self, n: int) -> None:
        """Build the codecs of ``n`` power cycles now (a codec takes ~20 ms to load: not in a tick)."""
        self._spare_codecs = [PlantCodec(profile(self.plant).bus_frames, node=self.node) for _ in range(n)]

    def power_cycle(self, k: int) -> None:
        """The rig's interface rebooted and is back at tick ``k``: a fresh codec (alive counters
        from 0, no alive references), no join pending, every frame that arrived while it was down
        dropped (:attr:`dropped_while_down`), and a bus-fault wrapper's clock set to k (it counts
        the Sensors frames sent, and none were). The rejected frames so far stay in
        :attr:`rejected` (the bench's count over the run)."""
        from afc_hil.faults.bus import FaultyBus

        self._rejected_before += self.codec.rejected_total
        self.codec = self._spare_codecs.pop() if self._spare_codecs else PlantCodec(profile(self.plant).bus_frames,
                                                                                    node=self.node)
        if self._alive_window is not None:
            self.codec.alive_check.max_delta = self._alive_window
        self.join_requested = False
        while self.bus.recv(timeout=0) is not None:
            self.dropped_while_down += 1
        if isinstance(self.bus, FaultyBus):
            self.bus.k = k - 1

    def send_measurement(self, k: int, readings: tuple[int, ...]) -> None:
        self._send("Sensors", dict(zip(self.readings, readings)))

    def _received(self, msg: can.Message) -> ReceivedCommand | None:
        """Decode one frame: a valid Command (it also ends a pending join: that controller is in),
        or None (a boot-up sets :attr:`join_requested`)."""
        decoded = self._decode(msg)
        if decoded is None:
            return None
        name, s = decoded
        if name == "Command":
            self.join_requested = False
            return ReceivedCommand(s["tick"], s["dac_code"], bool(s["rearm"]), time.monotonic_ns())
        if name == "ControllerHeartbeat" and s["state"] == BOOT_UP:
            self.join_requested = True
        return None

    def poll_commands(self) -> list[ReceivedCommand]:
        commands = []
        while (msg := self.bus.recv(timeout=0)) is not None:
            if (command := self._received(msg)) is not None:
                commands.append(command)
        return commands

    def wait_command(self, timeout_s: float) -> list[ReceivedCommand]:
        """Block up to ``timeout_s`` for the next frame (lockstep), then take what has come."""
        msg = self.bus.recv(timeout=timeout_s)
        if msg is None:
            return []
        command = self._received(msg)
        return ([command] if command is not None else []) + self.poll_commands()

    def send_status(self, status: RigStatus) -> None:
        self._send("Status", dict(mode=status.mode, fault=status.fault, overruns=min(status.overruns, 65535),
                                  rejected_frames=min(status.rejected, 65535), watchdog=int(status.watchdog_tripped)))


class CanControllerLink(_CanEnd):
    """The controller's end: takes ``Join``, ``Calibration``, ``Sensors`` and ``Status``, sends
    ``Command`` and its boot-up (``ControllerHeartbeat`` state 0)."""

    node = "CONTROLLER"
    unchecked = "Join"

    def __init__(self, plant: str, bus: can.BusABC) -> None:
        super().__init__(plant, bus)
        self._k = -1
        self._alive = -1
        #: The rig's last ``Status`` signals (empty before the first).
        self.status: dict[str, int] = {}
        self._calibration: dict[tuple[int, int], list[int | None]] = {}
        self._counts: dict[int, int] = {}
        #: Sensors in the calibration (None: a link used without receive_calibration, no joining).
        self._n_sensors: int | None = None
        self._next_k: int | None = None  # the last Join's k, for the next Sensors frame
        self._joining = False  # a Join came and its calibration is not complete yet
        self._joined = False  # a Join and its calibration are complete
        self._held: tuple[int, tuple[int, ...]] | None = None  # a Sensors frame that came while joining
        self._fresh: tuple[tuple[float, ...], ...] | None = None  # a calibration not yet taken
        self._since_request = 0
        #: Joins taken so far (1 after a start at tick 0; one more per rig restart).
        self.joins = 0
        #: Why the bus went away (its error), or "" while it is there.
        self.bus_gone = ""

    def request_join(self) -> None:
        """Send the boot-up (``ControllerHeartbeat`` state 0): the rig answers with a Join."""
        self._send("ControllerHeartbeat", {"state": BOOT_UP})
        self._since_request = 0

    def receive_calibration(self, n_sensors: int, timeout_s: float) -> tuple[tuple[float, ...], ...]:
        """Ask to join, and wait for the rig's Join and its complete calibration."""
        self._n_sensors = n_sensors
        self.request_join()
        deadline = time.monotonic() + timeout_s
        while not self._joined or self._joining:
            left = deadline - time.monotonic()
            msg = self._recv(max(left, 0.0)) if left > 0 else None
            if msg is None and self.bus_gone:
                raise LinkError(f"the rig's bus is gone ({self.bus_gone}) before its Join came: the rig node stopped")
            if msg is None:
                raise LinkError(f"no complete calibration from the rig within {timeout_s:g} s "
                                f"(have sensors {sorted(self._counts)} of {n_sensors})")
            if (got := self._take(msg)) is not None:
                self._hold(got)
        return self.take_calibration()

    def take_calibration(self) -> tuple[tuple[float, ...], ...] | None:
        """The calibration of the last Join once complete, the first time it is asked for; else None
        (after a rig restart the node calibrates again before it answers)."""
        fresh, self._fresh = self._fresh, None
        return fresh

    def _calibrated(self, n_sensors: int) -> bool:
        return all(i in self._counts and all(None not in self._calibration.get((i, j), [None])
                                             for j in range(self._counts[i])) for i in range(n_sensors))

    def _calibration_values(self, n_sensors: int) -> tuple[tuple[float, ...], ...]:
        return tuple(tuple(words_float(*self._calibration[(i, j)]) for j in range(self._counts[i]))
                     for i in range(n_sensors))

    def receive_measurement(self, timeout_s: float) -> tuple[int, tuple[int, ...]] | None:
        """The next ``(k, readings)`` to answer, or None when no Sensors frame came for ``timeout_s``."""
        deadline = time.monotonic() + timeout_s
        while True:
            if self._held is not None and not self._joining:
                held, self._held = self._held, None
                return held
            left = deadline - time.monotonic()
            msg = self._recv(max(left, 0.0))
            if msg is None:
                return None
            got = self._take(msg)
            if got is None:
                continue
            deadline = time.monotonic() + timeout_s  # the rig is there: a gap counts from its last frame
            if self._n_sensors is None or (self._joined and not self._joining):
                return got
            self._hold(got)

    def _recv(self, timeout_s: float) -> can.Message | None:
        """The next frame, or None after ``timeout_s`` or when the bus is gone (the rig's node
        ended and closed its adapter: :attr:`bus_gone` says why)."""
        try:
            return self.bus.recv(timeout=timeout_s)
        except (can.CanError, OSError) as exc:
            self.bus_gone = str(exc)
            return None

    def _hold(self, got: tuple[int, tuple[int, ...]]) -> None:
        """A Sensors frame before this end has joined: held while a Join's calibration comes in,
        dropped before any Join (and the boot-up repeated every JOIN_RETRY_FRAMES)."""
        if self._joining:
            self._held = got
            return
        self._since_request += 1
        if self._since_request >= JOIN_RETRY_FRAMES:
            self.request_join()

    def _take(self, msg: can.Message) -> tuple[int, tuple[int, ...]] | None:
        decoded = self._decode(msg)
        if decoded is None:
            return None
        name, s = decoded
        if name == "Sensors":
            alive = s["alive"]
            if self._next_k is not None:
                self._k, self._next_k = self._next_k, None
            else:
                self._k = alive if self._alive < 0 else self._k + ((alive - self._alive) % ALIVE_MODULUS or ALIVE_MODULUS)
            self._alive = alive
            return self._k, tuple(s[r] for r in self.readings)
        if name == "Join":
            self._join(s["k"])
        elif name == "Calibration":
            self._counts[s["sensor"]] = s["count"]
            if s["count"]:
                self._calibration.setdefault((s["sensor"], s["item"]), [None, None])[s["word"]] = s["value"]
            if self._joining and self._calibrated(self._n_sensors or 0):
                self._joining, self._joined = False, True
                self._fresh = self._calibration_values(self._n_sensors or 0)
        elif name == "Status":
            self.status = s
        return None

    def _join(self, k: int) -> None:
        """A Join: the rig's frames start new sequences, its calibration comes anew, tick k is next."""
        self.codec.resync()
        self._next_k, self._held = k, None
        self._calibration.clear()
        self._counts.clear()
        self._joining = self._n_sensors is not None
        self.joins += 1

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
