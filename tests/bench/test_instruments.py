"""Instruments quantize, saturate, delay and add seeded noise as specified (docs/instruments.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from plant_emulators.instruments import InstrumentError, build_instrument, instrument_rng


def _make(kind: str, seed: int = 0, **options):
    inst = build_instrument({"kind": kind, **options})
    inst.reset(instrument_rng(seed, f"test/{kind}"))
    return inst


def test_encoder_4096_counts_steps_of_two_pi_over_4096_from_its_start():
    enc = _make("encoder", counts_per_rev=4096)
    step = 2 * math.pi / 4096
    theta = math.pi + np.linspace(0.0, 0.37, 5001)  # a slow sweep from the hanging position
    readings = np.array([enc(float(x), 0.0) for x in theta])
    counts = (readings - math.pi) / step
    assert readings[0] == math.pi
    assert np.allclose(counts, np.round(counts), atol=1e-9)
    assert set(np.round(np.diff(counts)).astype(int)) == {0, 1}
    assert np.max(np.abs(readings - theta)) <= step / 2 + 1e-12


def test_encoder_reports_its_assumed_start_value_and_counts_relative_to_it():
    enc = _make("encoder", counts_per_rev=1000, start_reading=0.0)
    assert enc(2.0, 0.0) == 0.0
    assert enc(2.0 + 3.2 * 2 * math.pi / 1000, 0.01) == pytest.approx(3 * 2 * math.pi / 1000)


def _random_phase_encoder(seed: int, path: str = "sensor/pend_angle/encoder#0"):
    enc = build_instrument({"kind": "encoder", "counts_per_rev": 4096, "initial_phase": "random"})
    enc.reset(instrument_rng(seed, path))
    return enc


def test_random_power_on_phase_is_the_first_uniform_draw_of_the_instruments_own_stream():
    phases = [_random_phase_encoder(seed).phase for seed in range(200)]
    for seed in (0, 7, 199):  # the draw is U[0, 1) from SeedSequence(seed, crc32(path)), independently rebuilt
        ref = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(__import__("zlib").crc32(b"sensor/pend_angle/encoder#0"),)))
        assert phases[seed] == ref.random()
    assert phases == [_random_phase_encoder(seed).phase for seed in range(200)]  # reproducible per seed
    assert len(set(phases)) == 200  # differs between seeds
    assert _random_phase_encoder(3, "sensor/base_angle/encoder#0").phase != phases[3]  # and between instruments
    assert all(0.0 <= p < 1.0 for p in phases)
    assert __import__("scipy").stats.kstest(phases, "uniform").pvalue > 1e-3  # uniform over one count


def test_random_phase_is_drawn_once_per_run_and_again_at_the_next_reset():
    enc = _random_phase_encoder(11)
    first = enc.phase
    step = 2 * math.pi / 4096
    for k in range(500):
        enc(math.pi + 0.001 * k, 0.01 * k)
    assert enc.phase == first
    enc.reset(instrument_rng(11, "sensor/pend_angle/encoder#0"))
    assert enc.phase == first
    assert enc(math.pi, 0.0) == math.pi  # the lab still reads its assumed start value at power-on
    assert enc(math.pi + (1.0 - first) * step + 1e-9, 0.01) == pytest.approx(math.pi + step)  # first edge at (1 - φ)Δ


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_random_phase_reading_error_stays_within_one_count_of_the_true_angle_change(seed):
    enc = _random_phase_encoder(seed)
    step = 2 * math.pi / 4096
    theta = math.pi + 0.8 * np.sin(np.linspace(0.0, 20.0, 4001)) + np.linspace(0.0, 0.05, 4001)
    readings = np.array([enc(float(x), 0.0) for x in theta])
    err = (readings - math.pi) - (theta - theta[0])
    counts = (readings - math.pi) / step
    assert np.allclose(counts, np.round(counts), atol=1e-9)
    phase = enc.phase
    assert np.all(err > (phase - 1.0) * step - 1e-12) and np.all(err <= phase * step + 1e-12)  # ((φ-1)Δ, φΔ]
    assert np.max(np.abs(err)) < step


def test_fixed_phase_reads_as_before_whatever_the_seed():
    theta = 0.3 + np.linspace(-0.02, 0.02, 801)
    step, y0 = 2 * math.pi / 4096, float(theta[0])
    want = [y0 + step * math.floor((x - y0) / step + 0.5) for x in theta]  # y0 + Δ floor(Δθ/Δ + 0.5)
    for seed in (0, 1, 2):
        for options in ({}, {"initial_phase": 0.5}):
            enc = _make("encoder", seed, counts_per_rev=4096, **options)
            assert enc.phase == 0.5
            assert [enc(float(x), 0.0) for x in theta] == want
    enc = _make("encoder", 5, counts_per_rev=4096, initial_phase=0.0)
    assert [enc(float(x), 0.0) for x in theta] == [y0 + step * math.floor((x - y0) / step) for x in theta]


def test_photodiode_index_is_the_nearest_diode_clipped_to_the_array():
    pd = _make("photodiode_array")
    s = 0.01905
    assert [pd(x, 0.0) for x in (0.0, 4.49 * s, 4.51 * s, 12 * s, -0.1, 40 * s)] == [0, 4, 5, 12, 0, 31]


def test_photodiode_spikes_are_seeded_and_arrive_at_the_configured_rate():
    def run(seed):
        pd = _make("photodiode_array", seed, spike_rate_hz=5.0, spike_size=3)
        return np.array([pd(10 * 0.01905, k * 0.01) for k in range(40000)])

    a, b, c = run(1), run(1), run(2)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    spikes = a != 10
    assert set(np.abs(a[spikes] - 10).astype(int)) <= {1, 2, 3}
    n = int(np.count_nonzero(np.diff(spikes.astype(int)) == 1))
    assert abs(n - 5.0 * 400) < 4 * math.sqrt(2000)  # Poisson count, 4 sigma


def test_adc_levels_range_and_noise():
    adc = _make("adc", bits=12, lo=0.0, hi=10.0)
    q = 10.0 / 4095
    v = adc(3.3333, 0.0)
    assert v / q == pytest.approx(round(v / q)) and abs(v - 3.3333) <= q / 2
    assert adc(11.0, 0.0) == 10.0 and adc(-1.0, 0.0) == 0.0
    noisy = _make("adc", 5, bits=16, lo=0.0, hi=10.0, noise_sigma=0.01)
    x = np.array([noisy(5.0, 0.0) for _ in range(4000)])
    assert x.std() == pytest.approx(0.01, rel=0.06) and x.mean() == pytest.approx(5.0, abs=0.001)


def test_saturation_dead_zone_and_dac():
    sat = _make("saturation", lo=-8.5, hi=10.0)
    assert [sat(u, 0.0) for u in (-20.0, 0.3, 20.0)] == [-8.5, 0.3, 10.0]
    dz = _make("dead_zone", lo=-1.0, hi=2.0)
    assert [dz(u, 0.0) for u in (-1.5, -0.5, 1.9, 2.5)] == [-1.5, 0.0, 0.0, 2.5]
    dzs = _make("dead_zone", lo=-1.0, hi=2.0, shift=True)
    assert [dzs(u, 0.0) for u in (-1.5, 2.5)] == [-0.5, 0.5]
    dac = _make("dac", bits=8, lo=-5.0, hi=5.0)
    assert dac(9.0, 0.0) == 5.0 and abs(dac(1.234, 0.0) - 1.234) <= 10 / 255 / 2


def test_two_sample_delay_shifts_by_exactly_two_ticks():
    d = _make("delay", samples=2)
    u = [0.5, -1.0, 2.0, 3.0, 4.0]
    assert [d(x, k * 0.25) for k, x in enumerate(u)] == [0.0, 0.0, 0.5, -1.0, 2.0]


def test_sample_hold_updates_on_its_own_period_only():
    sh = _make("sample_hold", period_s=0.05)
    out = [sh(float(k), k * 0.01) for k in range(12)]
    assert out == [0.0] * 5 + [5.0] * 5 + [10.0] * 2


def test_gaussian_noise_is_seeded_per_instrument_path():
    a = build_instrument({"kind": "gaussian_noise", "sigma": 1.0})
    b = build_instrument({"kind": "gaussian_noise", "sigma": 1.0})
    a.reset(instrument_rng(3, "sensor/y/gaussian_noise#0"))
    b.reset(instrument_rng(3, "sensor/y/gaussian_noise#0"))
    xa = [a(0.0, 0.0) for _ in range(1000)]
    assert xa == [b(0.0, 0.0) for _ in range(1000)]
    b.reset(instrument_rng(3, "sensor/z/gaussian_noise#0"))
    assert xa != [b(0.0, 0.0) for _ in range(1000)]
    ref = np.random.default_rng(np.random.SeedSequence(3, spawn_key=(__import__("zlib").crc32(b"sensor/y/gaussian_noise#0"),)))
    assert xa[:512] == pytest.approx(ref.standard_normal(512).tolist(), abs=0)


def test_float_bobbing_amplitude_grows_with_the_surface_speed():
    fb = _make("float_bobbing")
    rate = 0.05  # gal/s
    t = np.arange(0, 20, 0.25)
    err = np.array([fb(3.0 + rate * tk, float(tk)) for tk in t]) - (3.0 + rate * t)
    amp = 0.02 + 0.6 * rate
    basis = np.column_stack([np.sin(2 * math.pi * 0.8 * t[1:]), np.cos(2 * math.pi * 0.8 * t[1:])])
    coef, *_ = np.linalg.lstsq(basis, err[1:], rcond=None)
    assert math.hypot(*coef) == pytest.approx(amp, rel=1e-9)  # A0 + c|dV/dt| at 0.8 Hz (B.5)
    assert np.allclose(basis @ coef, err[1:], atol=1e-12)  # a pure 0.8 Hz sine, nothing else


@pytest.mark.parametrize("config, message", [
    ({"kind": "encoder", "counts_per_rev": 0}, "counts_per_rev must be > 0"),
    ({"kind": "encoder", "count_per_rev": 10}, "did you mean 'counts_per_rev'"),
    ({"kind": "encoder", "initial_phase": "randm"}, "initial_phase must be a number in \\[0, 1\\) or 'random', got 'randm'"),
    ({"kind": "encoder", "initial_phase": 1.0}, "initial_phase must be in \\[0, 1\\), got 1.0"),
    ({"kind": "encoder", "initial_phase": float("nan")}, "initial_phase' is NaN"),
    ({"kind": "adc", "noise_sigma": float("nan")}, "is NaN"),
    ({"kind": "adc", "bits": 2.5}, "must be int"),
    ({"kind": "saturation", "lo": 5.0, "hi": -5.0}, "lo must be < hi"),
    ({"kind": "encodr"}, "unknown instrument 'encodr'"),
    ({"kind": "delay", "samples": -1}, "samples must be >= 0"),
])
def test_bad_configuration_names_what_is_wrong(config, message):
    with pytest.raises(InstrumentError, match=message):
        build_instrument(config)


@settings(max_examples=300, deadline=None)
@given(st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from([0.0, -0.0, -5.0, 5.0]),
       st.sampled_from([(-5.0, 5.0), (0.0, 1.0), (-0.0, 3.0), (-math.inf, 0.0), (-1.0, math.inf)]))
def test_saturation_is_min_of_max_bit_for_bit(u, bounds):
    lo, hi = bounds
    got, want = _make("saturation", lo=lo, hi=hi)(u, 0.0), min(max(u, lo), hi)
    assert (math.isnan(got) and math.isnan(want)) or (got == want and math.copysign(1, got) == math.copysign(1, want))
