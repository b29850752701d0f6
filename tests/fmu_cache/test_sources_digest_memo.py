"""An FMU's sources digest is remembered only for files that had settled when hashed, and is
computed again when any file is not the one it was (plant_emulators/fmu/build.py)."""

from __future__ import annotations

import shutil
import time
from pathlib import Path

import pytest

from plant_emulators.fmu import build
from plant_emulators.fmu.build import sources_digest, sources_root


@pytest.fixture
def sources(tmp_path, monkeypatch) -> Path:
    """A copy of the framework and the pendulum's sources, and an empty memo."""
    root = tmp_path / "fmus"
    for part in ("framework", "RotaryPendulum"):
        shutil.copytree(sources_root() / part, root / part)
    monkeypatch.setattr(build, "_DIGESTS", {})
    monkeypatch.setattr(build, "_LISTINGS", {})
    return root


def _fresh(root: Path) -> str:
    """The digest computed from the files, whatever is remembered."""
    saved = dict(build._DIGESTS)
    build._DIGESTS.clear()
    try:
        return sources_digest("RotaryPendulum", 2, root)
    finally:
        build._DIGESTS.update(saved)


def _rewrite_same_size(path: Path) -> None:
    """Other bytes of the same length: the file's first lower-case letter made upper-case."""
    text = bytearray(path.read_bytes())
    at = next(i for i, byte in enumerate(text) if 97 <= byte <= 122)
    text[at] -= 32
    path.write_bytes(bytes(text))


def test_settled_sources_are_hashed_once_and_a_changed_file_again(sources, monkeypatch):
    time.sleep(build.SETTLED_S + 0.1)
    first = sources_digest("RotaryPendulum", 2, sources)
    assert first == _fresh(sources) and len(build._DIGESTS) == 1
    with monkeypatch.context() as m:
        m.setattr(Path, "read_bytes", lambda self: pytest.fail(f"{self} read again"))
        assert sources_digest("RotaryPendulum", 2, sources) == first
    model = sources / "RotaryPendulum" / "model.c"
    _rewrite_same_size(model)  # same size; its times move
    changed = sources_digest("RotaryPendulum", 2, sources)
    assert changed != first and changed == _fresh(sources)


def test_sources_changed_just_before_hashing_are_not_remembered(sources):
    digest = sources_digest("RotaryPendulum", 2, sources)  # copied a moment ago: not settled
    assert build._DIGESTS == {}
    model = sources / "RotaryPendulum" / "model.c"
    _rewrite_same_size(model)  # within the same clock tick its times might not move at all
    assert sources_digest("RotaryPendulum", 2, sources) != digest


def test_a_new_source_file_changes_the_digest(sources):
    time.sleep(build.SETTLED_S + 0.1)
    first = sources_digest("RotaryPendulum", 2, sources)
    (sources / "RotaryPendulum" / "extra.h").write_text("/* a new header */\n")
    assert sources_digest("RotaryPendulum", 2, sources) != first


def test_a_settled_listing_is_not_made_again_and_a_removed_file_is_seen(sources, monkeypatch):
    time.sleep(build.SETTLED_S + 0.1)
    first = sources_digest("RotaryPendulum", 2, sources)
    assert len(build._LISTINGS) == 1
    with monkeypatch.context() as m:
        m.setattr(Path, "glob", lambda self, pattern: pytest.fail(f"{self} listed again"))
        assert sources_digest("RotaryPendulum", 2, sources) == first
    (sources / "RotaryPendulum" / "config.h").rename(sources / "config.h.away")  # out of the folder
    assert sources_digest("RotaryPendulum", 2, sources) != first
    assert build.source_files("RotaryPendulum", 2, sources) == [
        p for p in build.source_files("RotaryPendulum", 2, sources) if p.name != "config.h"]


def test_a_listing_of_a_folder_just_changed_is_not_remembered(sources):
    sources_digest("RotaryPendulum", 2, sources)  # the folders were written a moment ago
    assert build._LISTINGS == {}


def test_has_sources_is_membership_of_plant_names(sources):
    names = build.plant_names(sources)
    assert names == ["RotaryPendulum"]
    for name in ("RotaryPendulum", "framework", "CartPole", "", ".", "..", "RotaryPendulum/.", "../fmus/RotaryPendulum"):
        assert build.has_sources(name, sources) == (name in names), name
