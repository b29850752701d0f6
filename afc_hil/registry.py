"""A registry of named factories: how plants, back ends, controllers, instruments and
transports are added to the bench in one place.

This module is a leaf (it imports nothing of the project), so both ``afc_hil`` and
``plant_emulators`` may use it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Generic, TypeVar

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
