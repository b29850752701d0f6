"""The reliability benchmark's generators (benchmarks/reliability.py) with a fixed seed and small
counts: the rig's decoder never crashes and applies no corrupted frame; a killed controller
leaves the rig safe within 3 ticks; a killed ``afc-hil hil`` leaves both node sessions
readable, no process and no half-written file; Ctrl-C in ``hil`` leaves none either.
No wall-clock figure is asserted (the benchmark prints them)."""

from __future__ import annotations

import random
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
import reliability  # noqa: E402

#: The kinds that break a frame in a way the codec must always catch (CRC-8/AUTOSAR every 1-, 2-
#: and 3-bit error: its Hamming distance at the Command's 5 bytes is 4; the length, the id, the
#: flags, the unused bits). The others are well-formed frames a foreign sender could send (a wrong
#: alive counter or another tick with a right CRC, a replay): the alive counter bound to the tick
#: and the window on the tick reject them, and the benchmark counts what gets through.
CORRUPTING = ("bit_flips", "three_bit_flips", "byte_replaced", "length_changed", "id_changed", "flags_set",
              "unused_bits", "random_frame")
#: Never applied: a replay carries an old 8-bit tick, another tick is not the rig's, a stale alive
#: counter with the current tick is not that tick mod 16.
NEVER_APPLIED = (*CORRUPTING, "replay", "tick_wrong", "alive_wrong")


def test_twenty_thousand_fuzzed_frames_crash_nothing_and_no_corrupted_frame_is_applied():
    counts = reliability.fuzz_decoder(20_000, seed=11)
    assert counts.frames == 20_000 and counts.crashes == 0, counts.crash_examples
    assert set(counts.kinds) == {kind.__name__ for kind in reliability.FrameFuzzer(
        random.Random(0), 0, 5, (), None).kinds}  # every kind was sent
    assert all(counts.kinds[k] > 1000 for k in counts.kinds)
    assert [k for k in CORRUPTING if counts.reasons[f"decoded:{k}"]] == []
    assert [k for k in NEVER_APPLIED if counts.reasons[f"applied:{k}"]] == []
    assert counts.applied == 0 and counts.decoded < counts.frames // 5000
    # each check did its share: ids, lengths, the CRC, the unused bits, the alive counter (the
    # Command's signals span their bits: nothing is out of range)
    for reason in ("unknown_id", "bad_length", "bad_crc", "stale_alive", "alive_not_tick"):
        assert counts.reasons[reason] > 100, counts.reasons
    assert counts.by_kind["alive_wrong"] == {"alive_not_tick": counts.kinds["alive_wrong"]}
    # no rejected fuzzed frame moved the decoder off the real controller's place: a genuine
    # command is rejected only after an accepted foreign frame, and the only ones accepted are
    # replays of an old in-sequence run of frames (what a controller restarted at an older tick
    # sends; no counter rule tells them apart), each costing the 2 genuine commands that take
    # the reference back (docs/rig.md, "The alive counter")
    assert counts.valid_sent == 5000
    assert {k for k, n in counts.reasons.items() if k.startswith("decoded:") and n} <= {"decoded:replay"}
    assert counts.valid_rejected <= 2 * counts.decoded


def test_forged_frames_show_what_a_counter_rule_cannot_tell_apart():
    """Well-formed frames of another sender (every field consistent, the CRC right): another tick
    with its alive counter is never applied (not the rig's tick); another command value with the
    genuine tick and alive is applied whenever it comes first (the genuine one is then a repeat):
    only authenticating the sender would stop it."""
    counts = reliability.fuzz_decoder(4000, seed=11, forged=True)
    assert counts.crashes == 0 and set(counts.kinds) == {"tick_and_alive_moved", "payload_resealed"}
    assert counts.by_kind["tick_and_alive_moved"]["applied"] == 0
    resealed = counts.by_kind["payload_resealed"]
    assert resealed["applied"] == counts.applied > 0 and resealed["repeated_alive"] > 0


def test_the_same_seed_gives_the_same_frames_and_outcomes():
    a, b = reliability.fuzz_decoder(2000, seed=3), reliability.fuzz_decoder(2000, seed=3)
    assert (a.kinds, a.reasons, a.applied) == (b.kinds, b.reasons, b.applied)


def test_fuzzed_frames_over_a_real_slcan_pty_crash_nothing_and_valid_commands_still_arrive():
    fields = reliability.fuzz_over_slcan(60, seed=5)
    assert fields["transport_frames"] == 60 and fields["transport_decoder_crashes"] == 0
    assert fields["transport_valid_commands_taken"] > 0


@pytest.mark.slow
def test_two_controller_kills_leave_the_rig_safe_within_three_ticks(tmp_path):
    fields = reliability.kill_fields(2, 0, seed=2, workdir=tmp_path)
    runs = fields["controller_kill_runs"]
    for run in runs:  # safe from the 3rd tick after the last valid command on, to the end
        assert run["exit"] == 3 and "controller" in run["message"], run
        assert run["safe_after_death"], run
    # a run already safe before the kill (its first commands late) is not a measure of the trip
    measured = [r for r in runs if "safe_after_ticks" in r]
    assert all(r["safe_within_3_ticks"] for r in measured), measured
    assert fields["safe_within_3_ticks"] == fields["controller_kills"] == len(measured)


@pytest.mark.slow
def test_two_hil_kills_leave_both_node_sessions_readable_and_nothing_half_written(tmp_path):
    fields = reliability.kill_fields(0, 2, seed=4, workdir=tmp_path)
    assert fields["sessions_readable"] == 2, fields["hil_kill_runs"]
    for run in fields["hil_kill_runs"]:
        assert run["processes_left"] == 0 and run["partial_files"] == [] and run["ticks"] > 0, run


@pytest.mark.slow
def test_ctrl_c_in_hil_stops_it_leaving_no_process_and_no_half_written_file(tmp_path):
    out = tmp_path / "hil"
    run = reliability.sigint_run(
        "hil", ["hil", str(reliability.RIG_EXPERIMENT), "--duration", "30", "--out", str(out), "--max-overruns", "1000"],
        out, lambda: (out / "nodes" / "controller.ready.json").exists() and reliability._sleep(1.0), reliability.ROOT)
    assert run["exit"] == 130, run
    assert run["processes_left"] == 0 and run["partial_files"] == [], run


def test_partial_files_finds_temporaries_empty_and_unreadable_files(tmp_path):
    (tmp_path / ".session.partial-1-ab.mcap").write_bytes(b"x")
    (tmp_path / "empty.json").write_text("")
    (tmp_path / "bad.json").write_text("{")
    (tmp_path / "bad.mcap").write_bytes(b"not a session")
    (tmp_path / "good.json").write_text("{}")
    assert reliability.partial_files(tmp_path) == [".session.partial-1-ab.mcap", "bad.json", "bad.mcap", "empty.json"]
