"""The figures' numbers: the success fraction of a cell counts the seeds whose rule holds (a
failed point's null verdict does not); the figures a sweep's axes allow are written."""

from __future__ import annotations

import itertools

from matplotlib.image import imread

from afc_hil.sweeps.figures import cells, draw_figures, map_axes, success_fraction
from afc_hil.sweeps.spec import load_sweep

from tests.sweeps.helpers import write_sweep

AXES = ('[[axes]]\npath = "disturbances.bolts.params.bolt_wobble_rms"\nname = "rms"\nvalues = [0.004, 0.02]\n'
        '[[axes]]\npath = "conditions.implementation.sensors.pend_angle.0.counts_per_rev"\nname = "counts"\nvalues = [1024, 4096]\n')


def _rows(verdicts):
    """Rows of two controllers over the 2 × 2 grid, three seeds each, the verdicts in turn."""
    rows, it = [], iter(verdicts)
    for controller, rms, counts, seed in itertools.product(("a", "b"), (0.004, 0.02), (1024, 4096), range(3)):
        v = next(it)
        rows.append({"controller": controller, "rms": rms, "counts": counts, "seed": seed, "rule_ok": v,
                     "iae": float(seed + counts / 1024), "error": "" if v is not None else "RunError: x"})
    return rows


def test_success_fraction_counts_the_seeds_that_hold():
    verdicts = [True, False, None] * 8
    by = cells(_rows(verdicts), ("rms", "counts"))
    assert set(by) == {"a", "b"} and len(by["a"]) == 4
    for cell_rows in (r for c in by.values() for r in c.values()):
        assert success_fraction(cell_rows, "ok") == sum(r["rule_ok"] is True for r in cell_rows) / 3


def test_two_axes_give_a_success_map_and_heatmaps_one_axis_lines(tmp_path):
    sweep = load_sweep(write_sweep(tmp_path, 'disturbance = "bolts"\n' + AXES + '[rules]\nok = "all_finite == 1"\n'
                                   '[figures]\nmetrics = ["iae"]\n'))
    assert map_axes(sweep) == ("rms", "counts")
    written = draw_figures(sweep, _rows([True, False, None, True] * 6), tmp_path / "two")
    assert [p.name for p in written] == ["success_map.png", "heatmap_iae.png"]
    assert all(imread(p).shape[0] > 100 for p in written)
    one = load_sweep(write_sweep(tmp_path, 'disturbance = "bolts"\n' + AXES + '[rules]\nok = "all_finite == 1"\n'
                                 '[figures]\nmetrics = ["iae"]\naxes = ["rms"]\n', name="one"))
    written = draw_figures(one, _rows([True] * 24), tmp_path / "one")
    assert [p.name for p in written] == ["success_map.png", "line_iae.png"]
