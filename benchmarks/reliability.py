"""The bench's own reliability, measured (issue 11): each figure from a real run; prints JSON.

    .venv/bin/python benchmarks/reliability.py [--frames 1000000] [--transport-frames 2000]
        [--forged-frames 100000] [--kills 20] [--hil-kills 20] [--restarts 10] [--files 1000] [--seed 1]
        [--only fuzz,kills,restarts,files,sigint]

Fields (targets in brackets):

* ``fuzzed_frames``, ``fuzzed_frames_applied``, ``decoder_crashes`` [10⁶, 0, 0]: frames sent at
  the rig's decoder (the rig node's :class:`~afc_hil.can.codec.PlantCodec`, node ``RIG``), in
  process, interleaved with the valid commands of a running controller: valid ``Command``
  frames with one field broken (bits flipped, a byte replaced, the length, the id, the frame
  flags; three bits flipped, within CRC-8/AUTOSAR's Hamming distance of 4; another tick,
  unused bits set or a stale alive counter *with the CRC made right again*; a replay), and random frames (random id, length, payload; half of them on the
  ``Command`` id). *Applied*: accepted by the codec as a ``Command`` answering the current
  tick, which is what the rig would apply; *decoded* (also given): accepted at all. A crash is
  any exception other than the codec's ``FrameError``. ``fuzz_outcomes_by_kind``: each kind's
  rejection reasons, ``decoded`` and ``applied``; ``valid_commands_rejected``: the genuine
  commands among them that the decoder rejected (a fuzzed frame before one moved its state).
  ``transport_*``: a smaller number of the mutated frames sent over a real slcan pty to the
  rig's adapter and link.
* ``forged_*`` (no target): the same, with frames that are not broken but forged, well-formed
  frames of another sender with every field consistent (another tick with its alive counter,
  or another command value with the genuine tick and alive, the CRC right); what the counter
  rule can and cannot tell from the real sender's frames (docs/rig.md, "The alive counter").
* ``controller_kills``, ``safe_within_3_ticks`` [20, 20]: ``afc-hil hil`` in real time, the
  controller node SIGKILLed at a random time; from the rig's session, the tick the safe state
  began minus the last tick with a valid command.
* ``controller_restarts``, ``restart_safe_within_3_ticks``, ``rejoined``, ``rejoin_s_max``
  [10, 10, 10, -]: ``afc-hil hil --rearm`` in real time with a ``controller_restart`` at a random
  time and down time (docs/faults.md): the rig safe within 3 ticks of the kill's tick (the
  ``/faults`` start), the new controller's commands applied again after the ``end`` (the rig's
  mode run with a command), ``rejoin_time_s`` (the new process's start-up and join) at most.
* ``hil_kills``, ``sessions_readable``, ``max_lost_s`` [20, 20, ≤ 1 s]: ``afc-hil hil`` itself
  SIGKILLed at a random time; both node sessions read back; lost: the kill's time minus the
  rig's last recorded tick (its ``woke_ns``, the same monotonic clock).
* the mutated experiment files' fields, from ``benchmarks/reliability_files.py``'s
  ``malformed_experiment_files`` (null with a reason if that file is missing);
* ``sigint_stop_s``, ``partial_files`` [≤ 2 s, 0]: Ctrl-C (SIGINT to the process group, as a
  terminal sends it) in ``reproduce``, ``sweep`` and ``hil``: the slowest exit, and the files
  left temp-named or unreadable in their output folders.

The generators are functions the CI tests (tests/reliability/) call with a fixed seed and small
counts; they never assert wall-clock times.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from process_tree import children, ctrl_c_as_in_a_terminal, group, wait_until  # noqa: E402  (benchmarks/, the script's folder)

EXPERIMENTS = ROOT / "experiments"
#: The experiment of the rig runs: the pendulum's known-parameter indirect AFC (tests/rig).
RIG_EXPERIMENT = EXPERIMENTS / "p97_rip_iafc_known.toml"
PLANT = "RotaryPendulum"
WATCHDOG_TICKS = 3


# --- the decoder, fuzzed --------------------------------------------------------------------------
@dataclass
class FuzzCounts:
    """What the fuzzed frames did at the rig's decoder."""

    frames: int = 0
    applied: int = 0
    decoded: int = 0
    crashes: int = 0
    valid_sent: int = 0
    valid_rejected: int = 0
    kinds: Counter = None
    reasons: Counter = None
    #: kind -> Counter of its outcomes (a rejection's reason, ``decoded``, ``applied``)
    by_kind: dict = None
    crash_examples: list = None

    def __post_init__(self) -> None:
        self.kinds, self.reasons, self.by_kind, self.crash_examples = Counter(), Counter(), {}, []


class FrameFuzzer:
    """Frames for the rig's decoder: mutations of a valid ``Command`` and random frames.

    Parameters
    ----------
    rng : random.Random
    command_id : int
        The ``Command`` frame's id; ``length`` its data length; ``other_ids`` the DBC's other ids.
    """

    def __init__(self, rng: random.Random, command_id: int, length: int, other_ids: tuple[int, ...],
                 layout) -> None:
        self.rng, self.command_id, self.length, self.other_ids, self.layout = rng, command_id, length, other_ids, layout
        self.kinds = (self.bit_flips, self.three_bit_flips, self.byte_replaced, self.length_changed, self.id_changed, self.flags_set,
                      self.tick_wrong, self.unused_bits, self.alive_wrong, self.replay, self.random_frame)
        #: Not broken but forged: every field consistent with every other, the CRC right (a
        #: well-formed frame of another sender); measured apart (``forged_*``), not in the fuzz.
        self.forged_kinds = (self.tick_and_alive_moved, self.payload_resealed)
        self.history: list[bytes] = []

    def mutate(self, valid):
        """One fuzzed frame (kind, can.Message) derived from the valid message ``valid``, never equal to it."""
        kind = self.rng.choice(self.kinds)
        return kind.__name__, kind(valid)

    def forge(self, valid):
        """One forged frame (kind, can.Message) derived from ``valid``, never equal to it."""
        kind = self.rng.choice(self.forged_kinds)
        return kind.__name__, kind(valid)

    # each kind: a can.Message
    def _msg(self, data, arbitration_id=None, **flags):
        import can

        is_fd = flags.pop("is_fd", False) or len(data) > 8
        return can.Message(arbitration_id=self.command_id if arbitration_id is None else arbitration_id,
                           data=bytes(data), is_extended_id=flags.pop("is_extended_id", False), is_fd=is_fd,
                           check=False, **flags)

    def bit_flips(self, valid, n_bits: int | None = None):
        """1 or 2 bits flipped: within the CRC-8's Hamming distance (4 at this length), always caught."""
        data = bytearray(valid.data)
        for bit in self.rng.sample(range(8 * len(data)), n_bits or self.rng.randint(1, 2)):
            data[bit // 8] ^= 1 << (bit % 8)
        return self._msg(data)

    def three_bit_flips(self, valid):
        """3 bits flipped: CRC-8/AUTOSAR catches every one at this length (Hamming distance 4)."""
        return self.bit_flips(valid, 3)

    def byte_replaced(self, valid):
        data = bytearray(valid.data)
        i = self.rng.randrange(len(data))
        data[i] = (data[i] + self.rng.randint(1, 255)) % 256
        return self._msg(data)

    def length_changed(self, valid):
        n = self.rng.choice([k for k in (*range(0, 9), 12, 16, 20, 24, 32, 48, 64) if k != len(valid.data)])
        data = (bytes(valid.data) + bytes(self.rng.getrandbits(8) for _ in range(64)))[:n]
        return self._msg(data)

    def id_changed(self, valid):
        choices = [i for i in (*self.other_ids, self.command_id ^ (1 << self.rng.randrange(11)),
                               self.rng.randrange(0x800)) if i != self.command_id]
        return self._msg(valid.data, arbitration_id=self.rng.choice(choices))

    def flags_set(self, valid):
        flag = self.rng.choice(("is_extended_id", "is_remote_frame", "is_error_frame", "is_fd"))
        return self._msg(valid.data, **{flag: True})

    def _with_crc(self, payload_word: int):
        from afc_hil.can.crc import frame_crc

        payload = payload_word.to_bytes(self.length - 1, "little")
        return self._msg(payload + bytes((frame_crc(payload),)))

    def _word(self, valid) -> int:
        return int.from_bytes(bytes(valid.data[:-1]), "little")

    def _field(self, name: str):
        return next(f for f in self.layout.fields if f.name == name)

    def tick_wrong(self, valid):
        """The Command's tick (its full 8 bits: none is out of range) set to another tick, CRC right."""
        f = self._field("tick")
        tick = (self._word(valid) >> f.start) & f.mask
        wrong = self.rng.choice([t for t in range(f.maximum + 1) if t != tick])
        return self._with_crc(self._word(valid) & ~(f.mask << f.start) | (wrong << f.start))

    def unused_bits(self, valid):
        bits = [b for b in range(8 * (self.length - 1)) if self.layout.unused_mask >> b & 1]
        word = self._word(valid)
        for bit in self.rng.sample(bits, self.rng.randint(1, len(bits))):
            word |= 1 << bit
        return self._with_crc(word)

    def alive_wrong(self, valid):
        f = self._field("alive")
        alive = (self._word(valid) >> f.start) & f.mask
        wrong = self.rng.choice([a for a in range(16) if a != alive])
        return self._with_crc(self._word(valid) & ~(f.mask << f.start) | (wrong << f.start))

    def tick_and_alive_moved(self, valid):
        """Two fields broken consistently: another tick, and the alive counter its tick mod 16, CRC right."""
        f, a = self._field("tick"), self._field("alive")
        word = self._word(valid)
        tick = (word >> f.start) & f.mask
        wrong = self.rng.choice([t for t in range(f.maximum + 1) if t != tick])
        word = word & ~(f.mask << f.start) & ~(a.mask << a.start) | (wrong << f.start) | ((wrong % 16) << a.start)
        return self._with_crc(word)

    def payload_resealed(self, valid):
        """The command's value changed, tick and alive those of the genuine frame, CRC right: a masquerade."""
        f = self._field("dac_code")
        word = self._word(valid)
        value = (word >> f.start) & f.mask
        wrong = (value + self.rng.randint(1, f.mask)) & f.mask
        return self._with_crc(word & ~(f.mask << f.start) | (wrong << f.start))

    def replay(self, valid):
        old = [h for h in self.history[-64:] if h != bytes(valid.data)]
        return self._msg(self.rng.choice(old)) if old else self.bit_flips(valid)

    def random_frame(self, valid):
        n = self.rng.randint(0, 8)
        arbitration_id = self.command_id if self.rng.random() < 0.5 else self.rng.randrange(0x800)
        data = bytes(self.rng.getrandbits(8) for _ in range(n))
        if arbitration_id == self.command_id and data == bytes(valid.data):
            data = bytes((data[0] ^ 1,)) + data[1:]
        return self._msg(data, arbitration_id=arbitration_id)


def _codecs(plant: str = PLANT):
    from afc_hil.can.codec import PlantCodec
    from afc_hil.profiles import profile

    dbc = profile(plant).bus_frames
    return PlantCodec(dbc, node="RIG"), PlantCodec(dbc, node="CONTROLLER")


def fuzz_decoder(n_frames: int, seed: int, plant: str = PLANT, per_tick: int = 4, forged: bool = False) -> FuzzCounts:
    """Send ``n_frames`` fuzzed frames at the rig's decoder, in process, ``per_tick`` of them
    around each valid command of a controller running through the ticks (before or after it);
    with ``forged``, the forged kinds (:meth:`FrameFuzzer.forge`) instead of the mutations."""
    from afc_hil.can.errors import FrameError

    rig, controller = _codecs(plant)
    layout = controller.layouts["Command"]
    fuzzer = FrameFuzzer(random.Random(seed), layout.frame_id, layout.length,
                         tuple(lay.frame_id for lay in rig.layouts.values() if lay.name != "Command"), layout)
    rng = random.Random(seed + 1)
    counts = FuzzCounts()
    k = 0
    while counts.frames < n_frames:
        tick = k % 256  # the Command's 8-bit tick
        valid = controller.encode("Command", dict(dac_code=rng.randrange(65536), tick=tick, rearm=0))
        make = fuzzer.forge if forged else fuzzer.mutate
        fuzzed = [make(valid) for _ in range(min(per_tick, n_frames - counts.frames))]
        split = rng.randint(0, len(fuzzed))
        for kind, msg in fuzzed[:split]:
            _offer(rig, msg, kind, tick, counts, FrameError)
        counts.valid_sent += 1
        try:
            rig.decode(valid)
        except FrameError:
            counts.valid_rejected += 1  # a fuzzed frame before it moved the alive reference on
        for kind, msg in fuzzed[split:]:
            _offer(rig, msg, kind, tick, counts, FrameError)
        fuzzer.history.append(bytes(valid.data))
        del fuzzer.history[:-64]
        k += 1
    return counts


def _offer(rig, msg, kind: str, tick: int, counts: FuzzCounts, frame_error) -> None:
    counts.frames += 1
    counts.kinds[kind] += 1
    outcomes = counts.by_kind.setdefault(kind, Counter())
    try:
        name, values = rig.decode(msg)
    except frame_error as exc:
        counts.reasons[exc.reason] += 1
        outcomes[exc.reason] += 1
        return
    except Exception as exc:  # the decoder itself failed
        counts.crashes += 1
        outcomes["crash"] += 1
        if len(counts.crash_examples) < 5:
            counts.crash_examples.append(f"{kind}: {type(exc).__name__}: {exc}")
        return
    counts.decoded += 1
    counts.reasons[f"decoded:{kind}"] += 1
    applied = name == "Command" and values.get("tick") == tick
    outcomes["applied" if applied else "decoded"] += 1
    if applied:
        counts.applied += 1
        counts.reasons[f"applied:{kind}"] += 1


def fuzz_over_slcan(n_frames: int, seed: int, plant: str = PLANT) -> dict:
    """The mutated frames that a classical CAN bus can carry, sent by python-can's slcan interface
    to the rig's emulated adapter on a pty and taken by the rig's link (its ``poll_commands``)."""
    import can

    from afc_hil.can.transports import BusConfig
    from afc_hil.rig.can_link import CanControllerLink, CanLinks

    rig = CanLinks("slcan").rig(plant, BusConfig())
    host = can.Bus(interface="slcan", channel=rig.bus.slave_path if hasattr(rig.bus, "slave_path") else rig.bus.channel,
                   bitrate=500000, sleep_after_open=0)
    controller = CanControllerLink.__new__(CanControllerLink)  # only its codec, to make valid commands
    _, controller.codec = _codecs(plant)
    layout = controller.codec.layouts["Command"]
    fuzzer = FrameFuzzer(random.Random(seed), layout.frame_id, layout.length,
                         tuple(lay.frame_id for lay in controller.codec.layouts.values() if lay.name != "Command"),
                         layout)
    sent = applied = crashes = unsendable = valid_sent = valid_taken = 0
    try:
        rig.wait_peer(10.0)
        k = 0
        while sent < n_frames:
            tick = k % 256  # the Command's 8-bit tick
            valid = controller.codec.encode("Command", dict(dac_code=k % 65536, tick=tick, rearm=0))
            batch = [fuzzer.mutate(valid)[1] for _ in range(3)] + [valid]
            for msg in batch:
                try:
                    host.send(msg)
                except (can.CanError, ValueError, TypeError):
                    unsendable += msg is not valid
                    continue
                sent += msg is not valid
                valid_sent += msg is valid
            deadline = time.monotonic() + 0.5
            taken = []
            while time.monotonic() < deadline:
                try:
                    taken += rig.poll_commands()
                except Exception:
                    crashes += 1
                    break
                if any(c.value == valid.data[0] | valid.data[1] << 8 for c in taken):
                    break
                time.sleep(0.001)
            for c in taken:
                is_valid = c.value == (valid.data[0] | valid.data[1] << 8) and c.tick == tick
                valid_taken += is_valid
                applied += (not is_valid) and c.tick == tick
            fuzzer.history.append(bytes(valid.data))
            k += 1
    finally:
        host.shutdown()
        rig.close()
    return {"transport": "slcan", "transport_frames": sent, "transport_frames_applied": applied,
            "transport_decoder_crashes": crashes, "transport_frames_unsendable": unsendable,
            "transport_valid_commands_sent": valid_sent, "transport_valid_commands_taken": valid_taken}


def fuzz_fields(n_frames: int, transport_frames: int, seed: int, forged_frames: int = 0) -> dict:
    counts = fuzz_decoder(n_frames, seed)
    fields = {"fuzzed_frames": counts.frames, "fuzzed_frames_applied": counts.applied,
              "decoder_crashes": counts.crashes, "fuzzed_frames_decoded": counts.decoded,
              "fuzz_kinds": dict(counts.kinds), "fuzz_outcomes": dict(counts.reasons),
              "fuzz_outcomes_by_kind": {k: dict(v) for k, v in sorted(counts.by_kind.items())},
              "valid_commands_sent": counts.valid_sent, "valid_commands_rejected": counts.valid_rejected}
    if counts.crash_examples:
        fields["decoder_crash_examples"] = counts.crash_examples
    if forged_frames:
        forged = fuzz_decoder(forged_frames, seed, forged=True)
        fields.update(forged_frames=forged.frames, forged_frames_applied=forged.applied,
                      forged_frames_decoded=forged.decoded, forged_decoder_crashes=forged.crashes,
                      forged_outcomes_by_kind={k: dict(v) for k, v in sorted(forged.by_kind.items())},
                      forged_valid_commands_sent=forged.valid_sent,
                      forged_valid_commands_rejected=forged.valid_rejected)
    if transport_frames:
        try:
            fields.update(fuzz_over_slcan(transport_frames, seed))
        except Exception as exc:
            fields["transport_error"] = f"{type(exc).__name__}: {exc}"
    return fields


# --- processes killed and interrupted -------------------------------------------------------------
def _cli(args: list[str], cwd: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "afc_hil.cli", *args], cwd=cwd, start_new_session=True, preexec_fn=ctrl_c_as_in_a_terminal,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _reap(proc: subprocess.Popen, timeout_s: float = 60.0) -> str:
    """Wait for ``proc`` (SIGKILL its group after ``timeout_s``); its stderr's last line."""
    try:
        _, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        _, err = proc.communicate()
    wait_until(lambda: not group(proc.pid), 10)
    lines = [line for line in (err or "").splitlines() if line.strip()]
    return lines[-1] if lines else ""


def _hil(out: Path, duration_s: float, *extra: str) -> subprocess.Popen:
    return _cli(["hil", str(RIG_EXPERIMENT), "--duration", f"{duration_s:g}", "--out", str(out),
                 "--max-overruns", "1000", *extra], ROOT)


def _running(proc: subprocess.Popen, out: Path, timeout_s: float = 180.0) -> bool:
    """Both nodes ready (the first tick follows half a second later)."""
    return wait_until(lambda: proc.poll() is not None or (out / "nodes" / "controller.ready.json").exists(),
                      timeout_s) and proc.poll() is None


def controller_kill(out: Path, rng: random.Random, duration_s: float = 6.0) -> dict:
    """One real-time ``afc-hil hil`` whose controller node is SIGKILLed at a random time: the
    ticks from the last valid command to the safe state, from the rig's session."""
    import numpy as np

    from afc_hil.sessions.mcap_log import read_session

    proc = _hil(out, duration_s)
    try:
        if not _running(proc, out):
            return {"error": f"hil did not start: {_reap(proc)}"}
        time.sleep(0.5 + rng.uniform(0.5, duration_s - 2.5))
        pids = [pid for pid, cmd in children(proc.pid).items() if " controller " in f" {cmd} "]
        if len(pids) != 1:
            return {"error": f"controller node not found among {children(proc.pid)}"}
        os.kill(pids[0], signal.SIGKILL)
        last_line = _reap(proc)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    rig = read_session(out / "nodes" / "rig.mcap").channel("/rig/actuator")
    arrived, tripped = np.asarray(rig["command_arrived"]), np.asarray(rig["watchdog_tripped"])
    last = int(np.nonzero(arrived)[0][-1])
    safe_after_death = bool(np.all(tripped[last + WATCHDOG_TICKS:] == 1))  # whatever came before
    if tripped[last]:  # safe already before the kill (e.g. commands late at the start): not a measure
        first = int(np.nonzero(tripped)[0][0])
        return {"exit": proc.returncode, "last_valid_tick": last, "tripped_before_kill": True,
                "tripped_at_tick": first, "commands_missing_before_trip": int(np.sum(arrived[:first + 1] == 0)),
                "safe_after_death": safe_after_death, "message": last_line}
    after = np.nonzero(tripped[last + 1:])[0]
    safe_after = int(after[0]) + 1 if len(after) else None
    return {"exit": proc.returncode, "last_valid_tick": last, "safe_after_ticks": safe_after,
            "safe_within_3_ticks": safe_after is not None and safe_after <= WATCHDOG_TICKS
            and bool(np.all(tripped[last + safe_after:] == 1)), "safe_after_death": safe_after_death,
            "message": last_line}


def hil_kill(out: Path, rng: random.Random, duration_s: float = 6.0) -> dict:
    """One ``afc-hil hil`` SIGKILLed at a random time: both node sessions read back, and the
    experiment time lost (the kill's monotonic time minus the rig's last recorded tick)."""
    from afc_hil.sessions.mcap_log import read_session

    proc = _hil(out, duration_s)
    try:
        if not _running(proc, out):
            return {"error": f"hil did not start: {_reap(proc)}"}
        time.sleep(0.5 + rng.uniform(0.5, duration_s - 1.5))
        killed_ns = time.monotonic_ns()
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        wait_until(lambda: not group(proc.pid), 15)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    left = group(proc.pid)
    if left:
        os.killpg(proc.pid, signal.SIGKILL)
    # the nodes run in their own sessions and end by themselves after their parent's death (their
    # grace), renaming their sessions into place and removing their locks: the files are judged
    # once they have
    wait_until(lambda: not list((out / "nodes").glob(".*.lock")), 15)
    result = {"processes_left": len(left)}
    try:
        rig = read_session(out / "nodes" / "rig.mcap")
        read_session(out / "nodes" / "controller.mcap")
        woke = rig.channel("/timing")["woke_ns"]
        raw = (killed_ns - int(woke[-1])) / 1e9  # < 0: the rig recorded ticks after the kill
        result.update(readable=True, lost_s=max(raw, 0.0), lost_s_raw=raw, ticks=len(woke))
    except Exception as exc:
        result.update(readable=False, error=f"{type(exc).__name__}: {exc}")
    result["partial_files"] = partial_files(out)
    return result


def controller_restart(out: Path, rng: random.Random, duration_s: float = 10.0) -> dict:
    """One real-time ``afc-hil hil --rearm`` with a ``controller_restart`` at a random time
    (1 .. 4 s) and down time (0.1 .. 1 s): the ticks from the kill to the safe state, whether the
    new controller's commands were applied again, and its rejoin time, from the merged session."""
    import numpy as np

    from afc_hil.sessions.mcap_log import read_session

    start_s, down_s = round(rng.uniform(1.0, 4.0), 3), round(rng.uniform(0.1, 1.0), 3)
    proc = _hil(out, duration_s, "--rearm", "--fault", f"controller_restart:controller:start_s={start_s},down_s={down_s}")
    last_line = _reap(proc, timeout_s=240.0)
    result = {"exit": proc.returncode, "start_s": start_s, "down_s": down_s, "message": last_line}
    try:
        data = read_session(out / "session.mcap")
        metrics = json.loads((out / "metrics.json").read_text())
    except Exception as exc:
        return {**result, "error": f"{type(exc).__name__}: {exc}"}
    dt = float(data.metadata["period_s"])
    k_kill, k_started = np.rint(data.channel("/faults")["t"] / dt).astype(int)
    rig = data.channel("/rig/actuator")
    ticks = np.rint(rig["t"] / dt).astype(int)
    trips = ticks[(rig["watchdog_tripped"] > 0) & (ticks >= k_kill - WATCHDOG_TICKS)]
    applied = (rig["mode"] == 0) & (rig["command_arrived"] > 0) & (ticks >= k_started)
    return {**result, "kill_tick": int(k_kill), "safe_after_ticks": int(trips[0] - k_kill) if trips.size else None,
            "rejoined": bool(applied.any()), "applied_after_rejoin": int(applied.sum()),
            "rejoin_time_s": metrics.get("rejoin_time_s"), "safe_state_s": metrics.get("safe_state_s")}


def restart_fields(n: int, seed: int, workdir: Path, duration_s: float = 10.0) -> dict:
    rng = random.Random(seed)
    runs = [controller_restart(workdir / f"restart-{i}", rng, duration_s) for i in range(n)]
    rejoin = [r["rejoin_time_s"] for r in runs if r.get("rejoin_time_s") is not None]
    return {"controller_restarts": n,
            "restart_safe_within_3_ticks": sum(r.get("safe_after_ticks") is not None
                                               and r["safe_after_ticks"] <= WATCHDOG_TICKS for r in runs),
            "rejoined": sum(bool(r.get("rejoined")) for r in runs),
            "rejoin_s_max": round(max(rejoin), 3) if rejoin else None, "controller_restart_runs": runs}


def partial_files(folder: Path) -> list[str]:
    """Files under ``folder`` left temp-named, empty, or unreadable (an .mcap session, a .json)."""
    from afc_hil.sessions.atomic import is_partial
    from afc_hil.sessions.mcap_log import read_session

    bad = []
    for path in sorted(p for p in Path(folder).rglob("*") if p.is_file()):
        name = str(path.relative_to(folder))
        try:
            size = path.stat().st_size
        except FileNotFoundError:  # removed while we looked (a node ending): not left behind
            continue
        if is_partial(path.name) or size == 0:
            bad.append(name)
            continue
        try:
            if path.suffix == ".mcap":
                read_session(path)
            elif path.suffix == ".json" and not path.name.endswith(".ready.json"):
                json.loads(path.read_text())
        except Exception:
            bad.append(name)
    return bad


def kill_fields(n_controller: int, n_hil: int, seed: int, workdir: Path, duration_s: float = 6.0) -> dict:
    rng = random.Random(seed)
    fields: dict = {}
    if n_controller:  # a run already safe before the kill is reported and another one run (2n at most)
        runs: list[dict] = []
        while sum("safe_after_ticks" in r for r in runs) < n_controller and len(runs) < 2 * n_controller:
            runs.append(controller_kill(workdir / f"ctl-{len(runs)}", rng, duration_s))
        measured = [r for r in runs if "safe_after_ticks" in r]
        fields.update(controller_kills=len(measured), safe_within_3_ticks=sum(bool(r["safe_within_3_ticks"])
                                                                                for r in measured),
                      controller_kill_attempts=len(runs),
                      tripped_before_kill=sum(bool(r.get("tripped_before_kill")) for r in runs),
                      controller_kill_runs=runs)
    if n_hil:
        runs = [hil_kill(workdir / f"hil-{i}", rng, duration_s) for i in range(n_hil)]
        lost = [r["lost_s"] for r in runs if "lost_s" in r]
        fields.update(hil_kills=n_hil, sessions_readable=sum(bool(r.get("readable")) for r in runs),
                      max_lost_s=round(max(lost), 3) if lost else None, hil_kill_runs=runs)
    return fields


def sigint_run(name: str, args: list[str], out: Path, started, cwd: Path, timeout_s: float = 300.0) -> dict:
    """Start ``afc-hil <args>``, wait for ``started()``, Ctrl-C the group: time to exit, files left half-written."""
    proc = _cli(args, cwd)
    try:
        if not wait_until(lambda: proc.poll() is not None or started(), timeout_s) or proc.poll() is not None:
            return {"command": name, "error": f"did not get going: {_reap(proc, 5)}"}
        sent = time.monotonic()
        os.killpg(proc.pid, signal.SIGINT)
        last_line = _reap(proc, 60)
        stopped_s = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return {"command": name, "exit": proc.returncode, "stop_s": round(stopped_s, 3), "message": last_line,
            "processes_left": len(group(proc.pid)), "partial_files": partial_files(out) if out.exists() else []}


def sigint_fields(workdir: Path) -> dict:
    experiments = workdir / "experiments"
    experiments.mkdir(parents=True, exist_ok=True)
    (experiments / "p97_rip_iafc.toml").write_text((EXPERIMENTS / "p97_rip_iafc.toml").read_text())
    report = workdir / "report"
    sweep = workdir / "sweep.toml"
    sweep.write_text(f'name = "t"\nexperiments = ["{EXPERIMENTS / "p97_rip_lqr.toml"}"]\nduration_s = 2.0\nseeds = 3\n'
                     '[[axes]]\npath = "plant.params.tip_mass"\nvalues = [0.08, 0.1, 0.12, 0.14]\n')
    sweep_out, hil_out = workdir / "sweep", workdir / "hil"
    runs = [
        sigint_run("reproduce", ["reproduce", "--out", str(report), "--experiments", str(experiments), "--workers", "2"],
                   report, lambda: any(p.name.startswith(".") for p in (report / "figures").glob("*")), workdir),
        sigint_run("sweep", ["sweep", str(sweep), "--out", str(sweep_out), "--workers", "2"], sweep_out,
                   lambda: (sweep_out / "points.jsonl").exists() and len((sweep_out / "points.jsonl").read_text().splitlines()) >= 2,
                   workdir),
        sigint_run("hil", ["hil", str(RIG_EXPERIMENT), "--duration", "30", "--out", str(hil_out), "--max-overruns", "1000"],
                   hil_out, lambda: (hil_out / "nodes" / "controller.ready.json").exists() and _sleep(2.0), ROOT),
    ]
    stops = [r["stop_s"] for r in runs if "stop_s" in r]
    return {"sigint_stop_s": max(stops) if stops else None,
            "partial_files": sum(len(r.get("partial_files", [])) for r in runs), "sigint_runs": runs}


def _sleep(seconds: float) -> bool:
    time.sleep(seconds)
    return True


# --- mutated experiment files ----------------------------------------------------------------------
def file_fields(n_files: int, seed: int, workdir: Path, jobs: int = 2) -> dict:
    """``reliability_files.malformed_experiment_files`` (benchmarks/reliability_files.py)."""
    names = ("malformed_experiment_files", "tracebacks", "hangs", "writes_outside_out")
    try:
        from reliability_files import malformed_experiment_files
    except ImportError as exc:
        return {**{name: None for name in names}, "malformed_files_reason": f"benchmarks/reliability_files.py: {exc}"}
    return malformed_experiment_files(n_files, seed, workdir, jobs=jobs)


SECTIONS = ("fuzz", "kills", "restarts", "files", "sigint")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=1_000_000, help="fuzzed frames at the decoder, in process")
    p.add_argument("--transport-frames", type=int, default=2000, help="fuzzed frames over slcan")
    p.add_argument("--forged-frames", type=int, default=100_000,
                   help="forged frames at the decoder (well-formed frames of another sender), apart from the fuzz")
    p.add_argument("--kills", type=int, default=20, help="controller nodes SIGKILLed")
    p.add_argument("--hil-kills", type=int, default=20, help="afc-hil hil SIGKILLed")
    p.add_argument("--restarts", type=int, default=10, help="real-time runs with a controller_restart")
    p.add_argument("--files", type=int, default=1000, help="mutated experiment files")
    p.add_argument("--file-jobs", type=int, default=2, help="mutated files run at once")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--only", default=",".join(SECTIONS), help=f"comma-separated sections of {', '.join(SECTIONS)}")
    args = p.parse_args(argv)
    only = set(args.only.split(","))
    fields: dict = {"seed": args.seed}
    with tempfile.TemporaryDirectory(prefix="afc-hil-reliability-") as tmp:
        work = Path(tmp)
        if "fuzz" in only:
            fields.update(fuzz_fields(args.frames, args.transport_frames, args.seed, args.forged_frames))
        if "kills" in only:
            fields.update(kill_fields(args.kills, args.hil_kills, args.seed, work / "kills"))
        if "restarts" in only:
            fields.update(restart_fields(args.restarts, args.seed, work / "restarts"))
        if "files" in only:
            (work / "files").mkdir()
            fields.update(file_fields(args.files, args.seed, work / "files", args.file_jobs))
        if "sigint" in only:
            fields.update(sigint_fields(work / "sigint"))
    print(json.dumps(fields, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
