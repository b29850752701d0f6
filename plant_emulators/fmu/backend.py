"""The FMU back end: a plant behind an FMI 2.0 or 3.0 co-simulation FMU, through fmpy.

One class, :class:`FmuPlant`, for the bench's own FMUs and a user's. Registers ``"fmu2"`` and
``"fmu3"`` in :data:`plant_emulators.plant.PLANT_BACKENDS`::

    plant = make_plant("CartPole", backend="fmu2")             # default location, built if stale
    plant = make_plant("CartPole", backend="fmu3", path="x.fmu")
    plant = make_plant("MyPole", backend="fmu2", path="user.fmu",   # a user's FMU, its names mapped
                       names=NameMap(inputs={"push": "force"}, outputs={"theta": "pole_angle"}))

It drives fmpy's middle layer (``FMU2Slave`` / ``FMU3Slave``, not ``simulate_fmu``); the per-step
calls go straight to the FMU's C functions with ctypes buffers allocated once. After an FMU
error the instance is never asked to terminate (an FMU in the error state refuses, and that
refusal would hide the first error): ``close()`` frees it, unloads the library and deletes
the unpacked folder whatever happened.

Crash supervision (a user's FMU is untrusted native code): ``on_call``, when given, is called
with the FMI function's name (``"fmi2DoStep"``, ``"load"`` for the library's loading ...) just
before each call into the FMU, so a supervisor in another process can name the call a crash
happened in (:mod:`afc_hil.experiment.supervised`). Without it the calls are the bare ones (no
cost per step for the bench's own FMUs).
"""

from __future__ import annotations

import ctypes
import shutil
import struct
import zipfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import fmpy
from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.model_description import ModelDescription

from ..plant import PLANT_BACKENDS, ParameterValues, PlantError, check_parameter_names, integer_value
from ..variables import PlantSpec, Variable, plant_spec
from .description import fmi_major, read_description
from .errors import FmuFileError
from .extract_root import fresh_folder
from .fmpy_slaves import FMU2Slave, FMU3Slave
from .fused_step import FusedStep
from .fused_step import library as fused_library
from .locate import fmu_path
from .model_check import check_model_description
from .name_map import BoundNames, NameMap, bind_names, own_names
from .plant_common import FmuPlantCommon
from .unpacked import UnpackedFmus

__all__ = ["INT32_RANGE", "FmuFileError", "FmuPlant", "NameMap", "fmu2_plant", "fmu3_plant", "int32_value"]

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


class FmuPlant(FmuPlantCommon):
    """A plant implemented by an FMU (the Plant protocol of plant_emulators/plant.py).

    Parameters
    ----------
    name : str
        Plant name. Without ``names``, the bench's plant whose variables table
        (``plant_spec(name)``) the FMU must match; with ``names``, the name a user's FMU runs under.
    fmi_version : int, optional
        2 or 3 (default 2 for the bench's FMUs; a user's FMU's own version, which a given
        ``fmi_version`` must equal).
    path : str or Path, optional
        A ``.fmu`` file; default: ``locate.fmu_path(name, fmi_version)`` (built if stale).
        Required with ``names``.
    names : NameMap, optional
        Bench name -> FMU variable for a user's FMU (its inputs, outputs, renamed parameters).
    description : ModelDescription, optional
        ``path``'s model description if already read (a user's FMU).
    on_call : callable, optional
        ``on_call(function_name)`` before each call into the FMU's native code (crash
        supervision); None (default): the calls are made bare.
    fused : bool, optional
        Step in one native call (:mod:`.fused_step`) where its library can be had and
        ``on_call`` is None (default True); False: the FMU's three functions are called from
        Python, one by one (the same numbers; :attr:`fused` says which path runs).

    Raises
    ------
    FmuFileError
        A missing or corrupt file, another FMI version, variables that do not match the table,
        or (:class:`~plant_emulators.fmu.name_map.FmuMapError`) a name map that does not fit.
    """

    def __init__(self, name: str, fmi_version: int | None = None, path: str | Path | None = None,
                 names: NameMap | None = None, description: ModelDescription | None = None,
                 on_call: Callable[[str], None] | None = None, fused: bool = True) -> None:
        self._instantiated = self._failed = False
        self._on_call = on_call
        self._want_fused = fused
        self.fused = False  # until an instance is bound (_bind_step)
        self._fmu = self._unzip_dir = None
        if names is None:
            self.fmi_version = fmi_version or 2
            spec = plant_spec(name)
            self.path = Path(path) if path is not None else fmu_path(name, self.fmi_version)
            self._md = check_model_description(self.path, spec, self.fmi_version)
            bound = own_names(spec)
        else:
            if path is None:
                raise FmuFileError(f"{name}: a user's FMU needs its path")
            self.path = Path(path)
            self._md = description if description is not None else read_description(self.path)
            self.fmi_version = _user_version(self._md, self.path, fmi_version)
            bound = bind_names(self._md, self.path, name, names)
        self._bind_names(bound)
        self._log = _LogCollector()
        self._unzip_dir = _extract(self.path) if names is not None else _UNPACKED.acquire(self.path)
        try:
            self._fmu = self._load()
            self._bind_functions()
            self._time = 0.0
            self.reset()
        except BaseException:
            self.close()
            raise

    # --- the Plant protocol (fmi3, with/__del__: FmuPlantCommon) ----------------------------
    @property
    def time(self) -> float:
        """Simulated time since the last reset (s): the fused step's own clock (its C plan's t)
        where steps are fused, else the one the three calls keep here (``_time``)."""
        return self._fused_plan.t if self.fused else self._time

    def reset(self, params: ParameterValues | None = None, x0: Mapping[str, float] | None = None) -> None:
        """Start again at t = 0: (re)instantiate or fmiReset, set ``params`` and the initial
        values ``x0`` (an ``<output>_0`` parameter, or a start value on the FMU's own
        variable, see :func:`~plant_emulators.fmu.name_map.bind_names`), and initialize."""
        values = self._named_values(params or {})
        values += self._initial_values(x0 or {})
        self._fresh, self._deferred = False, None  # outputs read from the FMU until the next step
        if self._instantiated:
            self._check(self._reset_fn(self._c), "reset")
            self._failed = False
        else:
            self._instantiate()
        self._enter_initialization()
        self._set(values, "reset")
        self._check(self._fmu_exit_init(), "exitInitializationMode")
        self._time = 0.0
        if self.fused:
            self._fused_plan.t = 0.0  # the fused step's clock

    def set_parameters(self, params: ParameterValues) -> None:
        """Set tunable parameters between steps; fixed ones raise PlantError."""
        fixed = sorted(set(params) & self._fixed)
        if fixed:
            raise PlantError(f"{self.spec.name}: parameters {fixed} are not tunable in {self.path.name}")
        self._set(self._named_values(params), "set_parameters")

    def step(self, u: float, dt: float) -> None:
        """Hold ``u`` on the input and advance ``dt`` seconds from the current time.

        A plant with several inputs takes a sequence ``u`` in ``spec.input_names`` order. The
        outputs are read in the same native call when the fused step is available
        (:mod:`.fused_step`; the instance's ``step`` is then :meth:`_step_fused_one` for one
        input), else the FMU's three functions are called from here."""
        self._put(u)
        self._advance(u, dt)

    def outputs(self) -> tuple[float, ...]:
        """The outputs in ``spec.output_names`` order (the fused step's, unless a value was
        set since: then read from the FMU, as without the fused step)."""
        if self._fresh:
            return self._unpack_out(self._out)  # the buffer's doubles as a tuple of floats, in one call
        if self._deferred is not None:  # the fused step's read of them failed
            error, self._deferred = self._deferred, None
            raise error
        if self._step_get(*self._get_out_args) > _OK_OR_WARNING:
            self._fail("get outputs")
        return self._unpack_out(self._out)

    def close(self) -> None:
        """Free the instance (terminated first unless it failed), unload the library, and hand
        the unpacked files back (the bench's FMU: kept for the process's next plant of it,
        :mod:`.unpacked`; a user's FMU: deleted). Everything is released even if a step
        failed; a refused terminate of a healthy instance is raised afterwards, as PlantError."""
        refused, unloaded = None, False
        try:
            if self._instantiated:
                self._instantiated = False
                if not self._failed:
                    refused = self._terminate_status()
                self._note(f"fmi{self.fmi_version}FreeInstance")
                self._fmu.freeInstance()  # fmpy's: the instance freed, then the library unloaded
                unloaded = True
        finally:
            if self._fmu is not None:
                if not unloaded:  # a second dlclose would unload a library another plant has open
                    self._note("freeLibrary")
                    self._fmu.freeLibrary()
                self._fmu = None
            if self._unzip_dir:
                if not _UNPACKED.release(self._unzip_dir):  # a user's FMU: its own folder
                    shutil.rmtree(self._unzip_dir, ignore_errors=True)
                self._unzip_dir = None
        if refused:
            raise PlantError(f"{self._who}: terminate failed: {refused}")

    # --- the per-step path -------------------------------------------------------------------
    def _put_one(self, u: float) -> None:
        self._u[0] = u

    def _put_inputs(self, u: Sequence[float]) -> None:
        if len(u) != self._n_in:
            raise PlantError(f"{self._who}: step needs {self._n_in} inputs {self._inputs_text}, got {u!r}")
        for i, value in enumerate(u):
            self._u[i] = value

    def _advance_calls(self, u, dt: float) -> None:
        """The step as three FMI calls: set the inputs (already in the buffer), doStep."""
        if self._step_set_u(*self._set_u_args) > _OK_OR_WARNING:
            self._fail(f"setting {self._inputs_text} = {self._shown(u)}")
        if dt is not self._dt:  # the C double of h, made once for the run's fixed step (the same float object)
            self._dt, self._dt_c = dt, _c_double(dt)
        self._time_c.value = self._time  # one C double for t, set each step (passed by value)
        if self._step_do(self._c_ptr, self._time_c, self._dt_c, *self._step_tail) > _OK_OR_WARNING:
            self._fail(f"doStep(t = {self._time!r}, h = {dt!r})")
        self._time = self._time + dt

    def _advance_fused(self, u, dt: float) -> None:
        """The step as one native call (:mod:`.fused_step`): set, doStep and get the outputs, at
        the plan's clock (its t, advanced in C once doStep has succeeded, is :attr:`time`)."""
        if dt is not self._dt:
            self._dt, self._fused_plan.h = dt, dt
        status = self._fused_call(self._fused_ptr)
        self._fresh = not status
        if status:
            self._fused_failed(status, u, dt)

    def _step_fused_one(self, u: float, dt: float) -> None:
        """:meth:`step` of a plant with one input, fused (the hot path: its buffer written here)."""
        self._u[0] = u
        self._advance_fused(u, dt)

    def _fused_failed(self, status: int, u, dt: float) -> None:
        """A fused step's failure, as the three calls report it: setting the inputs or doStep
        raise here; a failed read of the outputs (the step itself done) is raised by the next
        :meth:`outputs`, where the three-call path reads them."""
        stage = status >> 8
        if stage == 1:
            self._fail(f"setting {self._inputs_text} = {self._shown(u)}")
        if stage == 2:
            self._fail(f"doStep(t = {self.time!r}, h = {dt!r})")
        self._failed = True
        self._deferred = PlantError(f"{self._who}: get outputs failed: {self._log.take()}")

    def _shown(self, u) -> str:
        return repr(tuple(u)) if self._n_in > 1 else repr(u)

    def _fail(self, what: str) -> None:
        """Mark the instance failed (close() then frees it without terminate) and raise."""
        self._failed = True
        raise PlantError(f"{self._who}: {what} failed: {self._log.take()}")

    # --- set-up ------------------------------------------------------------------------------
    def _bind_names(self, bound: BoundNames) -> None:
        self.spec: PlantSpec = bound.spec
        self._initial = bound.initial
        self._unsettable = bound.unsettable
        self._fixed = bound.fixed
        self._who = f"{self.spec.name} (FMI {self.fmi_version})"
        self._put = self._put_inputs if len(self.spec.input_names) > 1 else self._put_one

    def _load(self):
        cls = FMU2Slave if self.fmi_version == 2 else FMU3Slave
        self._note("load")
        try:
            return cls(guid=self._md.guid, unzipDirectory=self._unzip_dir,
                       modelIdentifier=self._md.coSimulation.modelIdentifier, instanceName=self.spec.name)
        except Exception as exc:  # no binary for this platform, unloadable library
            raise FmuFileError(f"{self.path}: cannot load the FMU's binary: {exc}") from exc

    def _bind_functions(self) -> None:
        """Raw C functions for the per-step path, and buffers allocated once."""
        fmi2 = self.fmi_version == 2
        self._set_real_fn = self._raw("fmi2SetReal" if fmi2 else "fmi3SetFloat64")
        self._get_real_fn = self._raw("fmi2GetReal" if fmi2 else "fmi3GetFloat64")
        self._set_int_fn = self._raw("fmi2SetInteger" if fmi2 else "fmi3SetInt32")
        self._do_step_fn = self._raw("fmi2DoStep" if fmi2 else "fmi3DoStep")
        self._reset_fn = self._raw("fmi2Reset" if fmi2 else "fmi3Reset")
        self._step_set_u, self._step_do, self._step_get = (
            self._traced(_bare(getattr(self._fmu.dll, name)), name) for name in
            (("fmi2SetReal", "fmi2DoStep", "fmi2GetReal") if fmi2 else ("fmi3SetFloat64", "fmi3DoStep", "fmi3GetFloat64")))
        inputs = [self.spec.variable(n).value_reference for n in self.spec.input_names]
        self._n_in = len(inputs)
        self._inputs_text = ", ".join(self.spec.input_names)
        self._u_vr = (ctypes.c_uint32 * self._n_in)(*inputs)
        self._u = (ctypes.c_double * self._n_in)()
        outs = [self.spec.variable(n).value_reference for n in self.spec.output_names]
        self._n_out = len(outs)
        self._out_vrs = (ctypes.c_uint32 * len(outs))(*outs)
        self._out = (ctypes.c_double * len(outs))()
        self._unpack_out = struct.Struct(f"{len(outs)}d").unpack  # native doubles, as the buffer holds them
        self._dt, self._dt_c = None, None  # the last step's h, and it as a C double
        self._time_c = ctypes.c_double()
        if self.fmi_version == 3:
            self._flags = [ctypes.c_bool() for _ in range(3)]
            self._last_time = ctypes.c_double()
            self._flag_ptrs = [ctypes.pointer(f) for f in self._flags] + [ctypes.pointer(self._last_time)]

    def _instantiate(self) -> None:
        self._note(f"fmi{self.fmi_version}Instantiate")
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
            raise PlantError(f"{self._who}: instantiate failed: {self._log.take()}") from exc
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

    def _terminate_status(self) -> str | None:
        """Terminate the instance; the FMU's message if it refused, else None."""
        if self._raw(f"fmi{self.fmi_version}Terminate")(self._c) > _OK_OR_WARNING:
            return self._log.take()
        return None

    def _raw(self, function: str):
        return self._traced(getattr(self._fmu.dll, function), function)

    def _traced(self, function, name: str):
        """``function``, or with ``on_call(name)`` before each call when supervised."""
        note = self._on_call
        if note is None:
            return function

        def traced(*args):
            note(name)
            return function(*args)

        return traced

    def _note(self, name: str) -> None:
        """Tell the supervisor (if any) which native call comes next."""
        if self._on_call is not None:
            self._on_call(name)

    # --- values --------------------------------------------------------------------------
    def _bind_instance(self) -> None:
        """Argument tuples of the per-step C calls, once the instance exists."""
        fmi3 = self.fmi_version == 3
        n_in, n_out = ctypes.c_size_t(self._n_in), ctypes.c_size_t(self._n_out)
        self._c_ptr = ctypes.c_void_p(self._c)
        self._set_u_args = (self._c_ptr, self._u_vr, n_in, self._u, *((n_in,) if fmi3 else ()))
        self._get_out_args = (self._c_ptr, self._out_vrs, n_out, self._out, *((n_out,) if fmi3 else ()))
        self._step_tail = (ctypes.c_bool(True), *self._flag_ptrs) if fmi3 else (ctypes.c_int(1),)
        self._fresh, self._deferred = False, None
        self._bind_step()

    def _bind_step(self) -> None:
        """The instance's step: fused (one native call) unless supervised or unavailable."""
        lib = fused_library() if self._on_call is None and self._want_fused else None
        self.fused = lib is not None  #: True: steps are one native call (:mod:`.fused_step`)
        self._dt = self._dt_c = None  # h, as the path takes it, is made again by the first step
        if lib is None:
            self._advance = self._advance_calls
            return
        fused = FusedStep.of(lib, self.fmi_version, self._fmu.dll, self._c, self._u_vr, self._u,
                             self._out_vrs, self._out, self._flag_ptrs if self.fmi_version == 3 else ())
        self._fused_call, self._fused_ptr, self._fused_plan = fused.call, fused.pointer, fused.plan
        self._advance = self._advance_fused
        if self._n_in == 1:
            self.step = self._step_fused_one

    def _named_values(self, params: ParameterValues) -> list[tuple[Variable, float | int]]:
        for name in params:
            if name in self._unsettable:
                raise PlantError(f"{self._who}: parameter {name} is a {self._unsettable[name]}; "
                                 "the bench sets only Float64 and Int32 parameters")
        check_parameter_names(self.spec, params)
        return [(self.spec.variable(k), v) for k, v in params.items()]

    def _initial_values(self, x0: Mapping[str, float]) -> list[tuple[Variable, float]]:
        unknown = [k for k in x0 if k not in self._initial]
        if unknown:
            raise PlantError(f"{self.spec.name} has no initial value {unknown[0]!r}: neither a parameter "
                             f"{unknown[0]}_0 nor a variable with a start value (known: {', '.join(self._initial)})")
        return [(self._initial[k], v) for k, v in x0.items()]

    def _set(self, values: Sequence[tuple[Variable, float | int]], what: str) -> None:
        """Set values one call per type; a refusal raises PlantError with the FMU's log. The
        outputs are read from the FMU again (a parameter may change them without a step)."""
        self._fresh = False
        reals = {var.name: (var, float(v)) for var, v in values if var.type == "Real"}
        ints = {var.name: (var, int32_value(self.spec.name, var.name, v)) for var, v in values
                if var.type == "Integer"}
        for group, ctype, fn in ((reals, ctypes.c_double, self._set_real_fn), (ints, ctypes.c_int32, self._set_int_fn)):
            if not group:
                continue
            vrs = (ctypes.c_uint32 * len(group))(*(var.value_reference for var, _ in group.values()))
            vals = (ctype * len(group))(*(v for _, v in group.values()))
            args = (self._c, vrs, len(group), vals) + ((len(group),) if self.fmi_version == 3 else ())
            if fn(*args) > _OK_OR_WARNING:
                self._failed = True  # a foreign FMU may now be in its error state: reset or free it
                shown = ", ".join(f"{k} = {v!r}" for k, (_, v) in group.items())
                raise PlantError(f"{self._who}: {what} ({shown}) refused: {self._log.take()}")

    def _check(self, status: int, what: str) -> None:
        if status > _OK_OR_WARNING:
            self._fail(what)


def _user_version(md: ModelDescription, path: Path, asked: int | None) -> int:
    """A user FMU's FMI version, which a back end asked for (``fmu2``/``fmu3``) must equal."""
    version = fmi_major(md)
    if version not in (2, 3):
        raise FmuFileError(f"{path}: it is an FMI {md.fmiVersion} FMU; the bench runs FMI 2.0 and 3.0")
    if asked is not None and asked != version:
        raise FmuFileError(f"{path}: it is an FMI {md.fmiVersion} FMU, not FMI {asked} "
                           f"(back end fmu{asked}; use fmu{version} or leave backend out)")
    return version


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


#: The range of an FMI Integer (fmi2Integer, fmi3Int32): a C int32.
INT32_RANGE = (-2**31, 2**31 - 1)


def int32_value(plant: str, name: str, value: object) -> int:
    """``value`` of Integer parameter ``name`` as an int that fits a C int32 (the Python
    back end's check, same words).

    Raises
    ------
    PlantError
        For what :func:`~plant_emulators.plant.integer_value` refuses, and for a whole number
        outside ``INT32_RANGE`` (ctypes would wrap it: 2**31 would be set as -2**31).
    """
    number = integer_value(plant, name, value)
    lo, hi = INT32_RANGE
    if not lo <= number <= hi:
        raise PlantError(f"{plant}: Integer parameter {name} = {number!r} is outside the Int32 range [{lo}, {hi}]")
    return number


def _extract(path: Path) -> str:
    """Unpack ``path`` (what an importer needs) into a fresh folder under the bench's temporary
    root (:mod:`.extract_root`: a killed run's folder is removed by the next run)."""
    try:
        return fmpy.extract(str(path), unzipdir=fresh_folder("fmu", prefix=f"{path.stem}-"), include=_needed)
    except (zipfile.BadZipFile, OSError) as exc:
        raise FmuFileError(f"{path}: cannot unpack the FMU: {exc}") from exc


#: The bench's own FMUs unpacked once per process (:mod:`.unpacked`; users' FMUs are unpacked per plant).
_UNPACKED = UnpackedFmus(_extract)


@PLANT_BACKENDS.register("fmu2")
def fmu2_plant(name: str, path: str | Path | None = None, names: NameMap | None = None,
               description: ModelDescription | None = None,
               on_call: Callable[[str], None] | None = None) -> FmuPlant:
    """Plant ``name`` through its FMI 2.0 co-simulation FMU (default location, or ``path``;
    a user's FMU with ``names``)."""
    return FmuPlant(name, 2, path, names, description, on_call)


@PLANT_BACKENDS.register("fmu3")
def fmu3_plant(name: str, path: str | Path | None = None, names: NameMap | None = None,
               description: ModelDescription | None = None,
               on_call: Callable[[str], None] | None = None) -> FmuPlant:
    """Plant ``name`` through its FMI 3.0 co-simulation FMU (default location, or ``path``;
    a user's FMU with ``names``)."""
    return FmuPlant(name, 3, path, names, description, on_call)
