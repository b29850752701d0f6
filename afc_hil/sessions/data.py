"""A recorded session in memory: what the master records live and what the review tools
read back from an MCAP file, so metrics and figures are computed the same way from both.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from itertools import chain
from typing import Protocol

import numpy as np

from afc_hil.sessions.rows import Message, values_at  # noqa: F401 (values_at: re-exported for the master)

#: The channels every session has (design.md); rig runs add /timing, /can/rx, /can/tx.
CHANNELS = ("/plant/state", "/sensors", "/reference", "/control", "/controller/diagnostics")

#: Channels with any number of messages per tick (every CAN frame of a rig run; a fault's start
#: and end, docs/faults.md): not ticks, so never trimmed to the other channels' length when a
#: truncated file is read.
EVENT_CHANNELS = ("/can/rx", "/can/tx", "/faults")


@dataclass
class SessionData:
    """Channel name -> field name -> array over the ticks (every channel has ``t`` in s).

    ``metadata`` holds strings: the experiment file's text, the project and FMU versions,
    and the run's plant, controller, conditions, disturbance, seed and actuator limits.
    """

    channels: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    metadata: dict[str, str] = field(default_factory=dict)

    def channel(self, name: str) -> dict[str, np.ndarray]:
        """One channel's fields; KeyError names the channels that exist."""
        try:
            return self.channels[name]
        except KeyError:
            raise KeyError(f"session has no channel {name!r} (has: {sorted(self.channels)})") from None


class Observer(Protocol):
    """Something that watches a run and never changes it (the MCAP log, the recorder).

    ``start`` gets the metadata and, for each channel, its field names (for the JSON schema);
    ``record`` gets one tick's messages (channel -> fields, ``t`` not included); an observer
    that keeps them must copy them (or serialize them) inside ``record``. ``finish`` is
    called once, also when the run stopped with an error, so nothing logged is lost.

    An observer whose ``finish`` waits for another process (the MCAP writer) may also have
    ``begin_finish()``: the master calls it on every observer that has one before it calls
    any ``finish``, so the waiting overlaps the other observers' own finishing (the recorder
    making its arrays). ``begin_finish`` hands over what is left and does not wait; ``finish``
    waits and says what went wrong. :func:`begin_finish` calls it where there is one.
    """

    def start(self, metadata: Mapping[str, str], fields: Mapping[str, tuple[str, ...]]) -> None: ...

    def record(self, t: float, messages: Mapping[str, Message]) -> None: ...

    def finish(self) -> None: ...


def begin_finish(observer: Observer) -> None:
    """``observer.begin_finish()`` if it has one (see :class:`Observer`); a wrapper observer
    passes it on to the observer it wraps with this."""
    begin = getattr(observer, "begin_finish", None)
    if begin is not None:
        begin()


class RowObserver(Observer, Protocol):
    """An observer that also takes a tick as rows, the master's fast path (no dict per channel).

    ``record_rows(t, rows)``: ``rows`` holds one tuple of values per channel, channels in the
    order of the ``fields`` mapping given to ``start`` and values in the order of its field
    names. The tuples are immutable, so the observer may keep them as they are.
    """

    def record_rows(self, t: float, rows: tuple[tuple[float | int | str, ...], ...]) -> None: ...


class Recorder:
    """Observer that keeps every tick and hands back a :class:`SessionData`.

    It keeps each channel's values as a tuple per tick (copied from the messages at
    ``record`` time, so the master may reuse message dicts) and makes the columns in
    :meth:`data`. A tick given as rows is kept as the master's tuple itself (one append a
    tick) and shared out to the channels when :meth:`data` or :meth:`record` is called.

    :meth:`finish` makes the arrays already (the master calls it while a session's writer
    process writes the summary and the footer, ~2 ms of a logged run that the arrays' ~1.5 ms
    now overlap: docs/performance.md, round 8), and the next :meth:`data` hands them over if
    no tick came since; every other call makes them anew, as before.
    """

    def __init__(self) -> None:
        self._t: list[float] = []
        self._fields: dict[str, tuple[str, ...]] = {}
        self._rows: dict[str, list[tuple]] = {}
        self._row_ticks: list[tuple] = []  # record_rows' ticks not yet shared out to _rows
        self._metadata: dict[str, str] = {}
        self._made: tuple[int, SessionData] | None = None  # finish()'s arrays and how many ticks they hold

    def start(self, metadata: Mapping[str, str], fields: Mapping[str, tuple[str, ...]]) -> None:
        self._metadata = dict(metadata)
        self._t = []
        self._fields = {name: tuple(names) for name, names in fields.items()}
        self._rows = {name: [] for name in fields}
        self._row_ticks = []
        self._made = None

    def record(self, t: float, messages: Mapping[str, Message]) -> None:
        self._share_out()
        self._t.append(t)
        for name, message in messages.items():
            self._rows[name].append(tuple([message[f] for f in self._fields[name]]))

    def record_rows(self, t: float, rows: tuple[tuple[float | int | str, ...], ...]) -> None:
        self._t.append(t)
        self._row_ticks.append(rows)

    def _share_out(self) -> None:
        """Each kept row tick's rows to their channels, in tick order (a short tick: its first channels)."""
        ticks, channels = self._row_ticks, tuple(self._rows.values())
        if not ticks:
            return
        if all(len(rows) == len(channels) for rows in ticks):
            for channel, rows in zip(channels, zip(*ticks)):
                channel += rows
        else:  # not the master's rows: each tick as far as it goes
            for rows in ticks:
                for channel, row in zip(channels, rows):
                    channel.append(row)
        ticks.clear()

    def finish(self) -> None:
        """Make the arrays now, for the next :meth:`data` (if they cannot be made, that call
        makes them again and says why, as it always has)."""
        try:
            self._made = (len(self._t), self._arrays())
        except Exception:  # the error is data()'s to raise, where the caller expects it
            self._made = None

    def data(self) -> SessionData:
        """The ticks recorded so far, as arrays (string fields become object arrays)."""
        made, self._made = self._made, None
        if made is not None and made[0] == len(self._t):
            return made[1]
        return self._arrays()

    def _arrays(self) -> SessionData:
        self._share_out()
        t = np.asarray(self._t, dtype=float)
        channels = {}
        for name, names in self._fields.items():
            rows = self._rows[name]
            n = len(rows) if names else len(t)
            out: dict[str, np.ndarray] = {"t": t[:n]}
            out.update(zip(names, _columns(len(names), rows)))
            channels[name] = out
        return SessionData(channels, dict(self._metadata))


def _columns(width: int, rows: list[tuple]) -> list[np.ndarray]:
    """Each field's column of ``rows`` (tuples of ``width`` values): a float array, or an
    object array for a field whose first value is a string.

    A channel of numbers only (every row ``width`` long) is read into one table at once and
    its columns are the rows of the table's transpose, each contiguous: half the time of an
    array per column. Anything else (a string, a row of another length, a value that is no
    number) takes the column-by-column path, which says what is wrong as it always has.
    """
    if rows and width and not any(isinstance(v, str) for v in rows[0]) and set(map(len, rows)) == {width}:
        try:
            table = np.fromiter(chain.from_iterable(rows), dtype=float, count=len(rows) * width)
        except (TypeError, ValueError):
            pass
        else:
            return list(np.ascontiguousarray(table.reshape(len(rows), width).T))
    columns = zip(*rows) if rows else ((),) * width
    return [np.asarray(values, dtype=object if values and isinstance(values[0], str) else float) for values in columns]
