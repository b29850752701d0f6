"""A user's controller module is loaded only from a path the user names: ``python_path``
(relative to the experiment file) or the Python path (installed packages, ``PYTHONPATH``). A
module only the working folder holds is refused with one line naming ``python_path``, whether
the bench runs as ``python -m afc_hil.cli`` (the working folder first on ``sys.path``) or not."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
MODULE = "from afc_hil.controllers.rotary_pendulum.lqr import LqrBalance as MinePd\nMINE_LOADED = True\n"


def _files(folder: Path, python_path: str | None) -> Path:
    """``folder/mine.py`` and ``folder/exp/mine_lqr.toml``: p97_rip_lqr with its controller named
    ``mine:MinePd`` (with ``python_path`` when given)."""
    (folder / "mine.py").write_text(MODULE)
    (folder / "exp").mkdir()
    text = (ROOT / "experiments" / "p97_rip_lqr.toml").read_text()
    named = 'class = "mine:MinePd"' + (f'\npython_path = "{python_path}"' if python_path is not None else "")
    assert 'id = "rip_lqr"' in text
    path = folder / "exp" / "mine_lqr.toml"
    path.write_text(text.replace('id = "rip_lqr"', named, 1))
    return path


def _run(folder: Path, path: Path, *extra: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run([sys.executable, "-m", "afc_hil.cli", "run", str(path), "--duration", "0.05",
                           "--out", str(folder / "out"), *extra], cwd=folder, env=env, capture_output=True,
                          text=True, timeout=300)


def test_a_module_only_in_the_working_folder_is_refused_naming_python_path(tmp_path):
    done = _run(tmp_path, _files(tmp_path, None))
    assert done.returncode == 2, done.stderr
    line = done.stderr.strip().splitlines()[-1]
    assert "'mine' is found only in the working folder" in line and "python_path" in line, line
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("python_path", ["..", "ABS"])
def test_the_same_module_named_with_python_path_runs(tmp_path, python_path):
    path = _files(tmp_path, str(tmp_path) if python_path == "ABS" else python_path)  # relative to the file
    done = _run(tmp_path, path)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "out" / "metrics.json").is_file()


def test_a_module_on_pythonpath_is_still_found(tmp_path):
    path = _files(tmp_path, None)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(ROOT)])}
    done = subprocess.run([sys.executable, "-m", "afc_hil.cli", "run", str(path), "--duration", "0.05",
                           "--out", str(tmp_path / "out")], cwd=tmp_path / "exp", env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
