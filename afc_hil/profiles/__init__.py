"""The plants' profiles, found by name: ``profile("RotaryPendulum")`` is the ``PROFILE`` of the
module ``afc_hil.profiles.rotary_pendulum``.

A profile (:class:`afc_hil.profiles.plant_profile.PlantProfile`) is everything the bench knows about
a plant beyond its physics: its conditions table, its metrics, its report columns, its figure
style and its bus frames. No list names the plants: plant ``Name`` lives in the module
``snake_case(Name)`` of this package (``BallBeam`` -> ``ball_beam``), imported on first use
(the import system's ``sys.modules`` caches it), as python-can's interface table maps names to
modules. Adding a plant is adding its module (docs/architecture.md, "Adding a plant").

This module is a leaf: it imports nothing of the project but ``afc_hil.registry``, so every wing
may ask it for a plant's data at run time (``afc_hil.experiment.conditions.CONDITIONS``,
``afc_hil.review.metrics.PLANT_METRICS``, ``afc_hil.review.figures.FIGURE_STYLES``,
``afc_hil.reproduction.sections.REPORT_COLUMNS`` are :class:`ProfileField` views of it).
:class:`ModuleTable` is the rule itself; the Python emulators (``plant_emulators.models``) find
their modules with it too.
"""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil
import re
from collections.abc import Iterator
from types import ModuleType
from typing import Any

from afc_hil.registry import UnknownNameError

#: A plant name: CamelCase, starting with a capital (``RotaryPendulum``, ``ToyLag``).
_PLANT_NAME = re.compile(r"[A-Z][A-Za-z0-9]*")
_WORD_START = re.compile(r"(?<=[a-z0-9])(?=[A-Z])")


def snake_case(name: str) -> str:
    """The module name of plant ``name``: ``RotaryPendulum`` -> ``rotary_pendulum``.

    An underscore goes before every capital that follows a small letter or a digit, then
    everything is lower case.
    """
    return _WORD_START.sub("_", name).lower()


def camel_case(module: str) -> str:
    """The plant name of module ``module``: ``tank_process`` -> ``TankProcess`` (the inverse
    of :func:`snake_case` for names whose words are capitalized)."""
    return "".join(word.capitalize() for word in module.split("_"))


class ModuleTable:
    """The entries of a package, one module each, found by name (nothing is imported up front).

    Entry ``Name`` is the module ``<package>.<snake_case(Name)>``, searched along the package's
    ``__path__`` as it is at the call (a folder appended there adds entries).

    Parameters
    ----------
    package : str
        Dotted name of the package holding one module per entry.
    kind : str
        What an entry is ("plant profile", "Python plant model"), used in errors.
    helpers : tuple of str
        Modules of the package that are not entries (``plant_profile``, ``base``).
    """

    def __init__(self, package: str, kind: str, helpers: tuple[str, ...] = ()) -> None:
        self.package = package
        self.kind = kind
        self.helpers = frozenset(helpers)

    def module_name(self, name: str) -> str | None:
        """``<package>.<snake_case(name)>``, or None for a name that cannot be an entry."""
        if not isinstance(name, str) or not _PLANT_NAME.fullmatch(name) or snake_case(name) in self.helpers:
            return None
        return f"{self.package}.{snake_case(name)}"

    def find(self, name: str) -> ModuleType | None:
        """The module of entry ``name``, imported on first use; None if there is none.

        An error raised while importing a module that exists is not caught.
        """
        qualified = self.module_name(name)
        if qualified is None or importlib.util.find_spec(qualified) is None:
            return None
        return importlib.import_module(qualified)

    def module(self, name: str) -> ModuleType:
        """The module of entry ``name``; UnknownNameError lists the entries there are."""
        found = self.find(name)
        if found is None:
            qualified = self.module_name(name)
            where = f"its module would be {qualified}" if qualified else "a plant's name is CamelCase, e.g. BallBeam"
            raise UnknownNameError(f"unknown {self.kind} {name!r} (known: {', '.join(self.names()) or 'none'}; {where})")
        return found

    def names(self) -> list[str]:
        """Every entry's name, from the modules on the package's ``__path__`` (none imported)."""
        path = importlib.import_module(self.package).__path__
        return sorted({camel_case(m.name) for m in pkgutil.iter_modules(path)
                       if not m.ispkg and not m.name.startswith("_") and m.name not in self.helpers})

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and self.find(name) is not None


#: The profile modules of this package (``plant_profile.py`` holds the dataclass, not a plant).
PROFILES = ModuleTable(__name__, "plant profile", helpers=("plant_profile",))


class ProfileError(ValueError):
    """A profile module that does not define the profile its name promises."""


def find_profile(name: str) -> Any | None:
    """The :class:`~afc_hil.profiles.plant_profile.PlantProfile` of plant ``name``, None if it has
    no profile module. ProfileError if the module's ``PROFILE`` is missing or names another plant."""
    module = PROFILES.find(name)
    if module is None:
        return None
    found = getattr(module, "PROFILE", None)
    if getattr(found, "name", None) != name:
        raise ProfileError(f"{module.__file__}: PROFILE must be the PlantProfile of {name!r}, "
                           f"got {getattr(found, 'name', found)!r}")
    return found


def profile(name: str) -> Any:
    """The :class:`~afc_hil.profiles.plant_profile.PlantProfile` of plant ``name``.

    Raises
    ------
    UnknownNameError
        If there is no module ``afc_hil.profiles.<snake_case(name)>``; the message lists the
        profiles there are.
    """
    found = find_profile(name)
    if found is None:
        PROFILES.module(name)  # raises, listing the profiles
    return found


def profile_names() -> list[str]:
    """The plants with a profile, sorted (from the package's modules, none imported)."""
    return PROFILES.names()


class ProfileField:
    """One field of every plant's profile, read as a :class:`afc_hil.registry.Registry` is.

    ``CONDITIONS = ProfileField("plant conditions", "conditions")``: ``CONDITIONS.get(name)``
    is ``profile(name).conditions``; ``name in CONDITIONS`` is True if plant ``name`` has a
    profile whose field is not None. Nothing is registered: the profiles are the only record.
    """

    def __init__(self, kind: str, field: str) -> None:
        self.kind = kind
        self.field = field

    def get(self, name: str) -> Any:
        """The field of plant ``name``'s profile; UnknownNameError lists the plants that have it."""
        found = find_profile(name)
        value = getattr(found, self.field) if found is not None else None
        if value is None:
            raise UnknownNameError(f"unknown {self.kind} {name!r} (known: {', '.join(self.names()) or 'none'})")
        return value

    def names(self) -> list[str]:
        """The plants whose profile has this field (imports every profile)."""
        return [name for name in profile_names() if name in self]

    def __contains__(self, name: object) -> bool:
        if not isinstance(name, str):
            return False
        found = find_profile(name)
        return found is not None and getattr(found, self.field) is not None

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())
