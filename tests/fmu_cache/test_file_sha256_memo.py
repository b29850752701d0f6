"""A file's SHA-256 is remembered only for a file that had settled when hashed, and computed
again when the file is not the one it was (plant_emulators/fmu/stamped.py: every fresh plant
checks its FMU's bytes against the stamp)."""

from __future__ import annotations

import hashlib
import os
import time

import pytest

from plant_emulators.fmu import stamped
from plant_emulators.fmu.stamped import SETTLED_S, file_sha256


@pytest.fixture
def memo(monkeypatch) -> dict:
    table: dict = {}
    monkeypatch.setattr(stamped, "_FILE_SHA256", table)
    return table


def _sha(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_a_settled_file_is_hashed_once_and_a_same_size_rewrite_again(tmp_path, memo, monkeypatch):
    path = tmp_path / "x.fmu"
    path.write_bytes(b"a" * 5000)
    time.sleep(SETTLED_S + 0.1)
    expected = _sha(path)
    assert file_sha256(path) == expected and len(memo) == 1
    with monkeypatch.context() as m:
        m.setattr(stamped.hashlib, "sha256", lambda *a: pytest.fail("hashed again"))
        assert file_sha256(path) == expected
    path.write_bytes(b"b" * 5000)  # the same size: its times move
    assert file_sha256(path) == _sha(path) == hashlib.sha256(b"b" * 5000).hexdigest()


def test_a_file_just_written_is_not_remembered(tmp_path, memo):
    path = tmp_path / "x.fmu"
    path.write_bytes(b"a" * 5000)
    assert file_sha256(path) == _sha(path)
    assert memo == {}


def test_a_replaced_file_is_hashed_again(tmp_path, memo):
    path, other = tmp_path / "x.fmu", tmp_path / "y.fmu"
    path.write_bytes(b"a" * 5000)
    other.write_bytes(b"c" * 5000)
    time.sleep(SETTLED_S + 0.1)
    assert file_sha256(path) == _sha(path)
    os.replace(other, path)  # another inode under the same name, with old times
    assert file_sha256(path) == hashlib.sha256(b"c" * 5000).hexdigest()
