"""What a run with faults records: the /faults channel and the faults metadata read back from
the MCAP session, the fault metrics; a fault outside the run changes no number."""

from __future__ import annotations

import json

import numpy as np

from afc_hil.cli import main
from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import run_experiment
from afc_hil.faults import make_fault
from afc_hil.faults.experiment import with_faults
from afc_hil.sessions.mcap_log import read_session

EXPERIMENT = "experiments/p97_rip_lqr.toml"


def test_faults_channel_and_metadata_read_back_from_the_session(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", EXPERIMENT, "--backend", "python", "--duration", "1", "--out", str(out),
                 "--fault", "sensor_noise:pend_angle:start_s=0.3,duration_s=0.25,sigma=0.01",
                 "--fault", "actuator_stuck:actuator:start_s=0.5"])
    assert code == 0
    data = read_session(out / "session.mcap")
    faults = data.channel("/faults")
    assert list(faults["event"]) == ["start", "start", "end"]
    assert list(faults["kind"]) == ["sensor_noise", "actuator_stuck", "sensor_noise"]
    assert np.allclose(faults["t"], [0.3, 0.5, 0.55])
    assert list(faults["duration_s"]) == ["0.25", "inf", "0.25"]
    assert json.loads(faults["params"][0]) == {"sigma": 0.01}
    meta = json.loads(data.metadata["faults"])
    assert [f["kind"] for f in meta] == ["sensor_noise", "actuator_stuck"] and meta[1]["duration_s"] == "inf"
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["fault_start_s"] == 0.3 and metrics["safe_state_s"] == 0.0
    assert metrics["time_to_detect_s"] is None         # no bus in co-simulation: nothing detects it
    assert metrics["recovery_time_s"] is None          # the actuator stays stuck for ever


def test_a_run_without_faults_has_no_fault_channel_nor_metrics(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", EXPERIMENT, "--backend", "python", "--duration", "0.2", "--out", str(out)]) == 0
    data = read_session(out / "session.mcap")
    assert "/faults" not in data.channels and "faults" not in data.metadata
    assert not any("fault" in k for k in json.loads((out / "metrics.json").read_text()))


def test_a_fault_after_the_run_changes_no_number():
    exp = load_experiment(EXPERIMENT)
    late = [make_fault("sensor_noise", "pend_angle", 5.0, 1.0, {"sigma": 1.0}),
            make_fault("actuator_dead_zone", "actuator", 5.0)]
    for conditions in ("ideal", "implementation"):
        a = run_experiment(exp, conditions, backend="python", duration=0.5)
        b = run_experiment(with_faults(exp, late), conditions, backend="python", duration=0.5)
        for name, channel in a.channels.items():
            for field, values in channel.items():
                assert np.array_equal(values, b.channels[name][field]), (conditions, name, field)


def test_bad_fault_specs_are_one_line_and_exit_2(tmp_path, capsys):
    for option, words in [("bogus:pend_angle", "unknown fault kind 'bogus'"),
                          ("sensor_stuck:nope", "unknown sensor target 'nope'"),
                          ("sensor_offset:pend_angle:offsett=1", "unknown parameter 'offsett'"),
                          ("sensor_stuck:pend_angle:duration_s=-1", "'duration_s' must be > 0 s"),
                          ("sensor_offset:pend_angle:offset=big", "'offset' must be a number"),
                          ("bus_drop:Command", "run them with 'afc-hil hil'"),
                          ("sensor_stuck", "expected KIND:TARGET")]:
        assert main(["run", EXPERIMENT, "--out", str(tmp_path / "x"), "--fault", option]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and words in err, (option, err)
    assert not (tmp_path / "x").exists()


def test_a_bad_faults_table_in_a_file_is_one_line(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(open(EXPERIMENT).read() + '\n[[faults]]\nkind = "sensor_offset"\ntarget = "pend_angle"\n'
                    'start_s = -1.0\n')
    assert main(["run", str(path), "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "[[faults]] #1 'sensor_offset': 'start_s' must be >= 0 s" in err
    assert str(path) in err


def test_a_truncated_session_keeps_its_ticks_and_faults(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", EXPERIMENT, "--backend", "python", "--duration", "3", "--out", str(out),
                 "--fault", "sensor_offset:pend_angle:start_s=0.2,duration_s=0.1"]) == 0
    whole = (out / "session.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(whole[: int(len(whole) * 0.7)])     # a killed run's file
    data = read_session(cut)
    assert list(data.channel("/faults")["event"]) == ["start", "end"]
    assert len(data.channel("/control")["t"]) > 100     # /faults' two messages do not trim the ticks
