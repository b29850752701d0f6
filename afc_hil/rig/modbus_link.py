"""The tank's link over Modbus TCP: the rig serves its registers, the controller is a client.

:class:`ModbusRigLink` (a :class:`~afc_hil.rig.link.RigLink`) runs a pymodbus TCP server on
its own thread, bound to a loopback address only (127.0.0.1; port 0 picks a free port, read
it from :attr:`ModbusRigLink.port`). :class:`ModbusControllerLink` (a
:class:`~afc_hil.rig.link.ControllerLink`) is a synchronous pymodbus client. Both are
registered in :data:`afc_hil.rig.link.LINKS` as ``"modbus"`` (importing this module
registers them).

Register map (one device; any unit id). The addresses are those of the tank, one sensor
(``n_sensors = 1``); with n sensors the readings take registers 0..n-1 and every input
register after them moves up by n - 1 (:class:`~afc_hil.rig.modbus_registers.InputMap`).

================  =======  ==============================================================
Table             Address  Content
================  =======  ==============================================================
holding (rw)      0        pump command: the DAC code, unsigned, 0 .. 2**dac_bits - 1
holding (rw)      1        the tick the command answers: k mod 2**16
holding (rw)      2        re-arm flag: 0 or 1 (1 leaves the watchdog's safe state)
input (ro)        0        level ADC code: the raw reading (12 bit)
input (ro)        1        tick of that reading: k mod 2**16
input (ro)        2        rig mode: 0 run, 1 safe, 2 halted
input (ro)        3        watchdog tripped: 0 or 1
input (ro)        4        fault code
input (ro)        5        tick overruns so far (saturates at 65535)
input (ro)        6        rejected writes so far (saturates at 65535)
input (ro)        7        measurement valid: 0 until the rig's first measurement
input (ro)        8        calibration valid: 0 until the rig sends its calibration
input (ro)        9        floats in sensor 0's calibration (0 .. 4; the ADC's is 0)
input (ro)        10..25   sensor 0's calibration floats: 4 slots of 4 registers, each a
                           float64's IEEE 754 bytes as big-endian words (most significant
                           word first), unused slots 0
================  =======  ==============================================================

Writes. A command is *one* function-16 write (``write_registers``) of holding registers 0..2;
it is checked whole and then applied whole, or refused whole with a Modbus exception
response and no effect: ``ILLEGAL_DATA_VALUE`` (3) for a DAC code above 2**dac_bits - 1 or a
re-arm flag other than 0/1; ``ILLEGAL_DATA_ADDRESS`` (2) for a write to an undefined register,
a part of the block, or any other write function (6, 22, 23) and for coils and discrete
inputs (the tank has none). Every exception response to a write function counts in
:attr:`ModbusRigLink.rejected`. Reading the holding registers returns the last accepted
command.

Threads. The server's thread answers requests; the rig's real-time thread never waits for
it. ``send_*`` build a new immutable register image under a lock held only by the senders
(microseconds, a few list operations) and publish it by one reference assignment; the server
copies the current image into its input registers when a read arrives, so one read always
returns one consistent image (a reading and its own tick). Accepted commands go through a
``collections.deque`` (thread-safe append/popleft), stamped ``time.monotonic_ns()`` when the
server handles the write.

Beyond the protocols, both ends have what the rig and controller nodes use of the CAN link:
``tick_modulus`` (65536: :attr:`ReceivedCommand.tick` is k mod 2**16), ``take_frames()``
(:mod:`afc_hil.rig.modbus_frames`); the rig ``wait_command(timeout_s)`` (block for a command,
lockstep) and ``wait_peer(timeout_s)`` (block until a client has connected); the controller
``status`` (the rig's last status as a dict with the CAN Status signals' names).

Polling. Modbus has no push: the controller reads input registers 0..7 (one request) every
``poll_interval_s`` until the tick register changes, so a new measurement waits at most one
interval plus a round trip (a read took about 0.27 ms median on this machine's loopback). Each
read costs the rig's process work on its server thread, which competes with the real-time
thread for the GIL: measured with the controller in its own process, about 9 % of a core at
1 ms (the default) and 6 % at 2 ms, on a loaded two-core machine. 1 ms is 0.4 % of the tank's
0.25 s period; 2 ms saves a third of that load for up to 1 ms more latency.
"""

from __future__ import annotations

import socket
import threading
import time
from collections import deque
from collections.abc import Iterable, Sequence

from pymodbus.client import ModbusTcpClient
from pymodbus.constants import ExcCodes
from pymodbus.exceptions import ModbusException
from pymodbus.simulator import DataType, SimData, SimDevice

from afc_hil.rig.link import LINKS, LinkError, ReceivedCommand, RigStatus
from afc_hil.rig.modbus_frames import Frame, FrameLog, WriteJournal, refusal_name
from afc_hil.rig.modbus_registers import (
    BIT_FUNCTIONS,
    HOLDING_COUNT,
    HR_CODE,
    HR_REARM,
    HR_TICK,
    TICK_MODULUS,
    InputMap,
    calibration_from_words,
    calibration_words,
    check_command_write,
    check_u16,
    dac_max,
    saturate_u16,
    unwrap_tick,
)
from afc_hil.rig.modbus_server import ModbusServerThread, check_loopback

#: The function code of "read input registers".
READ_INPUT_REGISTERS = 4
#: Accepted commands kept until the rig polls (the oldest go first when it never does).
COMMAND_QUEUE = 64
#: The loopback address both ends use by default.
LOOPBACK = "127.0.0.1"


class InputImage:
    """The rig's input registers as one immutable tuple, replaced whole on every update.

    Parameters
    ----------
    size : int
        Number of input registers.
    """

    def __init__(self, size: int) -> None:
        self.registers: tuple[int, ...] = (0,) * size
        self._writers = threading.Lock()

    def update(self, changes: Iterable[tuple[int, Sequence[int]]]) -> None:
        """Write each ``(address, words)`` into a copy and publish it in one assignment."""
        with self._writers:
            registers = list(self.registers)
            for address, words in changes:
                registers[address : address + len(words)] = words
            self.registers = tuple(registers)


class ModbusRigLink:
    """The rig's end: a Modbus TCP server holding the tank's registers (module docstring).

    Parameters
    ----------
    host : str
        Loopback address to bind (127.0.0.1; anything not loopback is refused).
    port : int
        TCP port; 0 picks a free port (:attr:`port` says which).
    dac_bits : int
        Bits of the pump's DAC: a command code must lie in 0 .. 2**dac_bits - 1.
    n_sensors : int
        Raw readings per measurement (the tank: 1, the level ADC).

    Raises
    ------
    LinkError
        When the server cannot listen (naming host:port and the cause).
    """

    #: :attr:`ReceivedCommand.tick` is k modulo this.
    tick_modulus = TICK_MODULUS

    def __init__(self, *, host: str = LOOPBACK, port: int = 0, dac_bits: int = 12, n_sensors: int = 1) -> None:
        self.map = InputMap(n_sensors)
        self.code_max = dac_max(dac_bits)
        self._image = InputImage(self.map.size)
        self._commands: deque[ReceivedCommand] = deque(maxlen=COMMAND_QUEUE)
        self._command_arrived = threading.Event()
        self._peers = 0
        self._peer_joined = threading.Event()
        self._frames = FrameLog()
        self._journal = WriteJournal(self._frames)
        self._server = ModbusServerThread(self._device(), host, port, self._journal, self._count_peers)

    @property
    def host(self) -> str:
        """The address the server's socket is bound to."""
        return self._server.address[0]

    @property
    def port(self) -> int:
        """The port the server listens on (the chosen one when constructed with port 0)."""
        return self._server.address[1]

    @property
    def rejected(self) -> int:
        """Writes answered with an exception response so far."""
        return self._journal.rejected

    def _device(self) -> SimDevice:
        def bits() -> list[SimData]:
            return [SimData(0, values=False, datatype=DataType.BITS)]

        holding = [SimData(0, count=HOLDING_COUNT, values=0, datatype=DataType.REGISTERS)]
        inputs = [SimData(0, count=self.map.size, values=0, datatype=DataType.REGISTERS)]
        return SimDevice(0, simdata=(bits(), bits(), holding, inputs), action=self._on_access)

    async def _on_access(
        self,
        function_code: int,
        _start_address: int,
        address: int,
        _count: int,
        registers: list[int],
        values: list[int] | list[bool] | None,
    ) -> ExcCodes | None:
        """pymodbus' hook before every access (server thread): refresh the input registers
        for a read, check a write and queue it as a command when valid."""
        if function_code in BIT_FUNCTIONS:
            return ExcCodes.ILLEGAL_ADDRESS
        if function_code == READ_INPUT_REGISTERS:
            image = self._image.registers
            registers[: len(image)] = image
            return None
        if values is None:
            return None
        refusal = check_command_write(function_code, address, values, self.code_max)
        if refusal is None:
            self._commands.append(
                ReceivedCommand(
                    tick=values[HR_TICK],
                    value=values[HR_CODE],
                    rearm=bool(values[HR_REARM]),
                    received_ns=time.monotonic_ns(),
                )
            )
            self._command_arrived.set()
        return refusal

    def _count_peers(self, connected: bool) -> None:
        """pymodbus' ``trace_connect`` (server thread)."""
        self._peers += 1 if connected else -1
        if connected:
            self._peer_joined.set()

    def _publish(self, name: str, changes: tuple[tuple[int, Sequence[int]], ...]) -> None:
        self._image.update(changes)
        address, words = changes[0]
        self._frames.add("tx", address, words, name)

    def send_measurement(self, k: int, readings: tuple[int, ...]) -> None:
        """Publish tick ``k``'s raw readings (ints 0..65535, sensor order) with k mod 2**16."""
        if len(readings) != self.map.n_sensors:
            raise ValueError(f"modbus link: {len(readings)} readings for {self.map.n_sensors} sensors")
        words = [check_u16(f"reading {i}", r) for i, r in enumerate(readings)]
        tick = (k % TICK_MODULUS,)
        self._publish("Measurement", ((0, [*words, *tick]), (self.map.measurement_valid, (1,))))

    def send_calibration(self, calibration: tuple[tuple[float, ...], ...]) -> None:
        """Publish the per-sensor calibration floats and set the calibration valid flag."""
        words = calibration_words(calibration, self.map.n_sensors)
        self._publish("Calibration", ((self.map.calibration_counts, words), (self.map.calibration_valid, (1,))))

    def send_status(self, status: RigStatus) -> None:
        """Publish mode, watchdog, fault and the (saturating) overrun and rejected counters."""
        words = (
            check_u16("mode", status.mode),
            int(bool(status.watchdog_tripped)),
            check_u16("fault", status.fault),
            saturate_u16(status.overruns),
            saturate_u16(status.rejected),
        )
        self._publish("Status", ((self.map.mode, words),))

    def poll_commands(self) -> list[ReceivedCommand]:
        """The commands accepted since the last call, oldest first."""
        out = []
        while self._commands:
            out.append(self._commands.popleft())
        return out

    def wait_command(self, timeout_s: float) -> list[ReceivedCommand]:
        """Like :meth:`poll_commands`, but block up to ``timeout_s`` for one when none has come."""
        if got := self.poll_commands():
            return got
        self._command_arrived.clear()
        if got := self.poll_commands():  # one that came before the clear
            return got
        self._command_arrived.wait(timeout_s)
        return self.poll_commands()

    def wait_peer(self, timeout_s: float) -> None:
        """Block until a client has connected (at once if one is); LinkError after ``timeout_s``."""
        if not self._peer_joined.wait(timeout_s):
            raise LinkError(f"modbus {self.host}:{self.port}: no controller connected within {timeout_s:g} s")

    @property
    def peers(self) -> int:
        """Clients connected now."""
        return self._peers

    def take_frames(self) -> list[Frame]:
        """What was published and written since the last call (:mod:`afc_hil.rig.modbus_frames`)."""
        return self._frames.take()

    def close(self) -> None:
        """Stop the server (client connections are closed); idempotent."""
        self._server.close()

    def __enter__(self) -> ModbusRigLink:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()


def connect_failure_cause(host: str, port: int, timeout_s: float) -> str:
    """Why ``host:port`` does not accept a TCP connection, found by trying it (pymodbus only
    logs it)."""
    try:
        socket.create_connection((host, port), timeout=timeout_s).close()
    except OSError as exc:
        return str(exc) or type(exc).__name__
    return "pymodbus could not connect (the server accepted when tried again)"


class ModbusControllerLink:
    """The controller's end: a synchronous Modbus TCP client of the rig (module docstring).

    Parameters
    ----------
    host : str
        The rig's loopback address.
    port : int
        The rig's port (:attr:`ModbusRigLink.port`).
    dac_bits : int
        Bits of the pump's DAC (the code sent must fit).
    n_sensors : int
        Raw readings per measurement, as the rig.
    poll_interval_s : float
        Sleep between two reads while waiting for a new tick (module docstring, "Polling").
    request_timeout_s : float
        How long one Modbus request may wait for its response.

    Attributes
    ----------
    last_status : RigStatus or None
        The rig's status as of the last measurement read.
    last_refusal : int or None
        The exception code of the last command the rig refused.

    Raises
    ------
    LinkError
        When the rig's server does not accept the connection (naming host:port and the cause).
    """

    #: Commands carry k modulo this.
    tick_modulus = TICK_MODULUS

    def __init__(
        self,
        *,
        port: int,
        host: str = LOOPBACK,
        dac_bits: int = 12,
        n_sensors: int = 1,
        poll_interval_s: float = 0.001,
        request_timeout_s: float = 1.0,
    ) -> None:
        self.map = InputMap(n_sensors)
        self.code_max = dac_max(dac_bits)
        self.host, self.port = check_loopback(host), port
        self.poll_interval_s = poll_interval_s
        self.last_status: RigStatus | None = None
        self.last_refusal: int | None = None
        self._last_k: int | None = None
        self._rejected = 0
        self._frames = FrameLog()
        self._client = ModbusTcpClient(host, port=port, timeout=request_timeout_s, retries=0)
        if not self._client.connect():
            cause = connect_failure_cause(host, port, request_timeout_s)
            raise LinkError(f"modbus {host}:{port}: cannot connect: {cause}")

    @property
    def rejected(self) -> int:
        """Commands the rig answered with an exception response."""
        return self._rejected

    @property
    def status(self) -> dict[str, int]:
        """The rig's last status under the CAN Status signals' names (empty before the first)."""
        s = self.last_status
        if s is None:
            return {}
        return dict(mode=s.mode, watchdog=int(s.watchdog_tripped), fault=s.fault, overruns=s.overruns,
                    rejected_frames=s.rejected)

    def take_frames(self) -> list[Frame]:
        """The commands written and the new measurements read since the last call."""
        return self._frames.take()

    def _read_inputs(self, address: int, count: int) -> list[int]:
        try:
            response = self._client.read_input_registers(address, count=count)
        except (ModbusException, OSError) as exc:
            raise LinkError(f"modbus {self.host}:{self.port}: reading input registers failed: {exc}") from None
        if response.isError():
            raise LinkError(
                f"modbus {self.host}:{self.port}: read of input registers {address}..{address + count - 1} "
                f"refused (exception code {response.exception_code})"
            )
        return response.registers

    def _status(self, registers: Sequence[int]) -> RigStatus:
        m = self.map
        return RigStatus(
            mode=registers[m.mode],
            watchdog_tripped=bool(registers[m.watchdog]),
            fault=registers[m.fault],
            overruns=registers[m.overruns],
            rejected=registers[m.rejected],
        )

    def receive_measurement(self, timeout_s: float) -> tuple[int, tuple[int, ...]] | None:
        """The next tick's ``(k, readings)``, k unwrapped from its 16 bits, or None after ``timeout_s``."""
        deadline = time.monotonic() + timeout_s
        m = self.map
        while True:
            registers = self._read_inputs(0, m.measurement_count)
            self.last_status = self._status(registers)
            tick = registers[m.tick]
            fresh = self._last_k is None or tick != self._last_k % TICK_MODULUS
            if registers[m.measurement_valid] and fresh:
                self._frames.add("rx", 0, registers, "Measurement")
                self._last_k = unwrap_tick(self._last_k, tick)
                return self._last_k, tuple(registers[: m.n_sensors])
            if time.monotonic() >= deadline:
                return None
            time.sleep(self.poll_interval_s)

    def receive_calibration(self, n_sensors: int, timeout_s: float) -> tuple[tuple[float, ...], ...]:
        """The rig's calibration (bit-exact floats) once it is valid; LinkError after ``timeout_s``."""
        if n_sensors != self.map.n_sensors:
            raise ValueError(
                f"modbus link: asked for {n_sensors} sensors' calibration, the link carries {self.map.n_sensors}"
            )
        deadline = time.monotonic() + timeout_s
        while True:
            registers = self._read_inputs(self.map.calibration_valid, self.map.calibration_count)
            if registers[0]:
                return calibration_from_words(registers[1:], n_sensors)
            if time.monotonic() >= deadline:
                raise LinkError(f"modbus {self.host}:{self.port}: no calibration within {timeout_s} s")
            time.sleep(self.poll_interval_s)

    def send_command(self, k: int, value: int, rearm: bool) -> None:
        """Write tick ``k``'s DAC code and re-arm flag (holding registers 0..2, one request).

        A code outside 0 .. 2**dac_bits - 1 is a ValueError here; a command the rig refuses
        anyway (an exception response) is counted in :attr:`rejected`, never raised.
        """
        check_u16("command code", value)
        if value > self.code_max:
            raise ValueError(f"modbus link: command code {value} exceeds the DAC's {self.code_max}")
        words = [value, k % TICK_MODULUS, int(bool(rearm))]
        try:
            response = self._client.write_registers(HR_CODE, words)
        except (ModbusException, OSError) as exc:
            raise LinkError(f"modbus {self.host}:{self.port}: writing the command failed: {exc}") from None
        if response.isError():
            self._rejected += 1
            self.last_refusal = response.exception_code
        self._frames.add("tx", HR_CODE, words, refusal_name(response.exception_code) if response.isError() else "Command")

    def close(self) -> None:
        """Close the connection; idempotent."""
        self._client.close()

    def __enter__(self) -> ModbusControllerLink:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()


@LINKS.register("modbus")
class ModbusTransport:
    """The ``modbus`` transport: ``rig(host=, port=, dac_bits=, n_sensors=)`` and
    ``controller(port=, host=, dac_bits=, n_sensors=)`` build the two ends."""

    rig = ModbusRigLink
    controller = ModbusControllerLink

    @classmethod
    def open(cls, role: str, spec, loop, plant: str) -> "ModbusRigLink | ModbusControllerLink":
        """The ``role``'s end for a run: the actuator's DAC gives the command's bits."""
        end = cls.rig if role == "rig" else cls.controller
        return end(host=LOOPBACK, port=spec.port, dac_bits=loop.actuator.instruments[0].bits,
                   n_sensors=len(loop.sensors))
