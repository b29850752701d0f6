"""What crossed the Modbus link, as the nodes' sessions record frames: ``(monotonic ns,
"tx" | "rx", register address, data as hex, what it was)``, the shape the CAN link gives
(``afc_hil.rig.can_link``), so that ``take_frames()`` feeds the same session channels.

On the rig: every block it publishes (``tx``: ``Measurement``, ``Status``, ``Calibration``, the
address of the block's first register and its words) and every write a client made (``rx``:
``Command``, or ``rejected: <exception>`` with the refused words). Reads are not recorded (the
controller polls about a thousand times a second). On the controller: each command written
(``tx``) and each measurement read that brought a new tick (``rx``).
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Sequence

from pymodbus.constants import ExcCodes
from pymodbus.pdu import ModbusPDU

from afc_hil.rig.modbus_registers import WRITE_FUNCTIONS

#: One recorded transfer: (ns, direction, address, hex data, decode result).
Frame = tuple[int, str, int, str, str]
#: Frames kept between two ``take`` calls (the oldest go first when nobody takes them).
FRAME_QUEUE = 1024


def words_hex(words: Sequence[int | bool]) -> str:
    """Registers as big-endian hex, four digits each (coils as 0000/0001)."""
    return "".join(f"{int(w):04x}" for w in words)


def refusal_name(code: int) -> str:
    """``rejected: illegal_value`` for exception code 3, and so on."""
    try:
        return f"rejected: {ExcCodes(code).name.lower()}"
    except ValueError:
        return f"rejected: exception {code}"


class FrameLog:
    """Frames of one link end, appended from any thread, taken by the node's thread."""

    def __init__(self) -> None:
        self._frames: deque[Frame] = deque(maxlen=FRAME_QUEUE)

    def add(self, direction: str, address: int, words: Sequence[int | bool], what: str) -> None:
        self._frames.append((time.monotonic_ns(), direction, address, words_hex(words), what))

    def take(self) -> list[Frame]:
        """The frames since the last call, oldest first."""
        out = []
        while self._frames:
            out.append(self._frames.popleft())
        return out


class WriteJournal:
    """The server's ``trace_pdu``: records each write request with its outcome in a
    :class:`FrameLog` and counts the refused ones (an exception response to a write function,
    whoever refused it: the rig's check or pymodbus' own address and count checks)."""

    def __init__(self, log: FrameLog) -> None:
        self.log = log
        self.rejected = 0
        self._pending: dict[int, tuple[int, Sequence[int | bool]]] = {}

    def __call__(self, sending: bool, pdu: ModbusPDU) -> ModbusPDU:
        function = pdu.function_code & 0x7F
        if function not in WRITE_FUNCTIONS:
            return pdu
        if not sending:
            self._pending[pdu.transaction_id] = (pdu.address, pdu.registers or pdu.bits)
            return pdu
        address, words = self._pending.pop(pdu.transaction_id, (getattr(pdu, "address", 0), ()))
        if pdu.isError():
            self.rejected += 1
            self.log.add("rx", address, words, refusal_name(pdu.exception_code))
        else:
            self.log.add("rx", address, words, "Command")
        return pdu
