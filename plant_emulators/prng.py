"""The bench's pseudo-random numbers: xoshiro256** seeded through splitmix64, with
Box–Muller normals, bit-identical to its C twin ``fmus/framework/prng.h``.

Both sides follow the same recipe, so a plant FMU and its Python emulator draw the same
numbers for the same Integer parameter ``seed``:

* seeding: the 32-bit ``seed`` is sign-extended to 64 bits and fed to splitmix64
  (Steele, Lea & Flood 2014; Vigna's ``splitmix64.c``); its first four outputs are the
  xoshiro256** state s[0..3];
* ``next()``: xoshiro256** 1.0 (Blackman & Vigna 2018, ``xoshiro256starstar.c``);
* ``uniform()``: (next() >> 11) * 2**-53, a double in [0, 1);
* ``normal()``: Box–Muller in pairs, z0 = sqrt(-2 ln u1) cos(2 pi u2) first, then
  z1 = sqrt(-2 ln u1) sin(2 pi u2), with u1 = 1 - uniform() in (0, 1] and u2 = uniform().

Python's ``math.log/sqrt/cos/sin`` call the same libm as the C code, so the normals agree
to the last bit too.
"""

from __future__ import annotations

from math import cos as _cos
from math import log as _log
from math import sin as _sin
from math import sqrt as _sqrt

_MASK64 = 0xFFFFFFFFFFFFFFFF
_TWO_POW_MINUS_53 = 2.0**-53  # 0x1.0p-53
_TWO_PI = 6.283185307179586  # 2 pi rounded to double, as TWO_PI in prng.h


def splitmix64(state: int) -> tuple[int, int]:
    """One splitmix64 step: ``(new_state, output)``.

    z = state + 0x9e3779b97f4a7c15; z = (z ^ z >> 30) * 0xbf58476d1ce4e5b9;
    z = (z ^ z >> 27) * 0x94d049bb133111eb; output = z ^ z >> 31 (all mod 2**64).
    """
    state = (state + 0x9E3779B97F4A7C15) & _MASK64
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
    return state, z ^ (z >> 31)


class Xoshiro256:
    """xoshiro256** with uniform and Box–Muller normal draws (see the module docstring).

    Parameters
    ----------
    seed : int
        The plant's Integer parameter ``seed`` (any int32; sign-extended to 64 bits).

    Attributes
    ----------
    s : list[int]
        The four 64-bit state words (settable, e.g. to check published reference outputs).

    Notes
    -----
    The hot methods are written out for speed, with the same arithmetic mod 2**64 as
    ``prng.h``: the state lives in four slots, ``next``, ``uniform`` and ``normal`` each
    carry the update inline (no call per draw), and a mask is taken only where bits above
    64 could reach the low 64 (before a right shift, and on the stored words). The low 64
    bits of a product depend only on the low 64 bits of its factors, so ``rotl(x, 7) * 9``
    needs one mask, after the product.
    """

    __slots__ = ("_s0", "_s1", "_s2", "_s3", "_spare", "_has_spare")

    def __init__(self, seed: int = 0) -> None:
        self.seed(seed)

    def seed(self, seed: int) -> None:
        """Fill the state with the first four splitmix64 outputs from ``seed`` (mod 2**64)."""
        state = int(seed) & _MASK64
        words = []
        for _ in range(4):
            state, out = splitmix64(state)
            words.append(out)
        self.set_state(words)

    def set_state(self, words) -> None:
        """Set s[0..3] directly (and forget a cached normal)."""
        words = [int(w) & _MASK64 for w in words]
        if len(words) != 4 or not any(words):
            raise ValueError(f"xoshiro256** needs four 64-bit words, not all zero; got {words!r}")
        self._s0, self._s1, self._s2, self._s3 = words
        self._has_spare = False
        self._spare = 0.0

    @property
    def s(self) -> list[int]:
        return [self._s0, self._s1, self._s2, self._s3]

    @s.setter
    def s(self, words) -> None:
        self.set_state(words)

    def next(self) -> int:
        """The next 64-bit output: rotl(s1 * 5, 7) * 9, then the xoshiro256 state update

        t = s1 << 17; s2 ^= s0; s3 ^= s1; s1 ^= s2; s0 ^= s3; s2 ^= t; s3 = rotl(s3, 45).
        """
        s0, s1, s2, s3 = self._s0, self._s1, self._s2, self._s3
        x = (s1 * 5) & _MASK64
        s2 ^= s0
        s3 ^= s1
        self._s0 = s0 ^ s3
        self._s1 = s1 ^ s2
        self._s2 = (s2 ^ (s1 << 17)) & _MASK64
        self._s3 = ((s3 << 45) & _MASK64) | (s3 >> 19)
        return (((x << 7) | (x >> 57)) * 9) & _MASK64

    def uniform(self) -> float:
        """A double in [0, 1): (next() >> 11) * 2**-53 (``next`` written out)."""
        s0, s1, s2, s3 = self._s0, self._s1, self._s2, self._s3
        x = (s1 * 5) & _MASK64
        s2 ^= s0
        s3 ^= s1
        self._s0 = s0 ^ s3
        self._s1 = s1 ^ s2
        self._s2 = (s2 ^ (s1 << 17)) & _MASK64
        self._s3 = ((s3 << 45) & _MASK64) | (s3 >> 19)
        return ((((x << 7) | (x >> 57)) * 9 & _MASK64) >> 11) * _TWO_POW_MINUS_53

    def normal(self) -> float:
        """A standard normal draw, Box–Muller in pairs (cosine first, then the cached sine):
        z0 = sqrt(-2 ln u1) cos(2 pi u2), z1 = sqrt(-2 ln u1) sin(2 pi u2),
        u1 = 1 - uniform(), u2 = uniform()."""
        if self._has_spare:
            self._has_spare = False
            return self._spare
        u1 = 1.0 - self.uniform()
        u2 = self.uniform()
        radius = _sqrt(-2.0 * _log(u1))
        angle = _TWO_PI * u2
        self._spare = radius * _sin(angle)
        self._has_spare = True
        return radius * _cos(angle)
