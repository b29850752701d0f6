"""The output-hash check fingerprints its runs with numpy's SIMD paths above AVX2 off
(benchmarks/output_hashes.py, docs/performance.md round 8), so a baseline made on an AVX2
machine holds on an AVX-512 one; ``--native-simd`` and a caller's own setting are left alone."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from benchmarks.output_hashes import numpy_umath, run_environment, simd_above_avx2

ROOT = Path(__file__).resolve().parents[2]
CHILD_FEATURES = ("from benchmarks.output_hashes import numpy_umath; "
                  "print(' '.join(k for k, on in numpy_umath().__cpu_features__.items() if on))")


def test_the_paths_switched_off_are_dispatch_targets_above_avx2_that_this_cpu_has():
    umath = numpy_umath()
    for feature in simd_above_avx2():
        assert feature in umath.__cpu_dispatch__ and umath.__cpu_features__[feature]
        assert feature == "X86_V4" or feature.startswith("AVX512")


def test_the_runs_get_them_off_and_a_child_numpy_has_them_off(monkeypatch):
    monkeypatch.delenv("NPY_DISABLE_CPU_FEATURES", raising=False)
    monkeypatch.delenv("NPY_ENABLE_CPU_FEATURES", raising=False)
    features = simd_above_avx2()
    env = run_environment(native_simd=False)
    assert env.get("NPY_DISABLE_CPU_FEATURES", "") == " ".join(features)
    on = subprocess.run([sys.executable, "-c", CHILD_FEATURES], env=env, capture_output=True, text=True,
                        check=True, cwd=ROOT).stdout.split()
    assert [f for f in features if f in on] == []  # on an AVX2 machine there is nothing to switch off


def test_native_simd_and_a_callers_own_setting_are_left_as_they_are(monkeypatch):
    monkeypatch.delenv("NPY_DISABLE_CPU_FEATURES", raising=False)
    monkeypatch.delenv("NPY_ENABLE_CPU_FEATURES", raising=False)
    assert "NPY_DISABLE_CPU_FEATURES" not in run_environment(native_simd=True)
    monkeypatch.setenv("NPY_DISABLE_CPU_FEATURES", "AVX512_ICL")
    assert run_environment(native_simd=False)["NPY_DISABLE_CPU_FEATURES"] == "AVX512_ICL"
