"""The bench's own FMU cache: the stamp holds the archive's SHA-256 and is checked before an FMU
is loaded or called up to date; a read-only folder that is up to date serves runs; a killed build
leaves no lock held and its leftovers are removed; per-process extraction folders."""

from __future__ import annotations

import os
import shutil
import signal
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from afc_hil.cli import main
from plant_emulators.fmu.build import (FmuCacheError, build_fmu, file_sha256, fmu_file, is_up_to_date, read_stamp,
                                       stale_reason, sources_digest)
from plant_emulators.fmu.errors import FmuFileError
from plant_emulators.fmu.extract_root import bench_temp_root, fresh_folder, process_folder, remove_stale
from plant_emulators.fmu.locate import FMU_DIR_ENV, fmu_path
from tests.process_groups import wait_until

ROOT = Path(__file__).resolve().parents[2]
PLANT = "TankProcess"
EXPERIMENT = ROOT / "experiments" / "p97_tank_iafc.toml"  # backend fmu2: loads fmi2/TankProcess.fmu


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Path:
    """A folder with TankProcess built for FMI 2 (the experiment's back end)."""
    out = tmp_path_factory.mktemp("fmus")
    assert build_fmu(PLANT, out, 2).built
    return out


def _copy(built: Path, dest: Path) -> Path:
    shutil.copytree(built, dest, ignore=shutil.ignore_patterns(".build.lock"))
    return dest


def _replace_with_a_changed_archive(fmu: Path) -> None:
    """Rewrite ``fmu`` as a valid archive with one more member: other bytes, same stamp."""
    rewritten = fmu.with_name("rewritten.zip")
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(rewritten, "w") as dst:
        for item in src.infolist():
            dst.writestr(item, src.read(item))
        dst.writestr("documentation/planted.txt", "not built by the bench")
    os.replace(rewritten, fmu)


def _read_only(folder: Path) -> None:
    for path in (folder, *folder.rglob("*")):
        path.chmod(path.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))


def _writable(folder: Path) -> None:
    for path in (folder, *folder.rglob("*")):
        path.chmod(path.stat().st_mode | stat.S_IWUSR)


def _cli_without_privileges(*args: str, env: dict) -> subprocess.CompletedProcess:
    """The CLI in a child that file permissions bind (root's capabilities dropped with setpriv)."""
    prefix = []
    if os.geteuid() == 0:
        if shutil.which("setpriv") is None:
            pytest.skip("running as root without setpriv: a chmod a-w folder would still be writable")
        prefix = ["setpriv", "--bounding-set=-all", "--inh-caps=-all"]
    return subprocess.run([*prefix, sys.executable, "-m", "afc_hil.cli", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)


def test_the_stamp_holds_the_sources_hash_and_the_built_archives_sha256(built):
    fmu = fmu_file(built, PLANT, 2)
    recorded = read_stamp(fmu.with_name(fmu.name + ".stamp"))
    assert recorded == {"sources_sha256": sources_digest(PLANT, 2), "fmu_sha256": file_sha256(fmu)}
    assert is_up_to_date(PLANT, built, 2) and not build_fmu(PLANT, built, 2).built


def test_a_replaced_fmu_under_an_intact_stamp_is_not_up_to_date_and_is_rebuilt(built, tmp_path, capsys):
    folder = _copy(built, tmp_path / "fmus")
    fmu = fmu_file(folder, PLANT, 2)
    _replace_with_a_changed_archive(fmu)
    planted = file_sha256(fmu)
    assert "sha256 differs" in stale_reason(fmu, sources_digest(PLANT, 2))
    with pytest.raises(FmuFileError, match="not the one built"):  # looked up without building: refused
        fmu_path(PLANT, 2, build_missing=False, fmu_dir=folder)
    assert main(["fmus", "build", "--out", str(folder), "--plant", PLANT]) == 0
    out = capsys.readouterr().out
    assert f"built      {fmu}" in out and f"up to date {fmu}" not in out
    assert file_sha256(fmu) != planted and is_up_to_date(PLANT, folder, 2)
    with zipfile.ZipFile(fmu) as zf:
        assert "documentation/planted.txt" not in zf.namelist()


def _run_from_read_only(folder: Path, tmp_path: Path) -> subprocess.CompletedProcess:
    """``afc-hil run`` (1 s, out in ``tmp_path/run``) with ``folder`` made read-only as the FMU
    folder, by a child that file permissions bind; ``tmp_path`` writable again afterwards."""
    _read_only(folder)
    try:
        return _cli_without_privileges("run", str(EXPERIMENT), "--out", str(tmp_path / "run"), "--duration", "1",
                                       env={**os.environ, FMU_DIR_ENV: str(folder)})
    finally:
        _writable(tmp_path)


def test_a_stamp_in_the_old_one_line_format_is_not_trusted(built, tmp_path):
    folder = _copy(built, tmp_path / "fmus")
    fmu = fmu_file(folder, PLANT, 2)
    fmu.with_name(fmu.name + ".stamp").write_text(sources_digest(PLANT, 2) + "\n")
    assert not is_up_to_date(PLANT, folder, 2)
    assert build_fmu(PLANT, folder, 2).built and is_up_to_date(PLANT, folder, 2)


def test_a_read_only_up_to_date_folder_serves_a_run_and_nothing_is_written_into_it(built, tmp_path):
    folder = _copy(built, tmp_path / "fmus")
    before = sorted(p.relative_to(folder) for p in folder.rglob("*"))
    done = _run_from_read_only(folder, tmp_path)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    assert sorted(p.relative_to(folder) for p in folder.rglob("*")) == before  # no lock file, no stamp rewritten
    assert (tmp_path / "run" / "metrics.json").stat().st_size > 0


def test_a_read_only_folder_holding_a_replaced_fmu_refuses_the_run_in_one_line(built, tmp_path):
    folder = _copy(built, tmp_path / "fmus")
    fmu = fmu_file(folder, PLANT, 2)
    _replace_with_a_changed_archive(fmu)
    done = _run_from_read_only(folder, tmp_path)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and str(fmu) in lines[0] and "sha256 differs" in lines[0], done.stderr
    assert "cannot be written to rebuild it" in lines[0]
    assert not (tmp_path / "run").exists()


def test_build_fmu_raises_the_cache_error_for_a_stale_fmu_in_a_read_only_folder(built, tmp_path):
    folder = _copy(built, tmp_path / "fmus")
    _replace_with_a_changed_archive(fmu_file(folder, PLANT, 2))
    _read_only(folder)
    code = ("import sys; from pathlib import Path; from plant_emulators.fmu.build import FmuCacheError, build_fmu\n"
            f"try:\n    build_fmu({PLANT!r}, Path({str(folder)!r}), 2)\nexcept FmuCacheError as e:\n"
            "    print('refused:', e); sys.exit(3)\n")
    prefix = ["setpriv", "--bounding-set=-all", "--inh-caps=-all"] if os.geteuid() == 0 else []
    if prefix and shutil.which("setpriv") is None:
        pytest.skip("running as root without setpriv")
    try:
        done = subprocess.run([*prefix, sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                              timeout=300)
    finally:
        _writable(tmp_path)
    assert done.returncode == 3 and "refused:" in done.stdout, (done.stdout, done.stderr)
    assert issubclass(FmuCacheError, FmuFileError)  # so a run reports it as one line


def test_a_killed_build_leaves_no_lock_held_and_its_leftovers_are_removed_by_the_next_build(tmp_path):
    folder = tmp_path / "fmus"
    builder = subprocess.Popen([sys.executable, "-c", (
        "from pathlib import Path; from plant_emulators.fmu.build import build_fmu; "
        f"build_fmu({PLANT!r}, Path({str(folder)!r}), 3)")], cwd=ROOT, start_new_session=True)
    root = bench_temp_root()
    try:  # its staging folder exists once it compiles
        assert wait_until(lambda: any(root.glob(f"build-{builder.pid}-*/*/sources")), 120)
    finally:
        os.killpg(builder.pid, signal.SIGKILL)
        builder.wait()
    staging = list(root.glob(f"build-{builder.pid}-*"))
    assert staging  # left behind by the kill
    dead_part = fmu_file(folder, PLANT, 3).with_name(f"{PLANT}.fmu.{builder.pid}.part")
    dead_part.parent.mkdir(parents=True, exist_ok=True)
    dead_part.write_bytes(b"half an archive")  # as a kill during the zip leaves it
    next_build = subprocess.run([sys.executable, "-c", (
        "from pathlib import Path; from plant_emulators.fmu.build import build_fmu; "
        f"print(build_fmu({PLANT!r}, Path({str(folder)!r}), 3).built)")], cwd=ROOT, capture_output=True,
        text=True, timeout=300)  # would wait for ever if the lock were still held
    assert next_build.returncode == 0 and next_build.stdout.strip() == "True", next_build.stderr
    assert not any(p.exists() for p in staging) and not dead_part.exists()
    assert is_up_to_date(PLANT, folder, 3)


def test_extraction_folders_are_per_process_removed_at_exit_and_stale_ones_when_their_process_is_gone():
    mine = Path(fresh_folder())  # this process's folder made (and its first clean-up done) first
    script = ("import sys; from plant_emulators.fmu.extract_root import fresh_folder; "
              "print(fresh_folder(prefix='Tank-'), flush=True); sys.stdin.readline()")
    ended = subprocess.Popen([sys.executable, "-c", script], cwd=ROOT, stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, text=True)
    ended_folder = Path(ended.stdout.readline().strip())
    assert ended_folder.is_dir() and ended_folder.parent.name.startswith(f"fmu-{ended.pid}-")
    ended.communicate("\n", timeout=60)
    assert ended.returncode == 0 and not ended_folder.parent.exists()  # removed at exit (atexit)

    killed = subprocess.Popen([sys.executable, "-c", script], cwd=ROOT, stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True)
    killed_folder = Path(killed.stdout.readline().strip())
    killed.kill()
    killed.wait()
    assert killed_folder.is_dir()  # a SIGKILL runs no atexit
    assert killed_folder.parent in remove_stale() and not killed_folder.parent.exists()
    assert mine.is_dir() and mine.parent == process_folder()  # a live process's folder stays
    assert bench_temp_root().stat().st_mode & 0o077 == 0  # the user's own


def test_a_reused_pid_is_not_taken_for_the_dead_process(tmp_path):
    me = process_folder()
    pid = os.getpid()
    impostor = tmp_path / f"fmu-{pid}-1"  # this pid, another start time: a dead process's folder
    impostor.mkdir()
    assert remove_stale(tmp_path) == [impostor] and me.is_dir()


def test_a_temporary_root_someone_else_made_is_refused_in_one_line(tmp_path, monkeypatch):
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / f"afc-hil-{os.getuid()}").symlink_to(tmp_path / "elsewhere")
    with pytest.raises(FmuFileError, match="not a folder of yours"):
        bench_temp_root()
    (tmp_path / f"afc-hil-{os.getuid()}").unlink()
    (tmp_path / f"afc-hil-{os.getuid()}").mkdir(mode=0o777)
    os.chmod(tmp_path / f"afc-hil-{os.getuid()}", 0o777)
    with pytest.raises(FmuFileError, match="only you may write"):
        bench_temp_root()
