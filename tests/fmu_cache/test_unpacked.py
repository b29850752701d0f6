"""The bench's FMUs unpacked once per process (plant_emulators/fmu/unpacked.py): plants made
from the same file share its folder, a fresh plant on a kept folder runs as on a new one, a
rebuilt file is unpacked anew, and the folders no plant uses are trimmed."""

from __future__ import annotations

import math
import os
import shutil
from pathlib import Path

import pytest

from plant_emulators.fmu import backend, unpacked
from plant_emulators.fmu.backend import FmuPlant
from plant_emulators.fmu.locate import fmu_path
from plant_emulators.fmu.unpacked import UnpackedFmus


def _run(plant: FmuPlant, steps: int = 300) -> list[tuple[float, ...]]:
    plant.reset({"model": 2, "disturbance": 2})
    rows = []
    for k in range(steps):
        plant.step(2.0 * math.sin(0.02 * k), 0.01)
        rows.append(plant.outputs())
    return rows


@pytest.fixture
def own_cache(monkeypatch):
    """A cache of this test's own (the back end's, emptied), so folders kept by other tests do not count."""
    cache = UnpackedFmus(backend._extract)
    monkeypatch.setattr(backend, "_UNPACKED", cache)
    yield cache
    for folder in list(cache._folders.values()):
        shutil.rmtree(folder, ignore_errors=True)


@pytest.mark.parametrize("version", (2, 3))
def test_plants_of_one_file_share_its_folder_and_run_as_on_a_new_one(own_cache, version):
    with FmuPlant("RotaryPendulum", version) as first:
        folder = first._unzip_dir
        with FmuPlant("RotaryPendulum", version) as second:
            assert second._unzip_dir == folder
            both = _run(first), _run(second)
        assert _run(first) == both[0] == both[1]  # the other plant closed: this one still steps
    assert Path(folder).is_dir()  # kept for the next plant
    with FmuPlant("RotaryPendulum", version) as again:
        assert again._unzip_dir == folder
        reused = _run(again)
    shutil.rmtree(folder)  # a plant on a folder unpacked anew (gone: unpacked again) ...
    with FmuPlant("RotaryPendulum", version) as fresh:
        assert fresh._unzip_dir != folder
        assert _run(fresh) == reused == both[0]  # ... gives the same numbers


def test_a_rebuilt_file_is_unpacked_anew(own_cache, tmp_path):
    copy = tmp_path / "RotaryPendulum.fmu"
    shutil.copyfile(fmu_path("RotaryPendulum", 2), copy)
    first = own_cache.acquire(copy)
    assert own_cache.acquire(copy) == first
    replacement = tmp_path / "new.fmu"
    shutil.copyfile(copy, replacement)
    os.replace(replacement, copy)  # a new file under the same name, as a build writes it
    assert own_cache.acquire(copy) != first


def test_only_the_kept_number_of_unused_folders_stays(own_cache, tmp_path, monkeypatch):
    monkeypatch.setattr(unpacked, "KEPT", 2)
    source = fmu_path("RotaryPendulum", 2)
    copies = []
    for i in range(4):
        copies.append(tmp_path / f"P{i}.fmu")
        shutil.copyfile(source, copies[-1])
    folders = [own_cache.acquire(c) for c in copies]
    in_use = folders[0]
    for folder in folders[1:]:
        assert own_cache.release(folder)
    assert [Path(f).is_dir() for f in folders] == [True, False, True, True]  # the oldest unused one went
    assert own_cache.release(in_use)
    assert [Path(f).is_dir() for f in folders] == [False, False, True, True]
    assert not own_cache.release(str(tmp_path))  # not one of these: the caller deletes it


def test_a_forked_child_unpacks_its_own(own_cache):
    parent = own_cache.acquire(fmu_path("RotaryPendulum", 2))
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:
        try:
            child = own_cache.acquire(fmu_path("RotaryPendulum", 2))
            os.write(write, child.encode())
        except BaseException as exc:
            os.write(write, repr(exc).encode())
        finally:
            os._exit(0)
    os.close(write)
    child = os.read(read, 4096).decode()
    os.close(read)
    os.waitpid(pid, 0)
    assert child.startswith("/") and child != parent and Path(parent).is_dir(), child
    shutil.rmtree(Path(child).parent)  # the child's own folder (it left by os._exit, without its atexit)
