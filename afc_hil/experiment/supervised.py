"""A user's FMU run in a child process the run supervises: its crash is a one-line error.

A user's FMU is untrusted native code: a segfault (signal 11) or an ``abort()`` (signal 6) in
``doStep``, a truncated library (SIGBUS while it loads), an ``exit(0)`` inside the FMU would
end the run's own process silently. :class:`SupervisedFmuPlant` is the Plant the run gets
instead: the FMU (:class:`~plant_emulators.fmu.backend.FmuPlant`) lives in a child process
(``python -m afc_hil.experiment.supervised``, the *FMU host*), one pipe round trip per tick
(the step and the next outputs in one answer). Before each call into the FMU's native code the
host writes the call's number and the plant's time into a 16-byte shared block (a ``memfd``
both processes map: two stores, no system call), so when the host dies by a signal or exits
without an answer the run raises :class:`FmuCrashed`, a :class:`PlantError` naming the FMU,
the call, the time and how the process ended; the master adds the tick and the side, the
session written so far is finished like after any error.

    plant = SupervisedFmuPlant("MyPole", path, names, description)   # a Plant
    plant.reset(params, x0); plant.step(u, dt); plant.outputs(); plant.close()

The bench's own FMUs run in the run's process (no cost per tick); only ``[plant] fmu`` is
supervised. The host ignores Ctrl-C (the run decides) and dies with the run (its parent-death
signal); it unpacks the FMU into a temporary folder of its own that :meth:`close` removes
whatever happened.
"""

from __future__ import annotations

import builtins
import ctypes
import mmap
import os
import shutil
import signal
import subprocess
import sys
from collections.abc import Mapping, Sequence
from multiprocessing.connection import Connection
from pathlib import Path

from plant_emulators.fmu.extract_root import fresh_folder
from plant_emulators.fmu.plant_common import FmuPlantCommon
from plant_emulators.plant import ParameterValues, PlantError

__all__ = ["FMI_CALLS", "FmuCrashed", "SupervisedFmuPlant", "serve"]

#: The native calls the host names (index = the number in the shared block; 0: none yet).
FMI_CALLS = ("(no FMI call yet)", "load", "freeLibrary") + tuple(
    f"fmi{v}{name}" for v in (2, 3) for name in (
        "Instantiate", "FreeInstance", "SetupExperiment", "EnterInitializationMode", "ExitInitializationMode",
        "Reset", "Terminate", "DoStep", "SetReal", "GetReal", "SetInteger", "SetFloat64", "GetFloat64", "SetInt32"))
_CALL_NUMBER = {name: i for i, name in enumerate(FMI_CALLS)}
#: Seconds close() waits for the host to free the FMU before it kills it.
CLOSE_TIMEOUT_S = 5.0
_MARKER_BYTES = 16
_PR_SET_PDEATHSIG = 1


class FmuCrashed(PlantError):
    """The FMU's process died during a call into the FMU (a signal, an exit, no answer)."""


class _Marker:
    """The shared block: the FMI call in progress (int32 at 0) and the plant's time (double at 8)."""

    def __init__(self, fd: int) -> None:
        self._map = mmap.mmap(fd, _MARKER_BYTES)
        self.call = ctypes.c_int32.from_buffer(self._map, 0)
        self.time = ctypes.c_double.from_buffer(self._map, 8)

    def note(self, name: str) -> None:
        """``on_call`` of the hosted FmuPlant: the call about to run."""
        self.call.value = _CALL_NUMBER.get(name, 0)

    def last(self) -> tuple[str, float]:
        """The call in progress and the plant's time when it began."""
        return FMI_CALLS[self.call.value] if 0 <= self.call.value < len(FMI_CALLS) else "?", self.time.value


class SupervisedFmuPlant(FmuPlantCommon):
    """A user's FMU in an FMU host process: the Plant protocol, each call a request on a pipe.

    Parameters
    ----------
    name : str
        The plant's name (the user's ``[plant] name``).
    path : Path
        The ``.fmu`` file.
    names : NameMap
        Bench name -> FMU variable.
    description : fmpy ModelDescription
        ``path``'s model description (read in this process: no native code).
    fmi_version : int, optional
        2 or 3; default the FMU's own.

    Raises
    ------
    FmuFileError
        As :class:`~plant_emulators.fmu.backend.FmuPlant` (a name map that does not fit, a
        binary that does not load).
    FmuCrashed
        If the host dies while it loads, instantiates or initializes the FMU.
    """

    def __init__(self, name: str, path: Path, names, description, fmi_version: int | None = None) -> None:
        from plant_emulators.fmu.backend import _user_version
        from plant_emulators.fmu.name_map import bind_names

        self.path = Path(path)
        self.fmi_version = _user_version(description, self.path, fmi_version)
        self.spec = bind_names(description, self.path, name, names).spec
        self._who = f"{self.spec.name}: the FMU {self.path.name}"
        self._time, self._outputs, self._deferred = 0.0, None, None
        self._busy = False  # a request sent and not answered (interrupted): the host is killed
        self._host = self._tmp = None
        self._closed = False
        self._open_args = (name, self.fmi_version, str(self.path),
                           {k: dict(getattr(names, k)) for k in ("inputs", "outputs", "parameters")})
        self._tmp = fresh_folder("fmu", prefix="afc-hil-fmu-host-")  # a killed run's: removed by the next
        try:
            self._open()
        except BaseException:
            self.close()
            raise

    # --- the Plant protocol (time, fmi3, with/__del__: FmuPlantCommon) ---------------------
    def reset(self, params: ParameterValues | None = None, x0: Mapping[str, float] | None = None) -> None:
        """As FmuPlant.reset, in the host."""
        self._outputs, self._deferred = self._call("reset", (dict(params or {}), dict(x0 or {})), "reset")
        self._time = 0.0

    def set_parameters(self, params: ParameterValues) -> None:
        """As FmuPlant.set_parameters, in the host."""
        self._outputs, self._deferred = self._call("set_parameters", (dict(params),), "set_parameters")

    def step(self, u: float | Sequence[float], dt: float) -> None:
        """As FmuPlant.step (and its outputs fetched in the same round trip)."""
        self._outputs, self._deferred = self._call("step", (u, dt), "step")
        self._time = self._time + dt

    def outputs(self) -> tuple[float, ...]:
        """The outputs after the last reset or step (an error getting them is raised here)."""
        if self._deferred is not None:
            error, self._deferred = self._deferred, None
            raise error
        if self._outputs is None:
            self._outputs, self._deferred = self._call("outputs", (), "outputs")
            return self.outputs()
        return self._outputs

    def close(self) -> None:
        """Free the FMU in the host and stop it (killed if it does not answer or was
        interrupted mid-call); remove its temporary folder. Twice is harmless."""
        self._closed = True
        host, self._host = self._host, None
        try:
            if host is not None:
                self._stop(host)
        finally:
            if self._tmp is not None:
                shutil.rmtree(self._tmp, ignore_errors=True)
                self._tmp = None

    # --- the host ----------------------------------------------------------------------------
    def _start_host(self) -> None:
        req_r, req_w = os.pipe()
        ans_r, ans_w = os.pipe()
        marker_fd = os.memfd_create("afc-hil-fmu-call")
        os.ftruncate(marker_fd, _MARKER_BYTES)
        try:
            self._marker = _Marker(marker_fd)
            env = {**os.environ, "TMPDIR": self._tmp}
            process = subprocess.Popen(
                [sys.executable, "-m", "afc_hil.experiment.supervised", str(req_r), str(ans_w), str(marker_fd)],
                pass_fds=(req_r, ans_w, marker_fd), env=env, stdin=subprocess.DEVNULL)
        except BaseException:
            for fd in (req_w, ans_r):
                os.close(fd)
            raise
        finally:
            for fd in (req_r, ans_w, marker_fd):
                os.close(fd)
        self._host = (process, Connection(req_w, readable=False), Connection(ans_r, writable=False))

    def _open(self) -> None:
        self._start_host()
        self._call("open", self._open_args, "loading the plant")

    def _revive(self) -> None:
        """A new host for a plant whose host crashed or was interrupted mid-call (the next reset
        of a plant a sweep worker keeps); the state of the old one is lost."""
        if self._host is not None:
            self._stop(self._host)
            self._host = None
        self._open()

    def _call(self, op: str, args: tuple, during: str):
        if self._closed:
            raise PlantError(f"{self._who} is closed")
        if op != "open" and (self._host is None or self._busy):
            if op != "reset":
                raise PlantError(f"{self._who}: its process stopped earlier (reset the plant to start a new one)")
            self._revive()
        process, requests, answers = self._host
        self._busy = True
        try:
            requests.send((op, args))
            answer = answers.recv()
        except (EOFError, OSError):
            raise self._crashed(process, during) from None
        self._busy = False
        if answer[0] == "error":
            raise _error(*answer[1:])
        return answer[1], _error(*answer[2]) if answer[2] else None

    def _crashed(self, process: subprocess.Popen, during: str) -> FmuCrashed:
        """The error for a host that ended during ``during`` (its call from the shared block)."""
        try:
            code = process.wait(timeout=CLOSE_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            process.kill()
            code = process.wait()
        call, t = self._marker.last()
        self._host, self._busy, self._outputs, self._deferred = None, False, None, None
        return FmuCrashed(f"{self._who} crashed in {call} (t = {t:.6g} s, {during}): {_ending(code)}")

    def _stop(self, host) -> None:
        process, requests, answers = host
        try:
            if not self._busy:
                requests.send(("close", ()))
                if answers.poll(CLOSE_TIMEOUT_S):
                    answers.recv()
        except (EOFError, OSError):
            pass
        finally:
            requests.close()
            if process.poll() is None:
                try:
                    process.wait(timeout=0 if self._busy else CLOSE_TIMEOUT_S)
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait()
            answers.close()
            self._busy = False


def _ending(code: int) -> str:
    """How a process ended, in words: ``killed by signal 11 (SIGSEGV)``, ``exited with status 0``."""
    if code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = "unknown signal"
        return f"killed by signal {-code} ({name})"
    return f"the process exited with status {code} inside the FMU, without an answer"


#: The error types the host's answers may name (anything else arrives as a PlantError).
def _error(type_name: str, message: str) -> BaseException:
    from plant_emulators.fmu.errors import FmuFileError

    known = {"PlantError": PlantError, "FmuFileError": FmuFileError, "FmuMapError": FmuFileError}
    cls = known.get(type_name) or getattr(builtins, type_name, None)
    if not (isinstance(cls, type) and issubclass(cls, Exception)):
        return PlantError(f"{type_name}: {message}")
    return cls(message)


# --- the host process ------------------------------------------------------------------------------
def _answer(fn, *args):
    """``("ok", value, deferred error or None)`` or ``("error", type, message)``."""
    try:
        return ("ok", fn(*args), None)
    except Exception as exc:
        return ("error", type(exc).__name__, str(exc))


def serve(requests: Connection, answers: Connection, marker: _Marker) -> int:
    """The FMU host's loop: open the FMU, then answer requests until ``close`` or the pipe's end."""
    from plant_emulators.fmu.backend import FmuPlant
    from plant_emulators.fmu.name_map import NameMap

    try:
        op, (name, version, path, maps) = requests.recv()
    except EOFError:
        return 0
    answer = _answer(FmuPlant, name, version, path, NameMap(**maps), None, marker.note)
    if answer[0] == "error":
        answers.send(answer)
        return 0
    plant = answer[1]
    answers.send(_with_outputs(plant, marker, lambda: None))
    handlers = {"reset": plant.reset, "set_parameters": plant.set_parameters, "step": plant.step,
                "outputs": lambda: None}
    while True:
        try:
            op, args = requests.recv()
        except EOFError:
            break
        if op == "close":
            answers.send(_answer(plant.close))
            return 0
        marker.time.value = plant.time
        answers.send(_with_outputs(plant, marker, handlers[op], *args))
    plant.close()
    return 0


def _with_outputs(plant, marker: _Marker, fn, *args):
    """Run ``fn``, then get the outputs; a failure getting them is deferred to ``outputs()``."""
    answer = _answer(fn, *args)
    if answer[0] == "error":
        return answer
    marker.time.value = plant.time
    outputs = _answer(plant.outputs)
    if outputs[0] == "error":
        return ("ok", None, outputs[1:])
    return ("ok", outputs[1], None)


def _host_main(argv: Sequence[str]) -> int:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the run decides
    try:
        ctypes.CDLL(None).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):
        pass
    req_fd, ans_fd, marker_fd = map(int, argv)
    marker = _Marker(marker_fd)
    return serve(Connection(req_fd, writable=False), Connection(ans_fd, readable=False), marker)


if __name__ == "__main__":
    sys.exit(_host_main(sys.argv[1:]))
