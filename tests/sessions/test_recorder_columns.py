"""Recorder.data's columns (afc_hil/sessions/data.py): a channel of numbers read as one table,
anything else column by column, the same arrays either way."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from afc_hil.sessions.data import Recorder, _columns


def _column_by_column(width: int, rows: list[tuple]) -> list[np.ndarray]:
    """The per-column path alone (what every channel took before the table)."""
    columns = zip(*rows) if rows else ((),) * width
    return [np.asarray(v, dtype=object if v and isinstance(v[0], str) else float) for v in columns]


def _same(a: list[np.ndarray], b: list[np.ndarray]) -> bool:
    return len(a) == len(b) and all(x.dtype == y.dtype and x.shape == y.shape and
                                    (x.tobytes() == y.tobytes() if x.dtype != object else x.tolist() == y.tolist())
                                    for x, y in zip(a, b))


_NUMBER = st.one_of(st.floats(), st.integers(-2**60, 2**60), st.booleans(), st.floats().map(np.float64))


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 5).flatmap(lambda w: st.tuples(st.just(w), st.lists(st.tuples(*[_NUMBER] * w), max_size=30))))
def test_a_channel_of_numbers_gives_the_column_by_column_arrays(width_rows):
    width, rows = width_rows
    table = _columns(width, rows)
    assert _same(table, _column_by_column(width, rows))
    assert all(column.flags.c_contiguous for column in table)


def test_anything_else_takes_the_column_path_and_its_errors():
    mixed = [(1.0, 2.0, "swing_up"), (3.0, 4.0, "balance")]
    assert _same(_columns(3, mixed), _column_by_column(3, mixed))
    assert _columns(3, mixed)[2].dtype == object
    short = [(1.0, 2.0), (3.0,)]  # zip truncates to the shortest row: one column, as before
    assert _same(_columns(2, short), _column_by_column(2, short)) and len(_columns(2, short)) == 1
    with pytest.raises(ValueError, match="could not convert string to float: 'x'"):
        _columns(2, [(1.0, 2.0), ("x", 1.0)])
    assert _same(_columns(2, []), _column_by_column(2, [])) and _columns(0, [(), ()]) == []


def test_the_recorder_s_session_is_its_rows():
    recorder = Recorder()
    recorder.start({"k": "v"}, {"/a": ("x", "y"), "/b": ("mode",)})
    for k in range(50):
        recorder.record_rows(0.01 * k, ((k * 0.5, -k * 1e-7), ("run" if k % 2 else "stop",)))
    data = recorder.data()
    a, b = data.channel("/a"), data.channel("/b")
    assert a["x"].tolist() == [k * 0.5 for k in range(50)] and a["y"].tolist() == [-k * 1e-7 for k in range(50)]
    assert a["t"].tolist() == b["t"].tolist() == [0.01 * k for k in range(50)]
    assert b["mode"].dtype == object and b["mode"][:3].tolist() == ["stop", "run", "stop"]
    a["x"][0] = 99.0  # each column its own memory
    assert a["y"][0] == 0.0
