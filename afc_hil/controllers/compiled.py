"""The optional compiled path of the control laws' inner arithmetic (numba).

The Python laws are the default and the reference: readable, and what every result of the
project comes from. A law that has a compiled kernel (the pendulum IAFC,
:mod:`.rotary_pendulum.iafc_compiled`) uses it when the environment says
``AFC_HIL_COMPILED=1`` and numba is installed (``pip install afc-hil[compiled]``); the kernel
is the same operations in the same order, so every number is the same bit for bit
(``tests/controllers/test_compiled_path.py`` compares the two paths over every experiment).

Cost (docs/performance.md, "The compiled path"): numba and llvmlite are about 210 MB
installed; the first run compiles the kernel (about 2-3 s) and caches it next to its module;
a later process imports numba (about 0.5 s) and loads the kernel from the cache (about 0.6 s).
"""

from __future__ import annotations

import importlib
import os
from types import ModuleType

from .base import ConfigError

__all__ = ["ENVIRONMENT_VARIABLE", "compiled_kernel", "compiled_requested"]

#: The switch: ``1`` the compiled kernels, ``0`` or unset the Python laws.
ENVIRONMENT_VARIABLE = "AFC_HIL_COMPILED"


def compiled_requested() -> bool:
    """Whether ``AFC_HIL_COMPILED`` asks for the compiled kernels (``1``; ``0`` or unset: no).

    Raises
    ------
    ConfigError
        For any other value (the message names the variable and the value).
    """
    value = os.environ.get(ENVIRONMENT_VARIABLE, "").strip()
    if value in ("", "0"):
        return False
    if value == "1":
        return True
    raise ConfigError(f"{ENVIRONMENT_VARIABLE} must be 0 or 1, got {value!r}")


def compiled_kernel(module: str) -> ModuleType | None:
    """The kernel module ``module`` (relative to :mod:`afc_hil.controllers`) when the compiled
    path is requested, else None.

    Raises
    ------
    ConfigError
        If it is requested and numba is not installed.
    """
    if not compiled_requested():
        return None
    try:
        return importlib.import_module(f"afc_hil.controllers.{module}")
    except ModuleNotFoundError as exc:
        if exc.name not in ("numba", "llvmlite"):
            raise
        raise ConfigError(f"{ENVIRONMENT_VARIABLE}=1 needs numba: pip install 'afc-hil[compiled]'") from None
