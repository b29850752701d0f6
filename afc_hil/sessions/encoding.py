"""JSON encoding of session messages: a channel's codec, its row template, its JSON schema.

A session message is ``{"t": <s>, <field>: <value>, ...}`` as compact JSON (design.md, "MCAP
session"). Numbers are written as the shortest round-trip ``repr``, strings with
``json.dumps``, and non-finite numbers as ``null`` (JSON has no NaN; the reader turns ``null``
back into NaN). :class:`ChannelCodec` writes a message given as a dict (the general encoder)
or as a value tuple in the channel's field order (through :class:`RowTemplate`, a
precompiled ``%`` format that gives the same bytes in a fraction of the time), or a batch of
those tuples at once (:meth:`ChannelCodec.encode_rows`: one ``%`` of the template repeated,
split at the newlines no JSON message of the bench contains: the same bytes again).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from itertools import chain
from math import fsum, isfinite

from afc_hil.sessions.rows import Message as TickMessage
from afc_hil.sessions.rows import values_at

__all__ = ["ChannelCodec", "RowTemplate", "json_schema"]

_DUMPS = json.JSONEncoder(separators=(",", ":"), allow_nan=False).encode


def _json_value(value: float | int | str | None) -> str:
    """One field value as JSON text: numbers as shortest round-trip repr, NaN/inf as null."""
    if isinstance(value, str):
        return json.dumps(value)
    number = float(value)
    return float.__repr__(number) if math.isfinite(number) else "null"


def _json_string(value: str) -> str:
    """A string field as JSON text; TypeError for anything else (the row takes the general path)."""
    if type(value) is not str:
        raise TypeError(value)
    return json.dumps(value)


@dataclass(frozen=True)
class RowTemplate:
    """A channel's precompiled JSON text, ``'{"t":%s,"u":%s,"mode":%s}'``, typed from its first row.

    Numbers are written with ``float.__repr__`` and strings with ``json.dumps``, exactly as
    the general encoder writes them; a row it cannot write the same way (a NaN or inf, an int,
    a bool, a field whose type changed) is left to the general encoder.
    """

    template: str
    numbers: Callable[[tuple], tuple] | None  # None: every field is a number
    convert: tuple[Callable[[object], str], ...]
    #: n -> the template n times, newline-separated (made on first use per batch size).
    _joined: dict[int, str] = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def of(cls, fields: tuple[str, ...], first: tuple) -> "RowTemplate":
        """The template of a channel with ``fields``, typed from the values of ``first``."""
        keys = (json.dumps(f).replace("%", "%%") for f in fields)  # a '%' in a name is text
        template = '{"t":%s' + "".join(f",{key}:%s" for key in keys) + "}"
        text = tuple(isinstance(v, str) for v in first)
        numeric = tuple(i for i, is_text in enumerate(text) if not is_text)
        numbers = None if len(numeric) == len(fields) else values_at(numeric)
        return cls(template, numbers, tuple(_json_string if is_text else float.__repr__ for is_text in text))

    def encode(self, t: float, row: tuple) -> bytes | None:
        """The row as JSON bytes, or None if it needs the general encoder."""
        try:  # fsum: exact, and no numpy overflow warnings for numpy scalars
            if not isfinite(fsum(row if self.numbers is None else self.numbers(row)) + t):
                return None  # a NaN or an inf (or a sum that overflows): nulls to write
            if self.numbers is None:
                return (self.template % (float.__repr__(t), *map(float.__repr__, row))).encode()
            return (self.template % (float.__repr__(t), *map(_call, self.convert, row))).encode()
        except (TypeError, ValueError, OverflowError):  # a non-number, or inf - inf / overflow in fsum
            return None

    def encode_many(self, ts: list[float], rows: list[tuple]) -> list[bytes] | None:
        """:meth:`encode` of every ``(ts[i], rows[i])``, in one ``%`` of the template repeated
        (split at the newlines: a message has none, its strings are JSON-escaped); None if any
        row needs the general encoder (then :meth:`encode` row by row says which)."""
        n = len(rows)
        joined = self._joined.get(n)
        if joined is None:
            joined = self._joined[n] = "\n".join([self.template] * n)
        try:  # every value finite (a NaN, an inf or an overflow: some row has nulls to write)
            numeric = rows if self.numbers is None else map(self.numbers, rows)
            if not isfinite(fsum(chain(ts, chain.from_iterable(numeric)))):
                return None
            flat: list = []
            for t, row in zip(ts, rows):
                flat.append(t)
                flat += row
            if self.numbers is None:
                texts = tuple(map(float.__repr__, flat))
            else:
                texts = tuple(map(_call, (float.__repr__, *self.convert) * n, flat))
            return (joined % texts).encode().split(b"\n")
        except (TypeError, ValueError, OverflowError):  # a non-number (or a changed type), inf - inf
            return None


def _call(convert: Callable[[object], str], value: object) -> str:
    return convert(value)


@dataclass
class ChannelCodec:
    """How one channel's messages are encoded: its field names, the JSON key prefixes, and the
    row template (made from the channel's first row)."""

    fields: tuple[str, ...]
    prefixes: tuple[str, ...]
    rows: RowTemplate | None = None

    @classmethod
    def of(cls, fields: tuple[str, ...]) -> "ChannelCodec":
        """The codec of a channel with these field names (``t`` is implicit)."""
        return cls(fields, tuple(f",{json.dumps(f)}:" for f in fields))

    def encode(self, t: float, message: TickMessage) -> bytes:
        """``{"t": t, field: value, ...}`` as compact JSON (NaN and inf as null)."""
        row = {"t": t}
        for f in self.fields:
            row[f] = message[f]
        try:  # the C encoder; it refuses NaN/inf (not JSON), which the slow path writes as null
            return _DUMPS(row).encode()
        except (ValueError, TypeError):
            body = "".join(p + _json_value(message[f]) for p, f in zip(self.prefixes, self.fields))
            return ('{"t":' + _json_value(t) + body + "}").encode()

    def encode_row(self, t: float, row: tuple) -> bytes:
        """The same bytes as :meth:`encode` of ``dict(zip(fields, row))``, through the template."""
        if self.rows is None:
            self.rows = RowTemplate.of(self.fields, row)
        data = self.rows.encode(t, row)
        return data if data is not None else self.encode(t, dict(zip(self.fields, row)))

    def encode_rows(self, ts: list[float], rows: list[tuple]) -> list[bytes]:
        """:meth:`encode_row` of each ``(ts[i], rows[i])``: the same bytes, the batch in one go
        when every value is a finite number (or a string where the first row had one)."""
        if not rows:
            return []
        if self.rows is None:
            self.rows = RowTemplate.of(self.fields, rows[0])
        if len(rows) != len(ts) or any(len(row) != len(self.fields) for row in rows):
            return [self.encode_row(t, row) for t, row in zip(ts, rows)]
        data = self.rows.encode_many(ts, rows)
        return data if data is not None else [self.encode_row(t, row) for t, row in zip(ts, rows)]


def json_schema(channel: str, fields: tuple[str, ...], first: TickMessage) -> dict:
    """The JSON schema of a channel: ``t`` (s) and each field, typed from the first tick.

    A field whose first value is a string is ``"type": "string"``; every other field is
    ``"type": ["number", "null"]`` (null stands for NaN or inf).
    """
    props: dict[str, dict] = {"t": {"type": "number", "description": "experiment time (s)"}}
    for f in fields:
        props[f] = {"type": "string"} if isinstance(first[f], str) else {"type": ["number", "null"]}
    return {"title": channel, "type": "object", "properties": props, "required": ["t", *fields]}
