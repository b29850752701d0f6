"""The run's end, overlapped (round 8, docs/performance.md): the master asks every observer with
a ``begin_finish`` to start finishing before it calls any ``finish``; the MCAP writer then
writes its footer while the recorder makes its arrays in its ``finish``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import _ArmAfterStart, run_experiment
from afc_hil.faults.record import FaultChannel
from afc_hil.loop.errors import RunError
from afc_hil.loop.master import _finish
from afc_hil.sessions.data import Recorder
from afc_hil.sessions.mcap_log import McapSessionWriter, SessionFileError, read_session

EXPERIMENT = Path(__file__).resolve().parents[2] / "experiments" / "p97_rip_lqr.toml"


def _recorded(n: int) -> Recorder:
    recorder = Recorder()
    recorder.start({"k": "v"}, {"/a": ("x", "y"), "/b": ("mode",)})
    for k in range(n):
        recorder.record_rows(0.01 * k, ((k * 0.5, -k * 1e-7), ("run" if k % 2 else "stop",)))
    return recorder


def _arrays(data) -> dict:
    return {(c, f): v.tolist() for c, fields in data.channels.items() for f, v in fields.items()}


def test_the_recorder_s_arrays_made_at_finish_are_the_arrays_data_makes():
    early, late = _recorded(40), _recorded(40)
    early.finish()
    made = early.data()
    assert _arrays(made) == _arrays(late.data())
    assert made.metadata == {"k": "v"} and made.channel("/b")["mode"].dtype == object


def test_a_tick_after_finish_and_a_second_data_make_the_arrays_anew():
    recorder = _recorded(10)
    recorder.finish()
    recorder.record_rows(0.1, ((5.0, 6.0), ("late",)))
    data = recorder.data()
    assert data.channel("/a")["x"].tolist()[-1] == 5.0 and len(data.channel("/b")["mode"]) == 11
    again = recorder.data()  # not finish()'s arrays a second time: fresh memory
    assert _arrays(again) == _arrays(data) and again.channel("/a")["x"] is not data.channel("/a")["x"]
    restarted = _recorded(3)
    restarted.finish()
    restarted.start({}, {"/a": ("x", "y"), "/b": ("mode",)})
    assert restarted.data().channel("/a")["x"].tolist() == []  # start() forgets finish()'s arrays


def test_arrays_that_cannot_be_made_at_finish_raise_in_data_as_before():
    recorder = Recorder()
    recorder.start({}, {"/a": ("x", "y")})
    recorder.record_rows(0.0, ((1.0, 2.0),))
    recorder.record_rows(0.01, (("x", 1.0),))
    recorder.finish()  # says nothing: the caller asks for the data where it expects an error
    with pytest.raises(ValueError, match="could not convert string to float: 'x'"):
        recorder.data()


class _Calls:
    def __init__(self, name: str, log: list, begin: bool, fail: str = "") -> None:
        self.name, self.log, self.fail = name, log, fail
        if begin:
            self.begin_finish = lambda: self._note("begin")

    def _note(self, what: str) -> None:
        self.log.append((what, self.name))
        if self.fail == what:
            raise OSError(f"{self.name} {what}")

    def finish(self) -> None:
        self._note("finish")


def test_every_begin_finish_comes_before_any_finish_and_every_finish_is_called():
    log: list = []
    observers = [_Calls("recorder", log, False), _Calls("writer", log, True, fail="begin"),
                 _ArmAfterStart(_Calls("armed", log, True), lambda: None),
                 FaultChannel(_Calls("faults", log, True), ())]
    with pytest.raises(RunError, match="an observer failed to finish: writer begin"):
        _finish(observers)
    assert log == [("begin", "writer"), ("begin", "armed"), ("begin", "faults"),
                   ("finish", "recorder"), ("finish", "writer"), ("finish", "armed"), ("finish", "faults")]


def test_a_logged_run_s_session_is_whole_and_its_arrays_are_the_recorder_s(tmp_path):
    exp = load_experiment(EXPERIMENT)
    path = tmp_path / "s.mcap"
    data = run_experiment(exp, "implementation", "nominal", duration=2.0, observers=(McapSessionWriter(path),))
    back = read_session(path)
    assert back.metadata["read_status"].startswith("complete")
    for name, fields in data.channels.items():
        for f, values in fields.items():
            if values.dtype == object:
                assert back.channel(name)[f].tolist() == values.tolist()
            else:
                np.testing.assert_array_equal(back.channel(name)[f], values)


def test_a_tick_recorded_after_begin_finish_is_refused_and_the_file_still_ends(tmp_path):
    writer = McapSessionWriter(tmp_path / "s.mcap")
    writer.start({"period_s": "0.01"}, {"/a": ("x",)})
    writer.record_rows(0.0, ((1.0,),))
    writer.begin_finish()
    writer.begin_finish()  # twice is once
    with pytest.raises(SessionFileError, match="a tick was recorded before start\\(\\) or after finish\\(\\)"):
        for k in range(writer.batch_ticks + 1):
            writer.record_rows(0.01 * (k + 1), ((2.0,),))
    writer.finish()
    back = read_session(tmp_path / "s.mcap")
    assert back.channel("/a")["x"].tolist() == [1.0]
    assert back.metadata["read_status"].startswith("complete")
