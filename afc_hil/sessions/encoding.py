"""JSON encoding of session messages: a channel's codec, its row template, its JSON schema.

A session message is ``{"t": <s>, <field>: <value>, ...}`` as compact JSON (design.md, "MCAP
session"). Numbers are written as the shortest round-trip ``repr``, strings with
``json.dumps``, and non-finite numbers as ``null`` (JSON has no NaN; the reader turns ``null``
back into NaN). :class:`ChannelCodec` writes a message given as a dict (the general encoder)
or as a value tuple in the channel's field order (through :class:`RowTemplate`, a
precompiled ``%`` format that gives the same bytes in a fraction of the time), or a batch of
those tuples at once (:meth:`ChannelCodec.encode_rows`: one ``%`` of the template repeated,
split at the newlines no JSON message of the bench contains, its numbers formatted by one
``orjson.dumps`` of them all and made ``repr``'s text where orjson's layout differs: the same
bytes again).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from math import fsum, isfinite

import orjson

from afc_hil.sessions.rows import Message as TickMessage
from afc_hil.sessions.rows import values_at

__all__ = ["ChannelCodec", "RowTemplate", "json_schema", "number_texts"]

#: Where orjson's text of a float may not be ``float.__repr__``'s. Both write the shortest
#: digits that round-trip, but orjson writes 1e-5 <= |x| < 1e-4 in fixed notation ("0.00001"
#: for repr's "1e-05") and a one-digit negative exponent without repr's zero ("1e-7" for
#: "1e-07"); every other finite float it writes as repr does (tests/bench/test_mcap_log.py
#: checks this at every power of two and of ten, and a property test over any floats).
_NOT_AS_REPR_MARKERS = (b"e-", b"0.0000")
#: How many distinct strings a row template remembers the JSON text of.
_STRINGS_KEPT = 256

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
    strings: Callable[[tuple], tuple] = lambda row: ()  # the string fields' values
    #: n -> the template n times (bytes), newline-separated (made on first use per batch size).
    _joined: dict[int, bytes] = field(default_factory=dict, compare=False, repr=False)
    #: n -> the picker that puts n rows' number and string texts in the template's order.
    _order: dict[int, Callable[[list], tuple]] = field(default_factory=dict, compare=False, repr=False)
    #: a string value -> its JSON text, for the first _STRINGS_KEPT values met.
    _strings: dict[str, bytes] = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def of(cls, fields: tuple[str, ...], first: tuple) -> "RowTemplate":
        """The template of a channel with ``fields``, typed from the values of ``first``."""
        keys = (json.dumps(f).replace("%", "%%") for f in fields)  # a '%' in a name is text
        template = '{"t":%s' + "".join(f",{key}:%s" for key in keys) + "}"
        text = tuple(isinstance(v, str) for v in first)
        numeric = tuple(i for i, is_text in enumerate(text) if not is_text)
        numbers = None if len(numeric) == len(fields) else values_at(numeric)
        strings = values_at(tuple(i for i, is_text in enumerate(text) if is_text))
        return cls(template, numbers, tuple(_json_string if is_text else float.__repr__ for is_text in text), strings)

    def string_fields(self) -> tuple[bool, ...]:
        """Per field, True if the template writes it as a string (the first row's was one)."""
        return tuple(c is _json_string for c in self.convert)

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
        (split at the newlines: a message has none, its strings are JSON-escaped), its numbers
        written all at once by :func:`number_texts`; None if a value needs the general encoder
        (then :meth:`encode` row by row says which)."""
        n = len(rows)
        joined = self._joined.get(n)
        if joined is None:
            joined = self._joined[n] = b"\n".join([self.template.encode()] * n)
        numbers: list = []
        if self.numbers is None:
            for t, row in zip(ts, rows):
                numbers.append(t)
                numbers += row
            texts = number_texts(numbers)
        else:
            texts = self._mixed_texts(ts, rows, numbers)
        return None if texts is None else (joined % tuple(texts)).split(b"\n")

    def _mixed_texts(self, ts: list[float], rows: list[tuple], numbers: list) -> list[bytes] | None:
        """The texts of a batch of a channel with string fields, in the template's order: the
        numbers at once, each string by ``json.dumps``; None if a value's type changed."""
        strings: list[bytes] = []
        to_text = self._string_text
        try:
            for t, row in zip(ts, rows):
                numbers.append(t)
                numbers += self.numbers(row)
                strings += map(to_text, self.strings(row))
        except TypeError:  # a string field holds something else now
            return None
        texts = number_texts(numbers)
        if texts is None:
            return None
        order = self._order.get(len(rows))
        if order is None:
            order = self._order[len(rows)] = self._interleaving(len(rows))
        return order(texts + strings)

    def _interleaving(self, n: int) -> Callable[[list], tuple]:
        """numbers + strings of ``n`` rows -> the values in the template's order, row by row."""
        text = self.string_fields()
        n_numbers, n_strings = 1 + text.count(False), text.count(True)
        positions = []
        for i in range(n):
            number, string = i * n_numbers, n * n_numbers + i * n_strings
            positions.append(number)
            for is_text in text:
                if is_text:
                    positions.append(string)
                    string += 1
                else:
                    number += 1
                    positions.append(number)
        return values_at(positions)

    def _string_text(self, value: str) -> bytes:
        """A string field's JSON text (bytes), remembered for a channel's first few hundred strings."""
        text = self._strings.get(value)
        if text is None:
            text = _json_string(value).encode()
            if len(self._strings) < _STRINGS_KEPT:
                self._strings[value] = text
        return text


def number_texts(values: list) -> list[bytes] | None:
    """Each value's JSON text as the general encoder writes it: a float as ``float.__repr__``,
    NaN and inf as ``null``, an int or a bool as ``json.dumps``; None if a value is anything
    else (a string, a numpy scalar, a container), which the general encoder must write.

    One ``orjson.dumps`` of the whole list (its float formatting is some ten times faster
    than ``repr``'s), then each value whose text may be laid out otherwise than by ``repr``
    (:data:`_NOT_AS_REPR_MARKERS`: about 1 in 300 of a pendulum run's values) rewritten by
    ``repr``.
    """
    if not values:
        return []
    try:
        text = orjson.dumps(values)
    except (TypeError, orjson.JSONEncodeError):  # a numpy scalar, an int beyond 64 bits, ...
        return None
    if b'"' in text or b"{" in text or text.count(b"[") != 1:  # a string, a mapping, a list
        return None
    if b"null" in text:  # a NaN, an inf or a None: the general encoder's row of nulls writes
        return None      # an int there as a float ("3.0"), so it writes the whole row
    texts = text[1:-1].split(b",")
    for marker in _NOT_AS_REPR_MARKERS:  # rare (1 in ~300 values): found by bytes.find
        at, token, seen = text.find(marker), 0, 0
        while at >= 0:
            token += text.count(b",", seen, at)  # the token the marker is in
            texts[token] = float.__repr__(float(texts[token])).encode()
            seen, at = at, text.find(marker, at + 1)
    return texts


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
        if len(rows) != len(ts) or set(map(len, rows)) != {len(self.fields)}:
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
