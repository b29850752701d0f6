"""``afc-hil review --recover``: a complete, indexed MCAP file from a truncated or killed session,
read back with the ``mcap`` library's own seeking reader."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from afc_hil.cli import main
from afc_hil.review.recover import RECOVERY_RECORD
from afc_hil.sessions.mcap_log import METADATA_RECORD, read_session_status
from tests.process_groups import group, wait_until

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENT = ROOT / "experiments" / "p97_rip_iafc.toml"


@pytest.fixture(scope="module")
def session(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("run") / "run"
    assert main(["run", str(EXPERIMENT), "--out", str(out), "--duration", "12", "--backend", "python"]) == 0
    return out / "session.mcap"


def _mcap_view(path: Path) -> tuple[list[tuple[str, int]], object, dict]:
    """(topic, log_time) of every message, the summary and the metadata, by mcap's seeking reader."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        messages = [(channel.topic, message.log_time) for _, channel, message in reader.iter_messages()]
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    return messages, summary, metadata


def _check_recovered(source: Path, recovered: Path) -> int:
    data, status = read_session_status(source)
    messages, summary, metadata = _mcap_view(recovered)
    times = [t for _, t in messages]
    assert times == sorted(times)  # in time order
    counts = Counter(topic for topic, _ in messages)
    assert counts == {name: len(cols["t"]) for name, cols in data.channels.items()}  # what the bench recovers
    assert summary is not None and summary.statistics.message_count == len(messages)
    assert summary.chunk_indexes or not messages  # indexed
    assert metadata[METADATA_RECORD]["controller"] == "rip_iafc"
    assert metadata[RECOVERY_RECORD]["read_status"] == status.describe()
    again, again_status = read_session_status(recovered)
    assert again_status.complete and again_status.ticks == status.ticks
    for name, cols in data.channels.items():
        for f, values in cols.items():
            if values.dtype == object:
                assert list(again.channels[name][f]) == list(values), (name, f)
            else:
                np.testing.assert_array_equal(again.channels[name][f], values, err_msg=f"{name}.{f}")
    return status.ticks


@pytest.mark.parametrize("fraction", [0.08, 0.3, 0.55, 0.81, 0.999])
def test_a_truncated_session_is_recovered_into_a_file_mcaps_reader_reads(session, tmp_path, fraction, capsys):
    cut = tmp_path / "cut.mcap"
    size = session.stat().st_size
    cut.write_bytes(session.read_bytes()[:int(size * fraction)])
    with pytest.raises(Exception):  # the problem: mcap's seeking reader needs the summary
        _mcap_view(cut)
    out = tmp_path / "recovered.mcap"
    assert main(["review", "--recover", str(out), str(cut)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    ticks = _check_recovered(cut, out)
    assert ticks <= 1200 and (ticks > 0 or fraction < 0.1)


def test_a_complete_session_is_rewritten_whole(session, tmp_path):
    out = tmp_path / "copy.mcap"
    assert main(["review", "--recover", str(out), str(session)]) == 0
    assert _check_recovered(session, out) == 1200


def test_recover_refuses_what_is_not_a_session_and_the_session_itself_in_one_line(session, tmp_path, capsys):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    for argv, message in ((["--recover", str(tmp_path / "o.mcap"), str(junk)], "not a readable MCAP session"),
                          (["--recover", str(session), str(session)], "is the session itself"),
                          (["--recover", str(tmp_path / "o.txt"), str(session)], "unknown file format")):
        assert main(["review", *argv]) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, err
    assert not (tmp_path / "o.mcap").exists()


def test_a_run_killed_with_its_writer_leaves_a_partial_session_that_recovers(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "afc_hil.cli", "run", str(EXPERIMENT), "--out", str(out),
                             "--duration", "5000", "--backend", "python"], cwd=tmp_path, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        assert wait_until(lambda: sum(p.stat().st_size for p in out.glob(".session*")) > 150_000, 300)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the run, its writer server and its writer at once
        proc.wait()
    assert wait_until(lambda: not group(proc.pid), 10)
    partial = [p for p in out.iterdir() if p.name.startswith(".session.partial-")]
    assert len(partial) == 1 and not (out / "session.mcap").exists()  # nobody was left to rename it
    kept = tmp_path / "killed.mcap"
    shutil.copyfile(partial[0], kept)
    recovered = tmp_path / "recovered.mcap"
    assert main(["review", "--recover", str(recovered), str(kept)]) == 0
    assert _check_recovered(kept, recovered) > 100  # several chunks
