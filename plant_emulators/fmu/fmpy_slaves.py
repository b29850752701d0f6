"""fmpy's co-simulation classes, with their FMI functions' C signatures read once per class.

On every new instance, fmpy's ``_loadFunctions`` walks the instance's members
(``inspect.getmembers``) and reads each FMI wrapper's signature (``inspect.signature``) to
set the argument and result types of the library's C function of the same name: ~1.5–2 ms
of the ~4 ms a fresh :class:`~plant_emulators.fmu.backend.FmuPlant` takes, and the same
answer for every instance of a class, since the signatures are the class's source code.
:class:`FMU2Slave` and :class:`FMU3Slave` let fmpy do it for the first instance, keep what it
set (each function's name, ``argnames``, ``argtypes`` and ``restype``) and give the next
instances' functions the same. An fmpy without ``_loadFunctions`` or its ``_functions``
table never calls this, or is not remembered: then fmpy loads as it always did.
"""

from __future__ import annotations

import ctypes
from typing import Any

from fmpy.fmi2 import FMU2Slave as _Fmpy2Slave
from fmpy.fmi3 import FMU3Slave as _Fmpy3Slave

__all__ = ["FMU2Slave", "FMU3Slave"]

#: One function's (name in the library, argnames, argtypes, restype), as fmpy set them.
Signature = tuple[str, list[str], list[Any], Any]


class _SignaturesOnce:
    """The ``_loadFunctions`` of a class whose signatures are kept after its first instance."""

    _signatures: dict[str, Signature] | None = None

    def _loadFunctions(self) -> None:  # noqa: N802 (fmpy's name)
        signatures = type(self).__dict__.get("_signatures")
        if signatures is None:
            super()._loadFunctions()
            functions = getattr(self, "_functions", None)
            if isinstance(functions, dict):  # an fmpy without the table: loaded its own way each time
                type(self)._signatures = _kept(functions)
            return
        dll: ctypes.CDLL = self.dll
        for key, (name, argnames, argtypes, restype) in signatures.items():
            function = getattr(dll, name)
            function.argnames, function.argtypes, function.restype = argnames, argtypes, restype
            self._functions[key] = function


def _kept(functions: dict[str, Any]) -> dict[str, Signature]:
    """What fmpy set on each function, copied (a list fmpy shares is not ours to alias)."""
    return {key: (f.__name__, list(f.argnames), list(f.argtypes), f.restype) for key, f in functions.items()}


class FMU2Slave(_SignaturesOnce, _Fmpy2Slave):
    """fmpy's ``FMU2Slave``, signatures read once (see the module docstring)."""


class FMU3Slave(_SignaturesOnce, _Fmpy3Slave):
    """fmpy's ``FMU3Slave``, signatures read once (see the module docstring)."""
