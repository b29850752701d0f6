"""The writer server hands a session to an idle writer when it has one (afc_hil/sessions/
writer_server.py): a writer whose session ended on its finish() takes the next; one whose
session failed exits; at most IDLE_WRITERS wait; none outlives the run's process.

Each case runs in a process of its own, so that no other test's idle writer is in the server.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
import time

from afc_hil.sessions.mcap_log import read_session
from afc_hil.sessions.writer_server import IDLE_WRITERS, PROCESS_NAME

_SCRIPT = textwrap.dedent("""
    import json, sys, time
    from pathlib import Path
    from afc_hil.sessions.mcap_log import McapSessionWriter, SessionFileError

    folder, out = Path(sys.argv[1]), {}

    def opened(name, x):
        w = McapSessionWriter(folder / f"{name}.mcap")
        w.start({"period_s": "0.01"}, {"/a": ("x",)})
        for k in range(3):
            w.record_rows(k * 0.01, ((x + k,),))
        return w

    def session(name, x):
        w = opened(name, x)
        pid = w._process.pid
        w.finish()
        return pid

    def alive(pid):
        try:
            with open(f"/proc/{pid}/stat") as f:
                return f.read().rsplit(")", 1)[1].split()[0] != "Z"
        except (FileNotFoundError, ProcessLookupError):  # gone, or being reaped as it is read
            return False

    def settled(pids, deadline=10.0):
        end = time.monotonic() + deadline
        while time.monotonic() < end and sum(map(alive, pids)) != len(pids) - CASE.get("expect_gone", 0):
            time.sleep(0.01)
        return [alive(p) for p in pids]

    CASE = {}
    exec(sys.argv[2])
    print(json.dumps(out))
""")


def _run(tmp_path, case: str) -> dict:
    done = subprocess.run([sys.executable, "-c", _SCRIPT, str(tmp_path), textwrap.dedent(case)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def _x(path) -> list[float]:
    return read_session(path).channel("/a")["x"].tolist()


def test_a_writer_whose_session_finished_writes_the_next_one(tmp_path):
    out = _run(tmp_path, """
        out["pids"] = [session("one", 1.0), session("two", 10.0), session("three", 20.0)]
        with open(f"/proc/{out['pids'][0]}/comm") as f:
            out["comm"] = f.read().strip()
    """)
    assert len(set(out["pids"])) == 1
    assert out["comm"] == PROCESS_NAME.decode()
    assert (_x(tmp_path / "one.mcap"), _x(tmp_path / "two.mcap"), _x(tmp_path / "three.mcap")) == (
        [1.0, 2.0, 3.0], [10.0, 11.0, 12.0], [20.0, 21.0, 22.0])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["one.mcap", "three.mcap", "two.mcap"]


def test_sessions_open_at_once_get_writers_of_their_own(tmp_path):
    out = _run(tmp_path, """
        a, b = opened("a", 1.0), opened("b", 5.0)
        out["pids"] = [a._process.pid, b._process.pid]
        b.finish(); a.finish()
    """)
    assert out["pids"][0] != out["pids"][1]
    assert (_x(tmp_path / "a.mcap"), _x(tmp_path / "b.mcap")) == ([1.0, 2.0, 3.0], [5.0, 6.0, 7.0])


def test_a_writer_whose_session_failed_exits_and_the_next_session_gets_a_new_one(tmp_path):
    out = _run(tmp_path, """
        w = McapSessionWriter(folder / "bad.mcap")
        w.start({"period_s": "0.01"}, {"/a": ("x",)})
        w.record(0.0, {"/a": {"x": object()}})  # neither JSON nor a number
        failed = w._process.pid
        try:
            w.finish()
        except SessionFileError as exc:
            out["error"] = str(exc)
        out["failed"] = failed
        out["next"] = session("good", 2.0)
        CASE["expect_gone"] = 1
        out["alive"] = settled([failed, out["next"]])
    """)
    assert "writing the session failed" in out["error"]
    assert out["next"] != out["failed"]
    assert out["alive"] == [False, True]
    assert _x(tmp_path / "good.mcap") == [2.0, 3.0, 4.0]


def test_at_most_the_idle_writers_wait(tmp_path):
    out = _run(tmp_path, f"""
        writers = [opened(f"s{{i}}", float(i)) for i in range({IDLE_WRITERS + 2})]
        out["pids"] = [w._process.pid for w in writers]
        for w in writers:
            w.finish()
        out["next"] = session("next", 100.0)  # the server sees them all idle, takes one, trims
        CASE["expect_gone"] = 1
        out["alive"] = settled(out["pids"])
    """)
    assert out["next"] in out["pids"]
    assert out["alive"].count(True) == IDLE_WRITERS + 1  # one writing (or idle again), IDLE_WRITERS idle
    assert len(set(out["pids"])) == IDLE_WRITERS + 2


def test_no_writer_outlives_the_run_process(tmp_path):
    out = _run(tmp_path, """
        out["pids"] = [session("one", 1.0)]
    """)
    deadline = time.monotonic() + 10
    while _alive(out["pids"][0]) and time.monotonic() < deadline:
        time.sleep(0.01)
    assert not _alive(out["pids"][0])
    assert _x(tmp_path / "one.mcap") == [1.0, 2.0, 3.0]


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (FileNotFoundError, ProcessLookupError):  # gone, or being reaped as it is read
        return False
