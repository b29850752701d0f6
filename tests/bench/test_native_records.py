"""The native record assembler (afc_hil/sessions/native_records.py): the writer's batches of row
ticks as MCAP records in one C call, the same file as the Python path's, byte for byte."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import run_experiment
from afc_hil.sessions import native_records
from afc_hil.sessions.encoding import ChannelCodec
from afc_hil.sessions.mcap_log import METADATA_RECORD, _batch_ticks, _chunk_bytes
from afc_hil.sessions.writer_process import SessionPlan
from float_edges import binade_edges  # tests/bench

EXPERIMENTS = sorted((Path(__file__).resolve().parents[2] / "experiments").glob("*.toml"))

pytestmark = pytest.mark.skipif(native_records.library() is None,
                                reason=f"no native record assembler: {native_records.unavailable_reason()}")


class _Capture:
    """An observer keeping the run's metadata, fields and row ticks (what the writer is sent)."""

    def start(self, metadata, fields) -> None:
        self.metadata, self.fields, self.ticks = dict(metadata), {k: tuple(v) for k, v in fields.items()}, []

    def record_rows(self, t, rows) -> None:
        self.ticks.append((t, rows))

    def finish(self) -> None:
        pass


def _session_bytes(tmp_path: Path, tag: str, metadata: dict, fields: dict, batches: list, monkeypatch,
                   native: bool) -> tuple[bytes, int]:
    """The file the writer's sink makes of ``batches`` (each as the pipe delivers it), and how
    many batches the native assembler wrote."""
    monkeypatch.setenv(native_records.SWITCH, "1" if native else "0")
    made = []
    records = native_records.BatchRecords.records

    def counted(self, *args):
        out = records(self, *args)
        made.append(out is not None)
        return out

    monkeypatch.setattr(native_records.BatchRecords, "records", counted)
    codecs = {name: ChannelCodec.of(f) for name, f in fields.items()}
    plan = SessionPlan(tmp_path / f"{tag}.mcap", tmp_path / f"{tag}.part", _chunk_bytes(codecs, metadata, 1.0) // 7,
                       "zstd", "afc-hil test", METADATA_RECORD, metadata, fields)
    sink = plan.open_sink()
    for batch in batches:
        sink.write(pickle.loads(pickle.dumps(batch, protocol=pickle.HIGHEST_PROTOCOL)))
    sink.finish()
    return plan.temporary.read_bytes(), sum(made)


@pytest.mark.parametrize("path", EXPERIMENTS, ids=lambda p: p.stem)
def test_every_experiment_s_session_is_the_python_path_s_file(tmp_path, monkeypatch, path):
    """Each experiment's ticks (its first 3 s, implementation) written both ways: the same bytes,
    and the native path wrote every batch, the first one's ticks after its first (which
    registers the channels) included."""
    exp = load_experiment(path)
    capture = _Capture()
    run_experiment(exp, "implementation", "nominal", duration=min(3.0, exp.duration), observers=(capture,))
    size = _batch_ticks(capture.metadata, 1.0)
    batches = [capture.ticks[i:i + size] for i in range(0, len(capture.ticks), size)]
    python, none = _session_bytes(tmp_path, "py", capture.metadata, capture.fields, batches, monkeypatch, False)
    native, made = _session_bytes(tmp_path, "c", capture.metadata, capture.fields, batches, monkeypatch, True)
    assert none == 0 and len(batches) > 3
    assert native == python
    assert made == len(batches)


_VALUES = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False), st.floats(), st.integers(-2**70, 2**70), st.booleans(),
    st.sampled_from(["run", "swing_up", 'say "hi"', "tab\there", "\u00e9t\u00e9", "", "a/b\x7f"]),
    st.floats(allow_nan=False, allow_infinity=False).map(np.float64),
)
_TICKS = st.lists(st.tuples(st.floats(0, 1e5, allow_nan=False),
                            st.tuples(st.tuples(_VALUES, _VALUES), st.tuples(st.text(max_size=3), _VALUES), st.tuples())),
                  min_size=1, max_size=12)


@settings(max_examples=150, deadline=None)
@given(st.lists(_TICKS, min_size=2, max_size=5), st.lists(st.floats(allow_nan=False, allow_infinity=False),
                                                          min_size=2, max_size=2))
def test_any_batches_make_the_python_path_s_file(tmp_path_factory, batches, first):
    """Floats of every size (the layouts where orjson and repr differ), ints, bools, NaN,
    inf, numpy scalars, strings with escapes and non-ASCII, a field whose kind changes, a
    channel without fields: whatever the native path takes it writes as the Python path does,
    and what it refuses the Python path writes."""
    fields = {"/a": ("x", "y"), "/b": ("mode", "e"), "/c": ()}
    batches = [[(0.0, ((first[0], first[1]), ("run", 0.5), ()))], *batches]
    with pytest.MonkeyPatch.context() as monkeypatch:
        tmp = tmp_path_factory.mktemp("any")
        python, _ = _session_bytes(tmp, "py", {"period_s": "0.01"}, fields, batches, monkeypatch, False)
        native, _ = _session_bytes(tmp, "c", {"period_s": "0.01"}, fields, batches, monkeypatch, True)
    assert native == python


def test_numbers_of_every_binade_are_written_as_repr_writes_them(tmp_path, monkeypatch):
    """Every number's text in repr's layout (the exponent's sign and two digits, 1e-05 for
    orjson's 0.00001, 1e+16, -0.0): the messages read back as float.__repr__ of each value."""
    values = binade_edges()
    ticks = [(0.01 * i, ((v, -v),)) for i, v in enumerate(values)]
    batches = [ticks[:1]] + [ticks[i:i + 32] for i in range(1, len(ticks), 32)]
    native, made = _session_bytes(tmp_path, "c", {"period_s": "0.01"}, {"/a": ("x", "y")}, batches, monkeypatch, True)
    assert made == len(batches) - 1
    python, _ = _session_bytes(tmp_path, "py", {"period_s": "0.01"}, {"/a": ("x", "y")}, batches, monkeypatch, False)
    assert native == python
    from afc_hil.sessions.mcap_log import read_session

    (tmp_path / "c.part").rename(tmp_path / "c.mcap")
    x = read_session(tmp_path / "c.mcap").channel("/a")["x"]
    assert x.tolist() == values  # nothing lost on the way either


def test_the_switch_takes_the_python_path_and_says_so(monkeypatch):
    monkeypatch.setenv(native_records.SWITCH, "0")
    assert native_records.library() is None
    assert native_records.unavailable_reason() == f"{native_records.SWITCH}=0"


def test_the_writer_server_loads_it_without_numpy_or_fmpy():
    """The writer server forks its writers, so it must stay single-threaded: loading the
    assembler imports neither numpy nor fmpy (whose imports may start threads)."""
    import subprocess
    import sys

    code = ("import sys; from afc_hil.sessions import native_records, writer_server; "
            "print(native_records.library() is not None, 'numpy' in sys.modules, 'fmpy' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.split() == ["True", "False", "False"]
