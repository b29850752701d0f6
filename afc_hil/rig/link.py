"""What a link between the rig node and the controller node must do, whatever carries it.

A link moves the plain values of :mod:`afc_hil.loop.messages` (the raw readings one way, the
raw command the other) and the rig's status. :class:`RigLink` is the rig's end, used on the
real-time thread: every method returns at once (no blocking I/O). :class:`ControllerLink` is
the controller's end: it blocks for the next measurement. CAN (:mod:`afc_hil.rig.can_link`)
and Modbus TCP (:mod:`afc_hil.rig.modbus_link`) implement both; a transport is registered in
:data:`LINKS` by name.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from afc_hil.can.modes import MODE_HALTED, MODE_REBOOTING, MODE_RUN, MODE_SAFE, MODE_WAITING  # the rig's modes
from afc_hil.registry import Registry


@dataclass(frozen=True)
class RigStatus:
    """What the rig reports each tick: mode (run/safe/halted), watchdog tripped, a fault code,
    the tick overruns and the rejected frames (or writes) so far."""

    mode: int
    watchdog_tripped: bool
    fault: int
    overruns: int
    rejected: int


@dataclass(frozen=True)
class ReceivedCommand:
    """A command that passed every check: the tick it answers (mod the link's counter range),
    the raw command (a DAC code), the re-arm flag, and when it arrived (monotonic ns)."""

    tick: int
    value: int
    rearm: bool
    received_ns: int


class LinkError(RuntimeError):
    """The link cannot be opened or has failed (one line, naming the link and the cause)."""


class RigLink(Protocol):
    """The rig's end of a link. Never blocks, except ``wait_command`` (it waits at most its
    timeout for the next command: the rig calls it inside the command window, or in lockstep)
    and ``wait_peer`` (before the first tick). A command's ``tick`` is k mod ``tick_modulus``.

    A link whose calibration is a message, not a register (CAN), also has the rejoin protocol
    (docs/rig.md, "Rejoining"): ``join_due()``, ``wait_join(timeout_s)``, ``send_join(k,
    calibration, status)`` (the rig node sends it instead of ``send_calibration``), and for a rig
    restart ``prepare_power_cycles(n)`` and ``power_cycle(k)``; the rig node asks for them by name."""

    tick_modulus: int

    def wait_peer(self, timeout_s: float) -> None: ...

    def wait_command(self, timeout_s: float) -> list[ReceivedCommand]: ...

    def take_frames(self) -> list[tuple[int, str, int, str, str]]: ...

    def send_measurement(self, k: int, readings: tuple[int, ...]) -> None: ...

    def send_calibration(self, calibration: tuple[tuple[float, ...], ...]) -> None: ...

    def poll_commands(self) -> list[ReceivedCommand]: ...

    def send_status(self, status: RigStatus) -> None: ...

    @property
    def rejected(self) -> int: ...

    def close(self) -> None: ...


class ControllerLink(Protocol):
    """The controller's end of a link; ``status`` holds the rig's last Status signals. A CAN end
    also has ``take_calibration()``: a new Join's calibration (after a rig restart), once."""

    status: dict[str, int]

    def take_frames(self) -> list[tuple[int, str, int, str, str]]: ...

    def receive_calibration(self, n_sensors: int, timeout_s: float) -> tuple[tuple[float, ...], ...]: ...

    def receive_measurement(self, timeout_s: float) -> tuple[int, tuple[int, ...]] | None: ...

    def send_command(self, k: int, value: int, rearm: bool) -> None: ...

    @property
    def rejected(self) -> int: ...

    def close(self) -> None: ...


class LinkFactory(Protocol):
    """A transport as :data:`LINKS` holds it: ``open(role, spec, loop, plant)`` builds the rig's
    (``role = "rig"``) or the controller's end from the run's :class:`~afc_hil.rig.nodes.LinkSpec`
    (channel, port, bus timing), its loop (the DAC's bits, the sensors) and its plant's name."""

    def open(self, role: str, spec, loop, plant: str): ...


#: Transports by name. A module ``afc_hil/rig/<name>_link.py`` registers its transports here
#: when imported; :func:`find_link` imports every such module on first use (no list names them).
LINKS: Registry[LinkFactory] = Registry("rig transport")


def _import_link_modules() -> None:
    import importlib
    import pkgutil

    import afc_hil.rig as package

    for info in pkgutil.iter_modules(package.__path__):
        if info.name.endswith("_link"):
            importlib.import_module(f"{package.__name__}.{info.name}")


def find_link(name: str) -> LinkFactory:
    """The transport ``name``; ``UnknownNameError`` lists the known ones."""
    if name not in LINKS:
        _import_link_modules()
    return LINKS.get(name)


def link_names() -> list[str]:
    """Every transport's name."""
    _import_link_modules()
    return LINKS.names()
