"""Property: random frames at the decoder. Nothing invalid is returned; only FrameError escapes."""

import can
import cantools
import pytest
from can_strategies import PLANTS, signal_values
from hypothesis import given, settings
from hypothesis import strategies as st

from afc_hil.can.codec import PlantCodec
from afc_hil.can.dbc import dbc_path
from afc_hil.can.errors import REASONS, FrameError


def crc8_bitwise(data: bytes) -> int:
    reg = 0xFF
    for byte in data:
        reg ^= byte
        for _ in range(8):
            reg = ((reg << 1) ^ 0x2F) & 0xFF if reg & 0x80 else (reg << 1) & 0xFF
    return reg ^ 0xFF


class Oracle:
    """What a valid frame is, from cantools and the contract, independent of the codec."""

    def __init__(self, db: cantools.database.Database, node: str) -> None:
        self.db = db
        self.rx = {m.frame_id: m for m in db.messages if any(node in s.receivers for s in m.signals)}
        #: per frame id: [last accepted, adopted, remembered] counters (the alive value, or a Command's tick)
        self.counters: dict[int, list[int | None]] = {}

    def valid(self, msg: can.Message) -> dict | None:
        """The frame's values if it is valid (alive rule applied), else None."""
        message = self.rx.get(msg.arbitration_id)
        if message is None or msg.is_extended_id or msg.is_remote_frame or len(msg.data) != message.length:
            return None
        data = bytes(msg.data)
        if crc8_bitwise(data[:-1]) != data[-1]:
            return None
        values = message.decode(data, decode_choices=False, scaling=False)
        in_range = all(s.minimum <= values[s.name] <= s.maximum for s in message.signals)
        if not in_range or message.encode(values, strict=True) != data:  # unused bits set
            return None
        return self._alive_ok(msg.arbitration_id, values)

    def _alive_ok(self, frame_id: int, values: dict) -> dict | None:
        """The contract (docs/rig.md): a Command's alive must be its tick mod 16, and its tick is
        then the counter (mod 256; else the alive value, mod 16). Steps 1..3 ahead of the last
        accepted or of the adopted counter pass; a repeat of either changes nothing; any other
        value is remembered, and the one right after a remembered value is adopted (that frame
        still rejected)."""
        if "tick" in values and values["alive"] != values["tick"] % 16:
            return None
        counter, modulus = (values["tick"], 256) if "tick" in values else (values["alive"], 16)
        last, adopted, remembered = self.counters.setdefault(frame_id, [None, None, None])
        ahead = [r is not None and 1 <= (counter - r) % modulus <= 3 for r in (last, adopted)]
        if last is None or ahead[0] or (ahead[1] and counter != last):
            self.counters[frame_id] = [counter, None, None]
            return {k: v for k, v in values.items() if k != "crc"}
        if counter not in (last, adopted):
            if remembered is not None and counter == (remembered + 1) % modulus:
                self.counters[frame_id] = [last, counter, None]
            else:
                self.counters[frame_id] = [last, adopted, counter]
        return None


def valid_frames(sender: PlantCodec, receiver_node: str) -> st.SearchStrategy[can.Message]:
    """Frames the sender encodes (so they are valid), for the frames the receiver gets."""
    messages = [m for m in sender.database.messages if receiver_node not in m.senders]
    return st.sampled_from(messages).flatmap(
        lambda m: signal_values(m, skip=("alive", "crc")).map(lambda v, m=m: sender.encode(m.name, v))
    )


def flipped(msg: can.Message, index: int, mask: int) -> can.Message:
    data = bytearray(msg.data)
    data[index % len(data)] ^= mask
    return can.Message(arbitration_id=msg.arbitration_id, is_extended_id=False, data=data)


def resealed(frame_id: int, length: int, payload: bytes) -> can.Message:
    """A frame of a DBC id and length with random payload bits and a correct CRC."""
    payload = payload[: length - 1].ljust(length - 1, b"\0")
    return can.Message(arbitration_id=frame_id, is_extended_id=False, data=payload + bytes([crc8_bitwise(payload)]))


def frames(sender, receiver_node):
    ids = st.one_of(st.sampled_from([0x080, 0x100, 0x200, 0x700, 0x701]), st.integers(0, 0x7FF))
    random_frame = st.builds(
        lambda i, d, ext, rtr: can.Message(arbitration_id=i, data=d, is_extended_id=ext)
        if not rtr
        else can.Message(arbitration_id=i, is_extended_id=ext, is_remote_frame=True, dlc=len(d)),
        ids, st.binary(max_size=8), st.booleans(), st.booleans(),
    )
    valid = valid_frames(sender, receiver_node)
    corrupted = st.builds(flipped, valid, st.integers(0, 7), st.integers(1, 255))
    sealed = st.sampled_from(sender.database.messages).flatmap(
        lambda m: st.builds(resealed, st.just(m.frame_id), st.just(m.length), st.binary(min_size=7, max_size=7))
    )
    return st.lists(st.one_of(random_frame, valid, corrupted, sealed), min_size=1, max_size=40)


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("receiver_node", ["RIG", "CONTROLLER"])
@settings(max_examples=60, deadline=None)
@given(data=st.data())
def test_random_frames_never_decode_as_valid_when_they_are_not(plant, receiver_node, data):
    sender = PlantCodec(dbc_path(plant))
    receiver = PlantCodec(dbc_path(plant), receiver_node)
    oracle = Oracle(sender.database, receiver_node)
    sequence = data.draw(frames(sender, receiver_node))
    rejected = 0
    for msg in sequence:
        expected = oracle.valid(msg)
        try:
            name, values = receiver.decode(msg)
        except FrameError as err:
            assert err.reason in REASONS
            assert expected is None, f"valid frame {msg} rejected: {err}"
            rejected += 1
            continue
        assert expected is not None, f"invalid frame {msg} decoded as {name} {values}"
        assert values == expected and name == oracle.rx[msg.arbitration_id].name
    assert receiver.rejected_total == rejected
