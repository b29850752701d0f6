"""Files that appear whole or not at all (afc_hil.sessions.atomic)."""

from __future__ import annotations

import pytest

from afc_hil.sessions.atomic import atomic_path, atomic_write_text, is_partial, remove_partials, staging_folder


def test_a_file_appears_only_when_written_whole_and_keeps_its_suffix(tmp_path):
    target = tmp_path / "figure.png"
    target.write_text("old")
    with atomic_path(target) as temporary:
        assert temporary.parent == tmp_path and temporary.suffix == ".png" and is_partial(temporary)
        temporary.write_text("new")
        assert target.read_text() == "old"
    assert target.read_text() == "new" and [p.name for p in tmp_path.iterdir()] == ["figure.png"]


@pytest.mark.parametrize("stop", [KeyboardInterrupt, SystemExit, RuntimeError])
def test_an_interrupted_write_leaves_the_old_file_and_no_temporary(tmp_path, stop):
    target = tmp_path / "metrics.json"
    target.write_text("old")
    with pytest.raises(stop):
        with atomic_path(target) as temporary:
            temporary.write_text("half")
            raise stop()
    assert target.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["metrics.json"]


def test_a_staging_folder_moves_its_files_in_and_vanishes(tmp_path):
    (tmp_path / "report.md").write_text("old")
    with staging_folder(tmp_path) as stage:
        (stage / "report.md").write_text("new md")
        (stage / "report.html").write_text("new html")
        assert (tmp_path / "report.md").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.html", "report.md"]
    assert (tmp_path / "report.md").read_text() == "new md"
    with pytest.raises(KeyboardInterrupt):
        with staging_folder(tmp_path) as stage:
            (stage / "report.md").write_text("half")
            raise KeyboardInterrupt
    assert (tmp_path / "report.md").read_text() == "new md" and len(list(tmp_path.iterdir())) == 2


def test_remove_partials_removes_only_temporaries(tmp_path):
    atomic_write_text(tmp_path / "keep.json", "{}")
    (tmp_path / ".keep.partial-1-ab.json").write_text("left by a killed writer")
    (tmp_path / ".staging.partial-2-cd").mkdir()
    (tmp_path / ".hidden").write_text("not ours")
    removed = remove_partials(tmp_path)
    assert len(removed) == 2 and sorted(p.name for p in tmp_path.iterdir()) == [".hidden", "keep.json"]
