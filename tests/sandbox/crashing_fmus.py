"""Build FMUs that crash on purpose (sources/crashing.c on the toy FMU's FMI entry points of
tests/fmu_import/sources/, with StateSpace2's model description)::

    path = build_crashing_fmu("segv", 2, out_dir)    # signal 11 in the doStep after 0.05 s

Modes (:data:`MODES`): ``segv``, ``abort``, ``exit``, ``hang`` (in doStep), ``instantiate`` (a segfault
while instantiated), ``truncated`` (a working model whose library is cut to a tenth), ``working`` (no crash:
x1' = −x1 by explicit Euler in each doStep).
"""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "fmu_import"))
from toy_fmus import HEADERS, PLATFORM, SOURCES, model_description  # noqa: E402

HERE = Path(__file__).resolve().parent / "sources"
#: mode -> the CRASH macro of crashing.c (0: no crash).
MODES = {"segv": 1, "abort": 2, "exit": 3, "instantiate": 4, "hang": 5, "truncated": 0, "working": 0}
MODEL = "StateSpace2"  # the model identifier the description names (the library's name)


def build_crashing_fmu(mode: str, fmi_version: int, out_dir: Path) -> Path:
    """Compile crashing.c in ``mode`` for FMI ``fmi_version``; zip as ``out_dir/<mode>-fmi<v>.fmu``."""
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    library = folder / f"{mode}-{fmi_version}.so"
    sources = [HERE / "crashing.c", SOURCES / "toy.c", SOURCES / f"fmi{fmi_version}_toy.c",
               SOURCES / f"fmi{fmi_version}_unsupported.c"]
    subprocess.run(["gcc", "-shared", "-fPIC", "-O1", "-std=c99", f"-DCRASH={MODES[mode]}", f"-I{HEADERS}",
                    f"-I{SOURCES}", "-o", str(library), *map(str, sources), "-lm"],
                   check=True, capture_output=True, text=True)
    binary = library.read_bytes()
    if mode == "truncated":
        binary = binary[:len(binary) // 10]
    path = folder / f"{mode}-fmi{fmi_version}.fmu"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("modelDescription.xml", model_description(MODEL, fmi_version))
        archive.writestr(f"binaries/{PLATFORM[fmi_version]}/{MODEL}.so", binary)
    library.unlink()
    return path
