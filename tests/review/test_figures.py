"""The session figure: the whole run, angles broken at their wraps, both inputs and the limits
visible, the session's own panel in the title, the measured trace beside the true one."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest

from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import run_experiment
from afc_hil.review.figures import break_at_wraps, draw_session, limits_label, panel_figure, session_figure

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
PENDULUM = EXPERIMENTS / "p97_rip_iafc_known.toml"


def test_break_at_wraps_puts_a_nan_between_the_samples_of_each_jump():
    t = np.arange(6) * 0.1
    y = np.array([3.0, 3.1, -3.1, -3.0, 3.1, 3.0])  # wraps from +π to −π and back
    tb, yb = break_at_wraps(t, y)
    assert len(yb) == len(y) + 2
    nan_at = np.flatnonzero(np.isnan(yb))
    assert list(nan_at) == [2, 5]
    assert tb[2] == pytest.approx(0.15) and tb[5] == pytest.approx(0.35)
    np.testing.assert_array_equal(yb[~np.isnan(yb)], y)
    finite = yb[~np.isnan(yb)]
    segments = np.split(yb, nan_at)
    assert all(np.all(np.abs(np.diff(seg[~np.isnan(seg)])) <= math.pi) for seg in segments)
    assert len(finite) == len(y)


def test_break_at_wraps_leaves_a_continuous_trace_alone():
    t = np.linspace(0.0, 1.0, 50)
    y = np.sin(2 * math.pi * t) * 3.0  # steps of at most 0.4 rad
    tb, yb = break_at_wraps(t, y)
    np.testing.assert_array_equal(tb, t)
    np.testing.assert_array_equal(yb, y)


@pytest.fixture(scope="module")
def swing_up():
    """1.2 s of the pendulum's implementation run with the bolts: the swing-up wraps once at ~0.8 s."""
    return run_experiment(load_experiment(PENDULUM), conditions="implementation", disturbance="bolts", duration=1.2)


def _line(ax, label_start: str):
    lines = [ln for ln in ax.get_lines() if str(ln.get_label()).startswith(label_start)]
    assert lines, f"no line labelled {label_start!r} in {[ln.get_label() for ln in ax.get_lines()]}"
    return lines[0]


def test_figure_draws_the_whole_run_with_both_inputs_and_the_limits(swing_up):
    fig = draw_session(swing_up)
    try:
        out_ax, input_ax = fig.axes[0], fig.axes[-1]
        control = swing_up.channel("/control")
        applied, commanded = _line(input_ax, "u applied"), _line(input_ax, "u commanded")
        np.testing.assert_array_equal(applied.get_ydata(), control["u_applied"])
        np.testing.assert_array_equal(commanded.get_ydata(), control["u"])
        assert applied.get_linewidth() > commanded.get_linewidth()  # the thin one on the thick one
        legend = [t.get_text() for t in input_ax.get_legend().get_texts()]
        assert "limits ±5 V" in legend
        lo, hi = out_ax.get_xlim()
        assert lo <= 0.0 and hi >= float(control["t"][-1]) and hi == pytest.approx(1.2)
    finally:
        plt.close(fig)


def test_the_wrapped_angle_is_broken_at_the_wrap_and_the_encoder_drawn_beside_it(swing_up):
    fig = draw_session(swing_up)
    try:
        true = _line(fig.axes[0], "pend_angle (true)").get_ydata()
        measured = _line(fig.axes[0], "pend_angle (measured").get_ydata()
        for y in (true, measured):
            assert np.isnan(y).any()
            finite = np.asarray(y)[~np.isnan(y)]
            assert np.all(np.abs(finite) <= math.pi)
            segments = np.split(np.asarray(y), np.flatnonzero(np.isnan(y)))
            assert all(np.all(np.abs(np.diff(seg[~np.isnan(seg)])) <= math.pi) for seg in segments)
        assert _line(fig.axes[0], "pend_angle (measured").get_drawstyle() == "steps-post"
    finally:
        plt.close(fig)


@pytest.mark.parametrize("conditions, disturbance, figure", [
    ("ideal", "nominal", "[P97] Fig. 6(a)"), ("implementation", "nominal", "[P97] Fig. 6(b)"),
    ("implementation", "bolts", "[P97] Fig. 6(c)"), ("implementation", "water", "[P97] Fig. 6(d)")])
def test_the_title_names_the_runs_own_panel(conditions, disturbance, figure):
    exp = load_experiment(PENDULUM)
    assert (conditions, disturbance) in {(p.conditions, p.disturbance) for p in exp.panels}
    data = run_experiment(exp, conditions=conditions, disturbance=disturbance, duration=0.05)
    assert panel_figure(data.metadata) == figure
    fig = draw_session(data)
    try:
        title = fig._suptitle.get_text()
        assert f"(cf. {figure})" in title and "(a)-(d)" not in title
    finally:
        plt.close(fig)


def test_a_panel_without_a_disturbance_is_the_nominal_runs_and_no_panel_falls_back():
    toml = '[[panels]]\nfigure = "Fig. 15(b)"\nconditions = "implementation"\n'
    md = {"paper_figure": "[P97] Fig. 15(a)-(b)", "experiment_toml": toml, "conditions": "implementation"}
    assert panel_figure({**md, "disturbance": "nominal"}) == "[P97] Fig. 15(b)"
    assert panel_figure({**md, "disturbance": "gust"}) == "[P97] Fig. 15(a)-(b)"
    assert panel_figure({"paper_figure": "none"}) == ""


def test_limits_label_says_plus_minus_only_when_symmetric():
    assert limits_label(-5.0, 5.0, "V") == "limits ±5 V"
    assert limits_label(-8.5, 10.0, "V") == "limits -8.5 … 10 V"


@pytest.mark.parametrize("suffix, magic", [(".svg", b"<?xml"), (".pdf", b"%PDF"), (".png", b"\x89PNG")])
def test_the_suffix_picks_the_format(tmp_path, suffix, magic):
    data = run_experiment(load_experiment(EXPERIMENTS / "p97_tank_iafc.toml"), conditions="implementation",
                          disturbance="pump", duration=2.0)
    path = session_figure(data, tmp_path / f"fig{suffix}")
    assert path.read_bytes().startswith(magic)
