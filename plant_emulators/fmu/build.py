"""Build the plant FMUs from their C sources (docs/fmus.md, "Building").

``build_fmu("CartPole", out_dir, fmi_version=2)`` generates ``variables.h`` and the model
description from ``fmus/CartPole/variables.toml``, compiles the framework and the model with
the system C compiler ``cc`` (headers from fmpy's ``c-code`` folder), and writes
``out_dir/fmi2/CartPole.fmu``: a zip with ``modelDescription.xml``, the shared library and
``sources/`` (everything needed to rebuild it elsewhere). A stamp file next to the archive
holds a hash of every input and the SHA-256 of the archive built from them; an FMU is up to
date (not rebuilt, and loaded) only if both match: a replaced ``.fmu`` under an intact stamp
is rebuilt where the folder is writable, and refused in one line where it is not.

The stamp is checked before anything is opened for writing, so an up-to-date read-only folder
(a shared installation) serves runs. A build holds an ``flock`` on ``<out_dir>/.build.lock``
(released by the kernel if the builder dies), stages its tree in its process's folder under
the bench's temporary root (:mod:`.extract_root`; a killed build's folder is removed by the
next bench process) and writes the archive as ``<Name>.fmu.<pid>.part`` renamed into place; a
killed build's ``.part`` files are removed by the next build into that folder.
"""

from __future__ import annotations

import errno
import os
import shutil
import time
import zipfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import fmpy

from .. import variables
from ..variables import PlantSpec, read_table
from . import codegen
from .errors import FmuFileError
from .extract_root import fresh_folder, process_start
from .stamped import (CFLAGS, LIBS, FmuBuildError, _locked, _stamp, compile_library, file_sha256, files_digest,  # noqa: F401
                      SETTLED_S, identity, read_stamp, settled, stale_reason, stamp_text)

FMI_HEADERS_DIR = Path(fmpy.__file__).resolve().parent / "c-code"
FMI_VERSIONS = (2, 3)
_ENTRY_POINTS = {2: "fmi2Functions.c", 3: "fmi3Functions.c"}
_HEADERS = {
    2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
    3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"),
}
_PLATFORM = {2: "linux64", 3: "x86_64-linux"}


class FmuCacheError(FmuFileError):
    """A bench FMU is not up to date (or was replaced) and its folder cannot be written to
    rebuild it; the message names the file, what is wrong and what to do."""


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


def has_sources(name: str, source_dir: Path | None = None) -> bool:
    """``name in plant_names(source_dir)``, without listing the root (every fresh plant asks)."""
    return (bool(name) and name not in (".", "..") and "/" not in name
            and os.path.isfile(os.path.join(sources_root(source_dir), name, "variables.toml")))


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


def _digest_inputs(name: str, fmi_version: int, source_dir: Path | None) -> tuple[Path, ...]:
    """What :func:`sources_digest` hashes, in order: the table, :func:`source_files`, the code
    generator and this module, the FMI headers. The folders' listing is remembered by their
    identities (as the digests, :data:`_DIGESTS`): a file added to or removed from either folder
    changes its modification time; a listing made less than ``SETTLED_S`` after a folder
    changed is not remembered."""
    folders = (str(sources_root(source_dir) / "framework"), str(sources_root(source_dir) / name))
    try:
        key = (name, fmi_version, *(identity(os.stat(f)) for f in folders))
    except FileNotFoundError:
        key = None
    inputs = _LISTINGS.get(key) if key is not None else None
    if inputs is None:
        listed_at_ns = time.time_ns()
        inputs = (_model_dir(name, source_dir) / "variables.toml", *source_files(name, fmi_version, source_dir),
                  Path(codegen.__file__), Path(__file__), *(FMI_HEADERS_DIR / f for f in _HEADERS[fmi_version]))
        if key is not None and all(settled(k, listed_at_ns) for k in key[2:]):
            if len(_LISTINGS) >= 64:
                _LISTINGS.clear()
            _LISTINGS[key] = inputs
    return inputs


def sources_digest(name: str, fmi_version: int, source_dir: Path | None = None) -> str:
    """SHA-256 over everything that goes into one FMU: the table, the C sources, the code
    generator and this module, the compiler flags and the FMI headers.

    The files are read and hashed again only when one of them may not be the file it was:
    every fresh plant locates its FMU, and reading its dozen sources was ~0.5 ms of that. A
    digest is remembered (per process, :data:`_DIGESTS`) with each file's identity: device,
    inode, size, modification and status-change time. A write or a ``touch`` moves the
    status-change time, which no user can set back; but file times advance by the kernel's
    clock tick, so a file changed less than :data:`~.stamped.SETTLED_S` before it was hashed might be
    changed again with the same times: such a digest is not remembered (git's "racily clean"
    rule).
    """
    inputs = _digest_inputs(name, fmi_version, source_dir)
    stats = tuple(map(os.stat, inputs))
    key = (fmi_version, *((path, *identity(st)) for path, st in zip(inputs, stats)))
    digest = _DIGESTS.get(key)
    if digest is None:
        hashed_at_ns = time.time_ns()
        digest = files_digest(inputs, (*CFLAGS, *LIBS, str(fmi_version)))
        if all(settled(k[1:], hashed_at_ns) for k in key[1:]):
            if len(_DIGESTS) >= 64:
                _DIGESTS.clear()
            _DIGESTS[key] = digest
    return digest


#: The digests of sources that were settled when hashed, by the files' identities (a cache:
#: what :func:`sources_digest` would compute again).
_DIGESTS: dict[tuple, str] = {}
#: The inputs of :func:`sources_digest` by (plant, FMI version, the two folders' identities).
_LISTINGS: dict[tuple, tuple[Path, ...]] = {}


def is_up_to_date(name: str, out_dir: Path, fmi_version: int, source_dir: Path | None = None) -> bool:
    """True if ``out_dir/fmi<v>/<name>.fmu`` exists, was built from the current sources and is
    the very file that build wrote (its sha256 is the stamp's)."""
    return not stale_reason(fmu_file(out_dir, name, fmi_version), sources_digest(name, fmi_version, source_dir))


def _remove_stale_parts(folder: Path) -> None:
    """Remove ``<Name>.fmu.<pid>.part`` archives whose builder is gone (a killed build)."""
    if not folder.is_dir():
        return
    for part in folder.glob("*.fmu.*.part"):
        pid = part.suffixes[-2].lstrip(".")
        if pid.isdigit() and int(pid) != os.getpid() and process_start(int(pid)) is None:
            part.unlink(missing_ok=True)


def build_fmu(name: str, out_dir: Path, fmi_version: int = 2, force: bool = False,
              source_dir: Path | None = None) -> BuildResult:
    """Build ``out_dir/fmi<fmi_version>/<name>.fmu`` unless it is up to date (:func:`stale_reason`).

    ``source_dir`` holds ``framework/`` and ``<name>/`` (default: :func:`sources_root`, the
    repository's ``fmus/``);
    ``force`` rebuilds even an up-to-date FMU. An up-to-date FMU is found without writing
    anything (a read-only folder serves).

    Raises
    ------
    FmuBuildError
        If the compiler fails; the message holds its output.
    FmuCacheError
        If the FMU must be (re)built and ``out_dir`` cannot be written.
    KeyError
        If there is no ``fmus/<name>/variables.toml``.
    """
    out_dir = Path(out_dir)
    fmu = fmu_file(out_dir, name, fmi_version)
    digest = sources_digest(name, fmi_version, source_dir)  # once: the checks and the stamp
    reason = "a rebuild was asked for" if force else stale_reason(fmu, digest)
    if not reason:
        return BuildResult(name, fmi_version, fmu, built=False)
    try:
        with _locked(out_dir):
            reason = "a rebuild was asked for" if force else stale_reason(fmu, digest)  # built meanwhile?
            if not reason:
                return BuildResult(name, fmi_version, fmu, built=False)
            _build_locked(name, fmu, fmi_version, digest, source_dir)
    except (PermissionError, IsADirectoryError, NotADirectoryError) as exc:
        raise _cannot_write(fmu, out_dir, reason, exc) from None
    except OSError as exc:
        if exc.errno not in (errno.EROFS, errno.EACCES, errno.EPERM):
            raise
        raise _cannot_write(fmu, out_dir, reason, exc) from None
    return BuildResult(name, fmi_version, fmu, built=True)


def _cannot_write(fmu: Path, out_dir: Path, reason: str, exc: OSError) -> FmuCacheError:
    return FmuCacheError(f"{fmu}: {reason}, and {out_dir} cannot be written to rebuild it "
                         f"({exc.strerror or exc}); rebuild it with `afc-hil fmus build --out {out_dir}` "
                         f"by someone who may write there, or point AFC_HIL_FMU_DIR at a writable folder")


def _build_locked(name: str, fmu: Path, fmi_version: int, digest: str, source_dir: Path | None) -> None:
    """Compile and zip ``name`` into ``fmu`` and write its stamp (the caller holds the lock)."""
    spec = read_table(_model_dir(name, source_dir) / "variables.toml")
    if spec.name != name:
        raise FmuBuildError(f"{spec.source}: [model] name {spec.name!r} differs from its folder {name!r}")
    fmu.parent.mkdir(parents=True, exist_ok=True)
    _remove_stale_parts(fmu.parent)
    tmp = Path(fresh_folder("build", prefix=f"{name}-"))
    try:
        staged = _stage(spec, tmp, fmi_version, digest, source_dir)
        _compile(staged, spec.name, fmi_version)
        partial = fmu.with_name(fmu.name + f".{os.getpid()}.part")
        try:
            _zip(staged, partial)
            sha = file_sha256(partial)
            os.replace(partial, fmu)
        finally:
            partial.unlink(missing_ok=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    stamp = _stamp(fmu)
    stamp_partial = stamp.with_name(stamp.name + f".{os.getpid()}.part")
    stamp_partial.write_text(stamp_text(digest, sha))
    os.replace(stamp_partial, stamp)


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
    compile_library(binary, sorted(sources.glob("*.c")), [sources], name, f"{name} (FMI {fmi_version})")


def _zip(root: Path, target: Path) -> None:
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as zf:
        for path in sorted(root.rglob("*")):
            if path.is_file():
                zf.write(path, path.relative_to(root).as_posix())
