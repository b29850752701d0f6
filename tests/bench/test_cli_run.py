"""``afc-hil run`` end to end: the three files it writes and what is in them."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from afc_hil.sessions.mcap_log import read_session_status
from afc_hil.review.metrics import compute_metrics
from afc_hil.cli import main

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


@pytest.fixture(scope="module")
def lqr_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "lqr"
    code = main(["run", str(EXPERIMENTS / "p97_rip_lqr.toml"), "--conditions", "implementation",
                 "--out", str(out), "--duration", "4", "--backend", "python", "--seed", "3"])
    assert code == 0
    return out


def test_run_writes_session_metrics_and_figure(lqr_run, capsys):
    for name in ("session.mcap", "metrics.json", "figure.png"):
        assert (lqr_run / name).stat().st_size > 0, name
    assert (lqr_run / "figure.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    data, status = read_session_status(lqr_run / "session.mcap")
    assert status.complete and status.ticks == 400  # 4 s at 100 Hz
    assert data.metadata["controller"] == "rip_lqr" and data.metadata["seed"] == "3"
    assert data.metadata["conditions"] == "implementation" and "[controller]" in data.metadata["experiment_toml"]
    # the metrics file is what the metrics of the logged session are
    written = json.loads((lqr_run / "metrics.json").read_text())
    again = compute_metrics(data)
    for key, value in again.items():
        if isinstance(value, float) and math.isnan(value):
            assert written[key] is None, key
        else:
            assert written[key] == pytest.approx(value, rel=1e-12), key
    # the applied input never leaves the ±5 V amplifier range of the implementation
    assert np.max(np.abs(data.channel("/control")["u_applied"])) <= 5.0


def test_default_folder_and_bad_choices(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code = main(["run", str(EXPERIMENTS / "p97_tank_fl.toml"), "--conditions", "ideal", "--disturbance", "pump",
                 "--duration", "20", "--backend", "python"])
    assert code == 0
    out = tmp_path / "runs" / "p97_tank_fl" / "ideal-pump"  # the file's [logging] out_dir = "runs/p97_tank_fl"
    assert {p.name for p in out.iterdir()} == {"session.mcap", "metrics.json", "figure.png"}
    assert read_session_status(out / "session.mcap")[1].ticks == 80  # 20 s at 0.25 s
    text = (EXPERIMENTS / "p97_tank_fl.toml").read_text()
    assert '[logging]\nout_dir = "runs/p97_tank_fl"\n' in text
    (tmp_path / "no_logging.toml").write_text(text.replace('[logging]\nout_dir = "runs/p97_tank_fl"\n', ""))
    assert main(["run", str(tmp_path / "no_logging.toml"), "--duration", "1", "--backend", "python"]) == 0
    assert (tmp_path / "runs" / "p97_tank_fl-implementation-nominal" / "session.mcap").is_file()
    capsys.readouterr()
    assert main(["run", str(EXPERIMENTS / "p97_rip_lqr.toml"), "--conditions", "ideal", "--disturbance", "bolts",
                 "--duration", "1", "--out", str(tmp_path / "x")]) == 2
    assert "disturbance 'bolts' acts only in implementation, not in 'ideal'" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()  # refused before the output folder is made
    assert main(["run", str(EXPERIMENTS / "p97_rip_lqr.toml"), "--disturbance", "wind",
                 "--duration", "1", "--out", str(tmp_path / "y")]) == 2
    assert "RotaryPendulum has no disturbance 'wind'" in capsys.readouterr().err
    assert not (tmp_path / "y").exists()
    assert main(["run", str(tmp_path / "missing.toml")]) == 2
    assert "missing.toml" in capsys.readouterr().err
    assert main(["run", str(EXPERIMENTS / "p97_rip_lqr.toml"), "--duration", "-1"]) == 2
    assert "--duration" in capsys.readouterr().err
