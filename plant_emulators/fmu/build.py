"""Build the plant FMUs from their C sources (docs/fmus.md, "Building").

``build_fmu("CartPole", out_dir, fmi_version=2)`` generates ``variables.h`` and the model
description from ``fmus/CartPole/variables.toml``, compiles the framework and the model with
the system C compiler ``cc`` (headers from fmpy's ``c-code`` folder), and writes
``out_dir/fmi2/CartPole.fmu``: a zip with ``modelDescription.xml``, the shared library and
``sources/`` (everything needed to rebuild it elsewhere). A stamp file next to the archive
holds a hash of every input; an FMU whose stamp matches is not rebuilt.
"""

from __future__ import annotations

import fcntl
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import fmpy

from .. import variables
from ..variables import PlantSpec, read_table
from . import codegen

FMI_HEADERS_DIR = Path(fmpy.__file__).resolve().parent / "c-code"
#: Compiler flags: no fused multiply-add (Python cannot do it), no -ffast-math.
CFLAGS = ("-O2", "-ffp-contract=off", "-fPIC", "-shared", "-std=c99", "-Wall")
LIBS = ("-lm",)
FMI_VERSIONS = (2, 3)
_ENTRY_POINTS = {2: "fmi2Functions.c", 3: "fmi3Functions.c"}
_HEADERS = {
    2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
    3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"),
}
_PLATFORM = {2: "linux64", 3: "x86_64-linux"}


class FmuBuildError(RuntimeError):
    """An FMU could not be built (the compiler's messages are in the text)."""


@dataclass(frozen=True)
class BuildResult:
    """What :func:`build_fmu` did: ``built`` is False when the FMU was up to date."""

    name: str
    fmi_version: int
    path: Path
    built: bool


def sources_root(source_dir: Path | None = None) -> Path:
    """``source_dir``, or (None) the plants' sources root ``plant_emulators.variables.FMU_SOURCE_DIR``
    as it is at the call: the one folder where plant ``Name``'s sources are ``<root>/<Name>/``
    (the same root the variables tables are read from)."""
    return Path(source_dir) if source_dir is not None else Path(variables.FMU_SOURCE_DIR)


def plant_names(source_dir: Path | None = None) -> list[str]:
    """The plants with C sources: every ``<source_dir>/<Name>/`` holding a ``variables.toml``
    (the folder's name is the plant's name; default root: :func:`sources_root`)."""
    return sorted(p.parent.name for p in sources_root(source_dir).glob("*/variables.toml"))


def fmu_file(out_dir: Path, name: str, fmi_version: int) -> Path:
    """Where the archive of ``name`` goes: ``out_dir/fmi<version>/<name>.fmu``."""
    _check_version(fmi_version)
    return Path(out_dir) / f"fmi{fmi_version}" / f"{name}.fmu"


def _check_version(fmi_version: int) -> None:
    if fmi_version not in FMI_VERSIONS:
        raise ValueError(f"fmi_version must be one of {FMI_VERSIONS}, got {fmi_version!r}")


def _model_dir(name: str, source_dir: Path | None) -> Path:
    folder = sources_root(source_dir) / name
    if not (folder / "variables.toml").is_file():
        raise KeyError(f"no plant {name!r}: {folder / 'variables.toml'} does not exist "
                       f"(plants with sources: {plant_names(source_dir)})")
    return folder


def _c_files(folder: Path, exclude: Iterable[str] = ()) -> list[Path]:
    skip = set(exclude)
    return sorted(p for p in folder.glob("*.[ch]") if p.name not in skip and p.name != "variables.h")


def source_files(name: str, fmi_version: int, source_dir: Path | None = None) -> list[Path]:
    """The hand-written C files of one FMU: the framework's (with one FMI version's entry
    points) and the model folder's ``*.c``/``*.h``."""
    other = _ENTRY_POINTS[5 - fmi_version]
    framework = sources_root(source_dir) / "framework"
    return _c_files(framework, exclude=[other]) + _c_files(_model_dir(name, source_dir))


def sources_digest(name: str, fmi_version: int, source_dir: Path | None = None) -> str:
    """SHA-256 over everything that goes into one FMU: the table, the C sources, the code
    generator and this module, the compiler flags and the FMI headers."""
    h = hashlib.sha256()
    inputs = [_model_dir(name, source_dir) / "variables.toml", *source_files(name, fmi_version, source_dir),
              Path(codegen.__file__), Path(__file__),
              *(FMI_HEADERS_DIR / f for f in _HEADERS[fmi_version])]
    for path in inputs:
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    h.update(" ".join((*CFLAGS, *LIBS, str(fmi_version))).encode())
    return h.hexdigest()


def _stamp(fmu: Path) -> Path:
    return fmu.with_name(fmu.name + ".stamp")


def is_up_to_date(name: str, out_dir: Path, fmi_version: int, source_dir: Path | None = None) -> bool:
    """True if ``out_dir/fmi<v>/<name>.fmu`` exists and was built from the current sources."""
    return _stamp_matches(fmu_file(out_dir, name, fmi_version), sources_digest(name, fmi_version, source_dir))


def _stamp_matches(fmu: Path, digest: str) -> bool:
    """True if ``fmu`` exists and its stamp holds ``digest``."""
    stamp = _stamp(fmu)
    return fmu.is_file() and stamp.is_file() and stamp.read_text().strip() == digest


@contextmanager
def _locked(out_dir: Path) -> Iterator[None]:
    """Serialize builds into one folder (several test sessions may build at once)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    with open(out_dir / ".build.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def build_fmu(name: str, out_dir: Path, fmi_version: int = 2, force: bool = False,
              source_dir: Path | None = None) -> BuildResult:
    """Build ``out_dir/fmi<fmi_version>/<name>.fmu`` unless it is up to date.

    ``source_dir`` holds ``framework/`` and ``<name>/`` (default: :func:`sources_root`, the
    repository's ``fmus/``);
    ``force`` rebuilds even an up-to-date FMU.

    Raises
    ------
    FmuBuildError
        If the compiler fails; the message holds its output.
    KeyError
        If there is no ``fmus/<name>/variables.toml``.
    """
    out_dir = Path(out_dir)
    fmu = fmu_file(out_dir, name, fmi_version)
    with _locked(out_dir):
        digest = sources_digest(name, fmi_version, source_dir)  # once: the check and the stamp
        if not force and _stamp_matches(fmu, digest):
            return BuildResult(name, fmi_version, fmu, built=False)
        spec = read_table(_model_dir(name, source_dir) / "variables.toml")
        if spec.name != name:
            raise FmuBuildError(f"{spec.source}: [model] name {spec.name!r} differs from its folder {name!r}")
        fmu.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(prefix=f"afc-hil-{name}-") as tmp:
            staged = _stage(spec, Path(tmp), fmi_version, digest, source_dir)
            _compile(staged, spec.name, fmi_version)
            partial = fmu.with_name(fmu.name + f".{os.getpid()}.part")
            _zip(staged, partial)
            os.replace(partial, fmu)
        _stamp(fmu).write_text(digest + "\n")
    return BuildResult(name, fmi_version, fmu, built=True)


def build_all(out_dir: Path, names: Sequence[str] | None = None, fmi_versions: Sequence[int] = FMI_VERSIONS,
              source_dir: Path | None = None) -> list[BuildResult]:
    """Build every plant of ``names`` (default: all with sources) for each FMI version."""
    names = names or plant_names(source_dir)
    return [build_fmu(n, out_dir, v, source_dir=source_dir) for n in names for v in fmi_versions]


def _stage(spec: PlantSpec, root: Path, fmi_version: int, digest: str, source_dir: Path | None) -> Path:
    """Lay out the FMU's tree under ``root``: sources/ (with generated files) and the XML."""
    sources = root / "sources"
    sources.mkdir(parents=True)
    for path in source_files(spec.source.parent.name, fmi_version, source_dir):
        shutil.copy2(path, sources / path.name)
    for header in _HEADERS[fmi_version]:
        shutil.copy2(FMI_HEADERS_DIR / header, sources / header)
    token = codegen.instantiation_token(digest)
    (sources / "variables.h").write_text(codegen.variables_header(spec, token))
    c_files = sorted(p.name for p in sources.glob("*.c"))
    if fmi_version == 2:
        xml = codegen.fmi2_model_description(spec, token, c_files)
    else:
        xml = codegen.fmi3_model_description(spec, token)
        (sources / "buildDescription.xml").write_text(codegen.fmi3_build_description(spec, c_files))
    (root / "modelDescription.xml").write_text(xml)
    return root


def _compile(root: Path, name: str, fmi_version: int) -> None:
    sources = root / "sources"
    binary = root / "binaries" / _PLATFORM[fmi_version] / f"{name}.so"
    binary.parent.mkdir(parents=True)
    compiler = os.environ.get("CC", "cc")
    cmd = [compiler, *CFLAGS, f"-I{sources}", "-o", str(binary),
           *sorted(str(p) for p in sources.glob("*.c")), *LIBS]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True)
    except FileNotFoundError:
        raise FmuBuildError(f"{name}: no C compiler {compiler!r} found (set CC or install cc)") from None
    if done.returncode != 0:
        raise FmuBuildError(f"{name} (FMI {fmi_version}): {' '.join(cmd)}\n{done.stderr}")
    if done.stderr.strip():
        print(f"{name} (FMI {fmi_version}) compiler warnings:\n{done.stderr}", file=sys.stderr)


def _zip(root: Path, target: Path) -> None:
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as zf:
        for path in sorted(root.rglob("*")):
            if path.is_file():
                zf.write(path, path.relative_to(root).as_posix())
