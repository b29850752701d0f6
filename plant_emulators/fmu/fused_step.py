"""The fused step: set the inputs, doStep and get the outputs of an FMU in one native call.

Through ctypes a co-simulation step is three foreign calls (``fmi2SetReal``, ``fmi2DoStep``,
``fmi2GetReal``, or FMI 3's ``SetFloat64``/``DoStep``/``GetFloat64``), each ~0.4 µs of call
overhead, with Python between them. ``c/fused_step.c`` makes the three calls from C, through
the FMU's own function pointers, with the same arguments in the same order: the numbers are
the FMU's, only the crossings are fewer (docs/fmus.md, "The fused step").

The helper library is built once from its source with the FMUs' compiler and flags, into the
FMU folder (``<fmu_dir>/native/fused_step.so``, with a stamp as an FMU has: the sources' hash
and the library's SHA-256, so only a library the bench built is loaded), and loaded once per
process. Where it cannot be built (no compiler, a read-only folder without it), or when the
FMU's calls are supervised (``on_call``), :class:`~plant_emulators.fmu.backend.FmuPlant` makes
the three calls itself: :func:`library` returns None and says why in :func:`unavailable_reason`.

    lib = library()                     # ctypes.CDLL, or None
    step = FusedStep.of(lib, 2, dll, instance, u_vrs, u, y_vrs, y)
    step.plan.h = h                     # the plan's clock: t (0 when made) and h
    status = step.call(step.pointer)    # 0, or (stage << 8) | FMI status; t = t + h once doStep succeeded
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from .build import FMI_HEADERS_DIR, FmuBuildError
from .native_library import build_and_load, native_path

__all__ = ["STAGES", "FusedStep", "library", "library_path", "unavailable_reason"]

SOURCE = Path(__file__).resolve().parent / "c" / "fused_step.c"
#: The headers the source includes (fmpy's FMI 2 and 3 headers), hashed with it.
_HEADERS = ("fmi2FunctionTypes.h", "fmi2TypesPlatform.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")
#: What a non-zero status's stage (its high byte) was doing.
STAGES = {1: "set inputs", 2: "doStep", 3: "get outputs"}


def library_path(fmu_dir: Path | None = None) -> Path:
    """``<fmu_dir>/native/fused_step.so`` (default folder: :func:`~.folder.default_fmu_dir`)."""
    return native_path(fmu_dir, "fused_step")


@lru_cache(maxsize=None)
def _load(target: Path) -> tuple[ctypes.CDLL | None, str]:
    """(the library at ``target``, "") or (None, why not): built if missing or stale, loaded once."""
    try:
        headers = tuple(FMI_HEADERS_DIR / name for name in _HEADERS)
        return build_and_load(target, (SOURCE,), (FMI_HEADERS_DIR,), (Path(__file__), *headers), "fused step"), ""
    except (OSError, FmuBuildError) as exc:
        return None, f"{target}: {exc}"


def library(fmu_dir: Path | None = None) -> ctypes.CDLL | None:
    """The fused-step library (built first if needed), or None where it cannot be had."""
    return _load(library_path(fmu_dir))[0]


def unavailable_reason(fmu_dir: Path | None = None) -> str:
    """Why :func:`library` is None ("" when it is available)."""
    return _load(library_path(fmu_dir))[1]


#: The functions, the instance and the buffers, as both structures of fused_step.c open.
_CALLS = [("set_real", ctypes.c_void_p), ("do_step", ctypes.c_void_p), ("get_real", ctypes.c_void_p),
          ("instance", ctypes.c_void_p),
          ("input_vrs", ctypes.c_void_p), ("n_inputs", ctypes.c_size_t), ("inputs", ctypes.c_void_p),
          ("output_vrs", ctypes.c_void_p), ("n_outputs", ctypes.c_size_t), ("outputs", ctypes.c_void_p)]
#: The step's clock, as both structures close.
_CLOCK = [("t", ctypes.c_double), ("h", ctypes.c_double)]


class _Fmi2Step(ctypes.Structure):
    _fields_ = [*_CALLS, *_CLOCK]


class _Fmi3Step(ctypes.Structure):
    _fields_ = [*_CALLS, ("event_handling_needed", ctypes.c_void_p), ("terminate_simulation", ctypes.c_void_p),
                ("early_return", ctypes.c_void_p), ("last_successful_time", ctypes.c_void_p), *_CLOCK]


def _address(obj) -> int:
    """The C address of a ctypes function or buffer."""
    return ctypes.cast(obj, ctypes.c_void_p).value


@dataclass(frozen=True)
class FusedStep:
    """One FMU instance's fused step: ``call(pointer)``; 0, or ``(stage << 8) | status``
    (:data:`STAGES`).

    ``pointer`` points at ``plan``, the C structure of the instance's functions, buffers and
    clock (and keeps it alive); the buffers are the caller's, allocated once, and must outlive
    the calls. The clock: doStep gets ``plan.t`` (0.0 when made; the caller sets it again at a
    reset) and ``plan.h`` (the caller's step), and ``plan.t`` becomes ``plan.t + plan.h`` once
    doStep has succeeded.
    """

    pointer: object
    call: object  # the bare C function: (plan pointer) -> int

    @property
    def plan(self) -> ctypes.Structure:
        """The C structure ``pointer`` points at (its ``t`` and ``h`` are the step's clock)."""
        return self.pointer.contents

    @classmethod
    def of(cls, lib: ctypes.CDLL, fmi_version: int, dll, instance: int, u_vrs, u, y_vrs, y,
           fmi3_out: tuple = ()) -> "FusedStep":
        """The step of ``instance`` of the FMU library ``dll``: inputs ``u`` at ``u_vrs``,
        outputs into ``y`` from ``y_vrs`` (ctypes arrays); FMI 3: ``fmi3_out`` holds doStep's
        four out-arguments (pointers: event handling needed, terminate, early return, last
        successful time)."""
        names = ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal") if fmi_version == 2 else \
            ("fmi3SetFloat64", "fmi3DoStep", "fmi3GetFloat64")
        common = (*(_address(getattr(dll, n)) for n in names), instance,
                  ctypes.addressof(u_vrs), len(u), ctypes.addressof(u),
                  ctypes.addressof(y_vrs), len(y), ctypes.addressof(y))
        if fmi_version == 2:
            plan, fn = _Fmi2Step(*common), lib.afc_fmi2_step
        else:
            plan, fn = _Fmi3Step(*common, *(_address(p) for p in fmi3_out)), lib.afc_fmi3_step
        return cls(ctypes.pointer(plan), ctypes.CFUNCTYPE(ctypes.c_int)(_address(fn)))
