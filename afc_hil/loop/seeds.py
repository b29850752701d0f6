"""The experiment seed's check and the seeds derived from it (the plant's, a cell's replicates).

A derived seed is the first 32-bit word of ``SeedSequence(seed, spawn_key=(crc32(stream),
*index))`` shifted right by one (a non-negative Int32): deterministic, and unrelated to every
other stream of the same seed (the instruments' own streams use the same construction with
their paths, plant_emulators.instruments.instrument_rng).
"""

from __future__ import annotations

import zlib

import numpy as np


def check_seed(seed: object, error: type[Exception] = ValueError, prefix: str = "") -> int:
    """``seed`` if it is an integer >= 0 (not a bool), else ``error`` naming it."""
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise error(f"{prefix}seed must be an integer >= 0, got {seed!r}")
    return seed


def derived_seed(seed: int, stream: bytes, *index: int) -> int:
    """The seed of ``stream`` (``b"plant"``, ``b"replicate"`` with the replicate's index)."""
    ss = np.random.SeedSequence(seed, spawn_key=(zlib.crc32(stream), *index))
    return int(ss.generate_state(1, dtype=np.uint32)[0] >> 1)
