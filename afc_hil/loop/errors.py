"""The tick's error boundary: what a user's mistake is (one line) and what a bug is (itself,
with the tick, the time and the side added as a note).

A run that stops on an :data:`EXPECTED_ERRORS` type (a plant refusing a value, a bad
instrument input, an FMU file, a scenario or reference setting, a session file) becomes a
one-line :class:`RunError` naming the tick and the time, the original chained as its cause.
Anything else (``TypeError``, ``AttributeError``, ``ZeroDivisionError``, ... in the bench or in
a user's controller) is a bug: it propagates as itself, with a note
``"afc-hil: raised at tick k (t = … s) on the <side> side"`` so a traceback shows where.
"""

from __future__ import annotations

from afc_hil.controllers.base import ConfigError
from plant_emulators.fmu.errors import FmuFileError
from plant_emulators.instruments import InstrumentError
from plant_emulators.plant import PlantError

from afc_hil.loop.references import ReferenceError
from afc_hil.loop.scenario import ScenarioError
from afc_hil.sessions.mcap_log import SessionFileError


class RunError(RuntimeError):
    """A run stopped: the message names the tick, the time and the cause."""


#: The error types a run stops on without a bug: a value refused, a file, a setting.
EXPECTED_ERRORS: tuple[type[BaseException], ...] = (
    RunError, PlantError, InstrumentError, FmuFileError, ConfigError, ScenarioError, ReferenceError,
    SessionFileError, OSError,
)

#: The sides of the tick (and the observers, which only watch).
RIG, CONTROLLER, OBSERVER = "rig", "controller", "observer"


def where(k: int | None, t: float, side: str) -> str:
    """``"tick 7 (t = 0.07 s) on the controller side"`` (``k`` None: the reset before tick 0)."""
    at = "the reset before tick 0" if k is None else f"tick {k} (t = {t:.6g} s)"
    return f"{at} on the {side} side"


def stopped(exc: BaseException, k: int | None, t: float, side: str) -> BaseException:
    """The exception to raise for ``exc`` at tick ``k`` on ``side``: a :class:`RunError` for an
    expected type (``raise stopped(...) from exc``), else ``exc`` itself with a note added."""
    if isinstance(exc, EXPECTED_ERRORS):
        if k is None:
            return RunError(f"run could not start ({where(k, t, side)}): {type(exc).__name__}: {exc}")
        return RunError(f"run stopped at {where(k, t, side)}: {type(exc).__name__}: {exc}")
    exc.add_note(f"afc-hil: raised at {where(k, t, side)}")
    return exc
