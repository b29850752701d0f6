"""A user's FMU that crashes (signal 11 in doStep or instantiate, abort(), exit(0), a truncated
library) ends the run with one line naming the FMU and the FMI call, exit 2, and the session
written so far reads back (afc_hil.experiment.supervised)."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from afc_hil.sessions.mcap_log import read_session
from plant_emulators.plant import PlantError
from tests.user_experiment import run_cli, write_toy_experiment

#: mode -> (the call named, how the process ended, the ticks recorded before the crash or None)
CASES = {
    "segv": ("DoStep", r"killed by signal 11 \(SIGSEGV\)", 6),
    "abort": ("DoStep", r"killed by signal 6 \(SIGABRT\)", 6),
    "exit": ("DoStep", "exited with status 0 inside the FMU", 6),
    "instantiate": ("Instantiate", r"killed by signal 11 \(SIGSEGV\)", None),
    "truncated": ("load", r"killed by signal 7 \(SIGBUS\)|cannot load the FMU's binary", None),
}


def experiment(tmp_path: Path, fmu: Path) -> Path:
    """A 0.2 s run of ``fmu`` (the crash comes in the doStep ending after 0.05 s, tick 5)."""
    return write_toy_experiment(tmp_path / "crash.toml", fmu, duration_s=0.2)


@pytest.mark.parametrize("version", (2, 3))
@pytest.mark.parametrize("mode", sorted(CASES))
def test_a_crashing_fmu_is_one_line_naming_it_and_the_call_and_the_session_reads_back(tmp_path, crashing_fmu,
                                                                                      mode, version):
    call, ending, ticks = CASES[mode]
    fmu = crashing_fmu(mode, version)
    out = tmp_path / "out"
    done = run_cli("run", str(experiment(tmp_path, fmu)), "--conditions", "ideal", "--out", str(out))
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    line = lines[0]
    assert fmu.name in line and re.search(ending, line), line
    if "cannot load" not in line:  # the loader may refuse a truncated library before it maps it
        assert f"crashed in {'' if call == 'load' else f'fmi{version}'}{call}" in line, line
    if ticks is None:  # nothing ran: no session, no half-written file
        assert not out.exists() or not any(out.iterdir())
        return
    assert "run stopped at tick 5 (t = 0.05 s) on the rig side" in line
    data = read_session(out / "session.mcap")
    t = data.channels["/plant/state"]["t"]
    assert len(t) == ticks and t[-1] == pytest.approx(0.05)
    assert data.channels["/plant/state"]["y"][1] == pytest.approx(0.99)  # x1 -= h x1 from 1
    assert not (out / "metrics.json").exists()


def test_a_crash_leaves_no_fmu_host_and_no_unpacked_folder(tmp_path, crashing_fmu):
    from afc_hil.experiment.loading import load_experiment
    from afc_hil.experiment.runner import run_experiment
    from afc_hil.loop.master import RunError
    from plant_emulators.fmu.extract_root import process_folder

    exp = load_experiment(experiment(tmp_path, crashing_fmu("segv", 2)))
    before = set(process_folder("fmu").iterdir())  # the host's folder is made in there
    with pytest.raises(RunError, match=r"crashed in fmi2DoStep"):
        run_experiment(exp, "ideal")
    assert set(process_folder("fmu").iterdir()) == before  # the host's temporary folder is gone



def test_after_a_crash_a_reset_starts_a_new_host_and_the_plant_runs_again(crashing_fmu):
    from plant_emulators.fmu.description import read_description
    from plant_emulators.fmu.name_map import NameMap

    from afc_hil.experiment.supervised import FmuCrashed, SupervisedFmuPlant

    fmu = crashing_fmu("abort", 3)
    names = NameMap(inputs={"u": "u1"}, outputs={"y": "y1", "v": "y2"})
    with SupervisedFmuPlant("Toy", fmu, names, read_description(fmu)) as plant:
        for attempt in range(2):
            plant.reset()
            for _ in range(5):
                plant.step(0.0, 0.01)
            assert plant.outputs()[0] == pytest.approx(0.99 ** 5)
            with pytest.raises(FmuCrashed, match=r"crashed in fmi3DoStep \(t = 0.05 s, step\): killed by signal 6"):
                plant.step(0.0, 0.01)
            with pytest.raises(PlantError, match="its process stopped earlier"):  # until the next reset
                plant.outputs() if attempt else plant.step(0.0, 0.01)



def test_an_fmu_that_never_returns_is_stopped_by_the_tick_deadline_and_its_host_killed(tmp_path, crashing_fmu):
    from afc_hil.experiment.loading import load_experiment
    from afc_hil.experiment.runner import run_experiment
    from afc_hil.loop.deadline import DeadlineExceeded
    from afc_hil.loop.master import RunError
    from afc_hil.sessions.mcap_log import McapSessionWriter

    exp = load_experiment(experiment(tmp_path, crashing_fmu("hang", 2)))
    session = tmp_path / "session.mcap"
    with pytest.raises(RunError) as info:
        run_experiment(exp, "ideal", observers=(McapSessionWriter(session),), tick_deadline_s=0.5)
    assert isinstance(info.value.__cause__, DeadlineExceeded)
    assert str(info.value).startswith("run stopped at tick 5 (t = 0.05 s) on the rig side: DeadlineExceeded: tick 5")
    assert hosts() == []  # the host spinning in doStep was killed
    assert len(read_session(session).channels["/plant/state"]["t"]) == 6  # ticks 0 … 5


def hosts() -> list[int]:
    """This process's FMU hosts still alive (children running afc_hil.experiment.supervised)."""
    found = []
    for entry in filter(str.isdigit, os.listdir("/proc")):
        try:
            stat = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()
            cmdline = Path(f"/proc/{entry}/cmdline").read_bytes()
        except OSError:
            continue
        if int(stat[1]) == os.getpid() and stat[0] != "Z" and b"afc_hil.experiment.supervised" in cmdline:
            found.append(int(entry))
    return found
