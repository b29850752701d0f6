"""A registry of named factories: how plants, back ends, controllers, instruments and
transports are added to the bench in one place.

This module is a leaf (it imports nothing of the project), so both ``afc_hil`` and
``plant_emulators`` may use it.
"""

from __future__ import annotations

import functools
import typing
from collections.abc import Callable, Iterator, Mapping
from types import MappingProxyType
from typing import Any, Generic, TypeVar

T = TypeVar("T")


class UnknownNameError(KeyError):
    """Raised when a name is looked up that nothing registered."""

    def __str__(self) -> str:  # KeyError would quote the whole message
        return str(self.args[0])


class Registry(Generic[T]):
    """Map names to objects (classes or factories), filled by a decorator.

    Parameters
    ----------
    kind : str
        What the registry holds ("controller", "plant back end", ...), used in errors.

    Examples
    --------
    >>> CONTROLLERS = Registry("controller")
    >>> @CONTROLLERS.register("rip_lqr")
    ... class Lqr: ...
    >>> CONTROLLERS.get("rip_lqr") is Lqr
    True
    """

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._items: dict[str, T] = {}

    def register(self, name: str) -> Callable[[T], T]:
        """Decorator that registers its argument under ``name`` (once)."""

        def add(obj: T) -> T:
            if name in self._items and self._items[name] is not obj:
                raise ValueError(f"{self.kind} {name!r} is registered twice")
            self._items[name] = obj
            return obj

        return add

    def get(self, name: str) -> T:
        """Return what was registered under ``name``; the error lists the known names."""
        try:
            return self._items[name]
        except KeyError:
            known = ", ".join(sorted(self._items)) or "none"
            raise UnknownNameError(f"unknown {self.kind} {name!r} (known: {known})") from None

    def names(self) -> list[str]:
        """The registered names, sorted."""
        return sorted(self._items)

    def __contains__(self, name: object) -> bool:
        return name in self._items

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())


@functools.lru_cache(maxsize=512)
def field_types(cls: type) -> Mapping[str, Any]:
    """``typing.get_type_hints(cls)``, resolved once per class: the field types a registered
    dataclass is built from a config with (instruments, controllers' parameters, fault kinds).

    A class's annotations do not change once it is defined, and resolving them evaluates each
    string annotation again (~0.25 ms per class, four to five classes per run); so every run
    after the first reads them from here. Read-only (a ``MappingProxyType``).
    """
    return MappingProxyType(typing.get_type_hints(cls))
