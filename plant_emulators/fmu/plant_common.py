"""What an FMU plant in this process and one in an FMU host have alike: the clock, the FMI
version flag and the context-manager lifetime (both close the FMU on exit and on collection).

A subclass sets ``_time`` (s) and ``fmi_version`` (2 or 3) and defines ``close()``.
"""

from __future__ import annotations

__all__ = ["FmuPlantCommon"]


class FmuPlantCommon:
    """The Plant protocol's ``time`` and ``fmi3``, and ``with`` / ``__del__`` calling ``close()``."""

    _time: float
    fmi_version: int

    @property
    def time(self) -> float:
        """Simulated time since the last reset (s)."""
        return self._time

    @property
    def fmi3(self) -> bool:
        """True for an FMI 3.0 FMU (the session metadata's ``plant_backend``)."""
        return self.fmi_version == 3

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # interpreter shutdown: nothing left to free safely
            pass
