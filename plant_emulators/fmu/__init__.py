"""The FMU side of the plants: code generation from the variables tables (``codegen``),
compilation and packaging (``build``), the default FMU folder (``locate``), and the fmpy
back end registered as ``"fmu2"`` / ``"fmu3"`` (``backend``). See docs/fmus.md."""

from .errors import FmuFileError

__all__ = ["FmuFileError"]
