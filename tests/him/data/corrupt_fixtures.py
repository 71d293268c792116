"""Corrupted copies of a valid recording file's bytes, for the tests of bounded-time reading."""

from __future__ import annotations

import numpy as np

PROBE_S = 3.0
"""The probe's wait in these tests, s (valid files take well under a second)."""


def global_heap(data: bytes) -> int:
    """Offset of the first global heap collection (where variable-length strings live)."""
    return data.index(b"GCOL")


def corrupt(data: bytes, offset: int, n: int = 4096) -> bytes:
    """``data`` with ``n`` bytes zeroed from ``offset``."""
    out = bytearray(data)
    out[offset : offset + n] = bytes(len(out[offset : offset + n]))
    return bytes(out)


def looping(data: bytes) -> bytes:
    """Zeroes inside the global heap collection: HDF5 then loops for ever in its parser."""
    return corrupt(data, global_heap(data) + 64)


def crashing(data: bytes) -> bytes:
    """Bit flips in the root's object header that make HDF5 dereference garbage (SIGSEGV)."""
    out, rng = bytearray(data), np.random.default_rng(1078)
    for j in range(4):
        out[1078 + j] ^= 1 << int(rng.integers(8))
    return bytes(out)
