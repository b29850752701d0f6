"""Compiled, stamped files: the compiler call, the stamp beside what it built, the build lock.

What an FMU's build (:mod:`.build`) and a native helper's (:mod:`.native_library`) share. A
build's stamp holds the hash of what went into it (:func:`files_digest`) and the SHA-256 of
the file it wrote, so only a file the bench built from the current sources is used
(:func:`stale_reason`). Light on imports (no fmpy, no numpy): the session writer server, which
must stay single-threaded to fork safely, loads a native helper through it.
"""

from __future__ import annotations

import fcntl
import hashlib
import os
import subprocess
import sys
import time
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

__all__ = ["CFLAGS", "LIBS", "SETTLED_S", "FmuBuildError", "compile_library", "file_sha256", "files_digest",
           "identity", "read_stamp", "settled", "stale_reason", "stamp_text"]

#: Compiler flags of every library the bench builds (an FMU's binary, a native helper): no fused
#: multiply-add (Python cannot do it), no -ffast-math, so IEEE arithmetic in the source's order.
#: -O3 rather than -O2: the pendulum rig's step 8 % faster (docs/performance.md, round 7), the
#: same doubles (neither level reorders floating-point arithmetic without -ffast-math).
CFLAGS = ("-O3", "-ffp-contract=off", "-fPIC", "-shared", "-std=c99", "-Wall")
LIBS = ("-lm",)

class FmuBuildError(RuntimeError):
    """An FMU could not be built (the compiler's messages are in the text)."""



def files_digest(paths: Iterable[Path], flags: Sequence[str]) -> str:
    """SHA-256 over each file's name and bytes, then the build's flags: what goes into a
    compiled library (an FMU's, :func:`sources_digest`; the fused step's)."""
    h = hashlib.sha256()
    for path in paths:
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    h.update(" ".join(flags).encode())
    return h.hexdigest()



def _stamp(fmu: Path) -> Path:
    return fmu.with_name(fmu.name + ".stamp")


def file_sha256(path: Path) -> str:
    """SHA-256 of a file's bytes (hex), read in blocks.

    Every fresh plant checks its FMU's bytes against the stamp and keys its checked description
    by them, so the digest is remembered (per process, :data:`_FILE_SHA256`) by the file's
    :func:`identity`, as the sources' digest is: a write or a replacement moves the
    status-change time, and a file changed less than :data:`SETTLED_S` before it was hashed is
    not remembered (git's "racily clean" rule)."""
    key = (os.fspath(path), *identity(os.stat(path)))
    digest = _FILE_SHA256.get(key)
    if digest is not None:
        return digest
    hashed_at_ns = time.time_ns()
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    digest = h.hexdigest()
    if settled(key[1:], hashed_at_ns):
        if len(_FILE_SHA256) >= 64:
            _FILE_SHA256.clear()
        _FILE_SHA256[key] = digest
    return digest


def identity(st: os.stat_result) -> tuple[int, int, int, int, int]:
    """A file's or folder's identity: device, inode, size, modification and status-change time (ns)."""
    return st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns


def settled(file_identity: tuple[int, int, int, int, int], at_ns: int) -> bool:
    """Whether a file of this :func:`identity` had last changed more than :data:`SETTLED_S`
    before ``at_ns``: file times advance by the kernel's clock tick, so a later change within
    the same tick could leave the same identity."""
    return at_ns - max(file_identity[3], file_identity[4]) > SETTLED_S * 1e9


#: How long before it was read a file must have last changed for what was read to be remembered (s).
SETTLED_S = 1.0
#: The SHA-256 of settled files by (path, :func:`identity`): what :func:`file_sha256` would compute again.
_FILE_SHA256: dict[tuple, str] = {}


def stamp_text(digest: str, fmu_sha256: str) -> str:
    """The stamp's two lines: ``sources_sha256 <digest>`` and ``fmu_sha256 <sha of the .fmu>``."""
    return f"sources_sha256 {digest}\nfmu_sha256 {fmu_sha256}\n"


def read_stamp(stamp: Path) -> dict[str, str]:
    """The stamp's ``key value`` lines (an older one-line stamp gives no ``fmu_sha256``)."""
    pairs = (line.split(None, 1) for line in stamp.read_text().splitlines() if line.strip())
    return {p[0]: p[1].strip() for p in pairs if len(p) == 2}


def stale_reason(fmu: Path, digest: str) -> str:
    """Why ``fmu`` is not an up-to-date build of the sources hashed as ``digest`` ("" if it is):
    missing, no stamp, built from other sources, or its bytes are not those its stamp recorded."""
    stamp = _stamp(fmu)
    if not fmu.is_file():
        return "not built yet"
    if not stamp.is_file():
        return f"no stamp {stamp.name} beside it"
    try:
        recorded = read_stamp(stamp)
    except (OSError, UnicodeDecodeError) as exc:
        return f"its stamp cannot be read ({exc})"
    if recorded.get("sources_sha256") != digest:
        return "built from other sources (its stamp differs)"
    if "fmu_sha256" not in recorded:
        return "its stamp records no sha256 of the file"
    if file_sha256(fmu) != recorded["fmu_sha256"]:
        return "the file is not the one built (its sha256 differs from its stamp's: it was replaced or changed)"
    return ""



@contextmanager
def _locked(out_dir: Path) -> Iterator[None]:
    """Serialize builds into one folder (several test sessions may build at once): an ``flock``
    on ``.build.lock``, which the kernel releases if the builder dies."""
    out_dir.mkdir(parents=True, exist_ok=True)
    fd = os.open(out_dir / ".build.lock", os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock



def compile_library(target: Path, c_files: Sequence[Path], include_dirs: Sequence[Path], name: str,
                    label: str) -> None:
    """``$CC`` (default ``cc``) with :data:`CFLAGS` and :data:`LIBS`: the shared library ``target``
    from ``c_files``; compiler warnings are printed to stderr under ``label``.

    Raises
    ------
    FmuBuildError
        No compiler (the message names ``name``), or the compiler failed (``label``, the command
        and the compiler's output).
    """
    compiler = os.environ.get("CC", "cc")
    cmd = [compiler, *CFLAGS, *(f"-I{folder}" for folder in include_dirs), "-o", str(target),
           *(str(p) for p in c_files), *LIBS]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True)
    except FileNotFoundError:
        raise FmuBuildError(f"{name}: no C compiler {compiler!r} found (set CC or install cc)") from None
    if done.returncode != 0:
        raise FmuBuildError(f"{label}: {' '.join(cmd)}\n{done.stderr}")
    if done.stderr.strip():
        print(f"{label} compiler warnings:\n{done.stderr}", file=sys.stderr)
