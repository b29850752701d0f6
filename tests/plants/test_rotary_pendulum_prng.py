"""The bench's PRNG (plant_emulators/prng.py) against published reference outputs, and its C
twin fmus/framework/prng.h against it, bit for bit (compiled here with the FMUs' flags)."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from plant_emulators.variables import FMU_SOURCE_DIR
from plant_emulators.prng import Xoshiro256, splitmix64

#: xoshiro256** 1.0 from the state {1, 2, 3, 4}: the reference outputs published with
#: Vigna's xoshiro256starstar.c (also the test vectors of Rust's rand_xoshiro).
XOSHIRO_REFERENCE = [11520, 0, 1509978240, 1215971899390074240, 1216172134540287360,
                     607988272756665600, 16172922978634559625, 8476171486693032832,
                     10595114339597558777, 2904607092377533576]
#: splitmix64 from state 0 (Vigna's splitmix64.c; Java's SplittableRandom with seed 0).
SPLITMIX_FROM_ZERO = [0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F]


def test_xoshiro256starstar_reference_outputs():
    g = Xoshiro256()
    g.set_state([1, 2, 3, 4])
    assert [g.next() for _ in XOSHIRO_REFERENCE] == XOSHIRO_REFERENCE


def test_splitmix64_reference_outputs():
    state, out = 0, []
    for _ in SPLITMIX_FROM_ZERO:
        state, value = splitmix64(state)
        out.append(value)
    assert out == SPLITMIX_FROM_ZERO


def test_seeding_is_splitmix64_of_the_sign_extended_seed():
    g = Xoshiro256(-1)
    state, words = 0xFFFFFFFFFFFFFFFF, []
    for _ in range(4):
        state, value = splitmix64(state)
        words.append(value)
    assert g.s == words


def test_uniform_and_normal_draws_have_their_distributions():
    g = Xoshiro256(11)
    u = np.array([g.uniform() for _ in range(20000)])
    z = np.array([g.normal() for _ in range(20000)])
    assert u.min() >= 0.0 and u.max() < 1.0
    assert abs(u.mean() - 0.5) < 4 * np.sqrt(1 / 12 / u.size)
    assert abs(z.mean()) < 4 / np.sqrt(z.size) and abs(z.var() - 1.0) < 4 * np.sqrt(2 / z.size)


def test_all_zero_state_is_refused():
    with pytest.raises(ValueError, match="not all zero"):
        Xoshiro256().set_state([0, 0, 0, 0])


_HARNESS = r"""
#include <stdio.h>
#include <stdlib.h>
#include "prng.h"
int main(int argc, char **argv) {
    Prng g;
    prng_seed(&g, (int32_t)atol(argv[1]));
    for (int i = 0; i < 300; i++) printf("%llu\n", (unsigned long long)prng_next(&g));
    for (int i = 0; i < 300; i++) printf("%a\n", prng_uniform(&g));
    for (int i = 0; i < 301; i++) printf("%a\n", prng_normal(&g));
    return 0;
}
"""


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
@pytest.mark.parametrize("seed", [1, 0, -123456, 2147483647])
def test_c_twin_draws_the_same_bits(tmp_path, seed):
    src = tmp_path / "harness.c"
    src.write_text(_HARNESS)
    exe = tmp_path / "harness"
    subprocess.run(["cc", "-O2", "-ffp-contract=off", "-std=c99", f"-I{FMU_SOURCE_DIR / 'framework'}", str(src), "-o", str(exe), "-lm"],
                   check=True, capture_output=True)
    lines = subprocess.run([str(exe), str(seed)], check=True, capture_output=True, text=True).stdout.split()
    g = Xoshiro256(seed)
    expected = [str(g.next()) for _ in range(300)]
    expected += [g.uniform().hex() for _ in range(300)]
    expected += [g.normal().hex() for _ in range(301)]
    c_values = lines[:300] + [float.fromhex(v).hex() for v in lines[300:]]
    assert c_values == expected


def _textbook_next(s: list[int]) -> int:
    """xoshiro256** 1.0 line by line as in Vigna's xoshiro256starstar.c (state updated in place)."""
    mask = 2**64 - 1

    def rotl(x: int, k: int) -> int:
        return ((x << k) | (x >> (64 - k))) & mask

    result = (rotl((s[1] * 5) & mask, 7) * 9) & mask
    t = (s[1] << 17) & mask
    s[2] ^= s[0]
    s[3] ^= s[1]
    s[1] ^= s[2]
    s[0] ^= s[3]
    s[2] ^= t
    s[3] = rotl(s[3], 45)
    return result


@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(0, 2**64 - 1), min_size=4, max_size=4).filter(any))
def test_written_out_draws_equal_the_textbook_algorithm_from_any_state(words):
    g = Xoshiro256()
    g.set_state(words)
    state = list(words)
    outputs = [_textbook_next(state) for _ in range(40)]
    assert [g.next() for _ in range(20)] == outputs[:20]
    assert [g.uniform() for _ in range(20)] == [(o >> 11) * 2.0**-53 for o in outputs[20:]]
    assert g.s == state
