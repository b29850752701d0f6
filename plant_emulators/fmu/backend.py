"""The FMU back end: a plant behind an FMI 2.0 or 3.0 co-simulation FMU, through fmpy.

Registers ``"fmu2"`` and ``"fmu3"`` in :data:`plant_emulators.plant.PLANT_BACKENDS`::

    plant = make_plant("CartPole", backend="fmu2")             # default location, built if stale
    plant = make_plant("CartPole", backend="fmu3", path="x.fmu")

It drives fmpy's middle layer (``FMU2Slave`` / ``FMU3Slave``, not ``simulate_fmu``); the per-step
calls go straight to the FMU's C functions with ctypes buffers allocated once.
"""

from __future__ import annotations

import ctypes
import shutil
import zipfile
from collections.abc import Mapping
from pathlib import Path

import fmpy
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi3 import FMU3Slave

from ..plant import PLANT_BACKENDS, ParameterValues, PlantError, check_parameter_names, integer_value
from ..variables import PlantSpec, plant_spec
from .errors import FmuFileError
from .locate import fmu_path
from .model_check import check_model_description

__all__ = ["FmuFileError", "FmuPlant", "fmu2_plant", "fmu3_plant"]

_OK_OR_WARNING = 1  # fmi2Warning == fmi3Warning


class _LogCollector:
    """Keeps the FMU's log lines (the FMU calls back into this during a C call)."""

    def __init__(self) -> None:
        self.lines: list[str] = []

    def add(self, category: bytes | None, message: bytes | None, fmi2: bool) -> None:
        text = (message or b"").decode("utf-8", "replace")
        self.lines.append(text.replace("%%", "%") if fmi2 else text)

    def take(self) -> str:
        text = "; ".join(self.lines) or "no message logged"
        self.lines.clear()
        return text


class FmuPlant:
    """A plant implemented by an FMU (the Plant protocol of plant_emulators/plant.py).

    Parameters
    ----------
    name : str
        Plant name; its variables table (``plant_spec(name)``) must match the FMU's.
    fmi_version : int
        2 or 3.
    path : str or Path, optional
        A ``.fmu`` file; default: ``locate.fmu_path(name, fmi_version)`` (built if stale).

    Raises
    ------
    FmuFileError
        A missing or corrupt file, or variables that do not match the table.
    """

    def __init__(self, name: str, fmi_version: int = 2, path: str | Path | None = None) -> None:
        self.spec: PlantSpec = plant_spec(name)
        self.fmi_version = fmi_version
        self.path = Path(path) if path is not None else fmu_path(name, fmi_version)
        self._md = check_model_description(self.path, self.spec, fmi_version)
        self._log = _LogCollector()
        self._unzip_dir = _extract(self.path)
        self._fmu = self._load()
        self._bind_functions()
        self._time = 0.0
        self._instantiated = False
        self.reset()

    # --- the Plant protocol ------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self._time

    def reset(self, params: ParameterValues | None = None, x0: Mapping[str, float] | None = None) -> None:
        """Start again at t = 0: (re)instantiate or fmiReset, set ``params`` and the
        ``<output>_0`` start values from ``x0``, and initialize."""
        values = self._named_values(params or {})
        values.update(self._named_values({f"{k}_0": v for k, v in (x0 or {}).items()}))
        if self._instantiated:
            self._check(self._reset_fn(self._c), "reset")
        else:
            self._instantiate()
        self._enter_initialization()
        self._set(values, "reset")
        self._check(self._fmu_exit_init(), "exitInitializationMode")
        self._time = 0.0

    def set_parameters(self, params: ParameterValues) -> None:
        """Set tunable parameters between steps; the FMU refuses fixed ones (PlantError)."""
        self._set(self._named_values(params), "set_parameters")

    def step(self, u: float, dt: float) -> None:
        """Hold ``u`` on the input and advance ``dt`` seconds from the current time."""
        self._u[0] = u
        if self._step_set_u(*self._set_u_args) > _OK_OR_WARNING:
            raise PlantError(f"{self.spec.name} (FMI {self.fmi_version}): setting {self._input} = {u!r} "
                             f"failed: {self._log.take()}")
        if self._step_do(self._c_ptr, _c_double(self._time), _c_double(dt), *self._step_tail) > _OK_OR_WARNING:
            raise PlantError(f"{self.spec.name} (FMI {self.fmi_version}): doStep(t = {self._time!r}, "
                             f"h = {dt!r}) failed: {self._log.take()}")
        self._time = self._time + dt

    def outputs(self) -> tuple[float, ...]:
        """The outputs in ``spec.output_names`` order."""
        self._check(self._step_get(*self._get_out_args), "get outputs")
        return tuple(self._out[:])

    def close(self) -> None:
        """Terminate and free the instance, unload the library, delete the unpacked files."""
        if getattr(self, "_instantiated", False):
            self._fmu.terminate()
            self._fmu.freeInstance()
            self._instantiated = False
        if getattr(self, "_fmu", None) is not None:
            self._fmu.freeLibrary()
            self._fmu = None
        if getattr(self, "_unzip_dir", None):
            shutil.rmtree(self._unzip_dir, ignore_errors=True)
            self._unzip_dir = None

    def __enter__(self) -> FmuPlant:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # interpreter shutdown: nothing left to free safely
            pass

    # --- set-up ------------------------------------------------------------------------------
    def _load(self):
        cls = FMU2Slave if self.fmi_version == 2 else FMU3Slave
        try:
            return cls(guid=self._md.guid, unzipDirectory=self._unzip_dir,
                       modelIdentifier=self._md.coSimulation.modelIdentifier, instanceName=self.spec.name)
        except Exception as exc:  # no binary for this platform, unloadable library
            shutil.rmtree(self._unzip_dir, ignore_errors=True)
            raise FmuFileError(f"{self.path}: cannot load the FMU's binary: {exc}") from exc

    def _bind_functions(self) -> None:
        """Raw C functions for the per-step path, and buffers allocated once."""
        dll = self._fmu.dll
        p = "fmi2" if self.fmi_version == 2 else "fmi3"
        self._set_real_fn = getattr(dll, f"{p}SetReal" if p == "fmi2" else "fmi3SetFloat64")
        self._get_real_fn = getattr(dll, f"{p}GetReal" if p == "fmi2" else "fmi3GetFloat64")
        self._set_int_fn = getattr(dll, "fmi2SetInteger" if p == "fmi2" else "fmi3SetInt32")
        self._do_step_fn = getattr(dll, f"{p}DoStep")
        self._reset_fn = getattr(dll, f"{p}Reset")
        self._step_set_u, self._step_do, self._step_get = map(_bare, (self._set_real_fn, self._do_step_fn,
                                                                      self._get_real_fn))
        self._input = self.spec.input_names[0]
        self._u_vr = (ctypes.c_uint32 * 1)(self.spec.variable(self._input).value_reference)
        self._u = (ctypes.c_double * 1)()
        outs = [self.spec.variable(n).value_reference for n in self.spec.output_names]
        self._n_out = len(outs)
        self._out_vrs = (ctypes.c_uint32 * len(outs))(*outs)
        self._out = (ctypes.c_double * len(outs))()
        if self.fmi_version == 3:
            self._flags = [ctypes.c_bool() for _ in range(3)]
            self._last_time = ctypes.c_double()
            self._flag_ptrs = [ctypes.pointer(f) for f in self._flags] + [ctypes.pointer(self._last_time)]

    def _instantiate(self) -> None:
        try:
            if self.fmi_version == 2:
                self._callback = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: self._log.add(cat, msg, True))
                callbacks = fmi2CallbackFunctions()
                callbacks.logger = self._callback
                self._callbacks = callbacks
                self._fmu.instantiate(callbacks=callbacks)
            else:
                self._fmu.instantiate(logMessage=lambda env, status, cat, msg: self._log.add(cat, msg, False))
        except Exception as exc:
            raise PlantError(f"{self.spec.name} (FMI {self.fmi_version}): instantiate failed: "
                             f"{self._log.take()}") from exc
        self._c = self._fmu.component
        self._instantiated = True
        self._bind_instance()

    def _enter_initialization(self) -> None:
        if self.fmi_version == 2:
            self._check(self._raw("fmi2SetupExperiment")(self._c, 0, 0.0, 0.0, 0, 0.0), "setupExperiment")
            self._check(self._raw("fmi2EnterInitializationMode")(self._c), "enterInitializationMode")
        else:
            self._check(self._raw("fmi3EnterInitializationMode")(self._c, False, 0.0, 0.0, False, 0.0),
                        "enterInitializationMode")

    def _fmu_exit_init(self) -> int:
        return self._raw(f"fmi{self.fmi_version}ExitInitializationMode")(self._c)

    def _raw(self, function: str):
        return getattr(self._fmu.dll, function)

    # --- values --------------------------------------------------------------------------
    def _bind_instance(self) -> None:
        """Argument tuples of the per-step C calls, once the instance exists."""
        fmi3 = self.fmi_version == 3
        one, n_out = ctypes.c_size_t(1), ctypes.c_size_t(self._n_out)
        self._c_ptr = ctypes.c_void_p(self._c)
        self._set_u_args = (self._c_ptr, self._u_vr, one, self._u, *((one,) if fmi3 else ()))
        self._get_out_args = (self._c_ptr, self._out_vrs, n_out, self._out, *((n_out,) if fmi3 else ()))
        self._step_tail = (ctypes.c_bool(True), *self._flag_ptrs) if fmi3 else (ctypes.c_int(1),)

    def _named_values(self, params: ParameterValues) -> dict[str, float | int]:
        check_parameter_names(self.spec, params)
        return dict(params)

    def _set(self, values: Mapping[str, float | int], what: str) -> None:
        """Set parameter values one call per type; a refusal raises PlantError with the FMU's log."""
        reals = {k: float(v) for k, v in values.items() if self.spec.variable(k).type == "Real"}
        ints = {k: integer_value(self.spec.name, k, v) for k, v in values.items()
                if self.spec.variable(k).type == "Integer"}
        for group, ctype, fn in ((reals, ctypes.c_double, self._set_real_fn), (ints, ctypes.c_int32, self._set_int_fn)):
            if not group:
                continue
            vrs = (ctypes.c_uint32 * len(group))(*(self.spec.variable(k).value_reference for k in group))
            vals = (ctype * len(group))(*group.values())
            args = (self._c, vrs, len(group), vals) + ((len(group),) if self.fmi_version == 3 else ())
            if fn(*args) > _OK_OR_WARNING:
                shown = ", ".join(f"{k} = {v!r}" for k, v in group.items())
                raise PlantError(f"{self.spec.name} (FMI {self.fmi_version}): {what} ({shown}) refused: "
                                 f"{self._log.take()}")

    def _check(self, status: int, what: str) -> None:
        if status > _OK_OR_WARNING:
            raise PlantError(f"{self.spec.name} (FMI {self.fmi_version}): {what} failed: {self._log.take()}")


def _bare(function):
    """The same C function as a bare prototype returning int, without ``argtypes``: a call
    passes its ctypes arguments as they are, with no per-argument conversion (about 1 µs less
    per step than fmpy's typed functions). Only for the per-step calls, whose arguments are
    ctypes objects made once."""
    return ctypes.CFUNCTYPE(ctypes.c_int)(ctypes.cast(function, ctypes.c_void_p).value)


#: ``value`` as a C double for the bare prototypes (TypeError if it is not a number).
_c_double = ctypes.c_double


def _needed(name: str) -> bool:
    """The files an importer needs: not the C sources or the documentation."""
    return not name.startswith(("sources/", "documentation/"))


def _extract(path: Path) -> str:
    try:
        return fmpy.extract(str(path), include=_needed)
    except (zipfile.BadZipFile, OSError) as exc:
        raise FmuFileError(f"{path}: cannot unpack the FMU: {exc}") from exc


@PLANT_BACKENDS.register("fmu2")
def fmu2_plant(name: str, path: str | Path | None = None) -> FmuPlant:
    """Plant ``name`` through its FMI 2.0 co-simulation FMU (default location, or ``path``)."""
    return FmuPlant(name, 2, path)


@PLANT_BACKENDS.register("fmu3")
def fmu3_plant(name: str, path: str | Path | None = None) -> FmuPlant:
    """Plant ``name`` through its FMI 3.0 co-simulation FMU (default location, or ``path``)."""
    return FmuPlant(name, 3, path)
