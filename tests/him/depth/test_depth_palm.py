"""The palm circle's distance transform is exact and repeatable, and both backends fit the same circle."""

from __future__ import annotations

import numpy as np
import pytest
from mask_fixtures import blobs

from him.depth import palm
from him.depth._segment_fast import kernels


def _brute_distance(hand: np.ndarray) -> np.ndarray:
    """float32(sqrt(least squared distance)) to a non-hand pixel or the frame's border, trying each."""
    p = np.pad(hand, 1)
    oy, ox = np.nonzero(~p)
    out = np.zeros(hand.shape, np.float32)
    for y, x in zip(*np.nonzero(hand), strict=True):
        d2 = int(((oy - (y + 1)) ** 2 + (ox - (x + 1)) ** 2).min())
        out[y, x] = np.sqrt(np.float32(d2))
    return out


def test_hand_distance_is_the_correctly_rounded_distance() -> None:
    rng = np.random.default_rng(3)
    for shape in ((1, 1), (1, 17), (23, 1), (31, 40), (57, 44)):
        hand = blobs(rng, shape, 3) > 0 if min(shape) > 1 else rng.random(shape) < 0.7
        d = palm.hand_distance(hand)
        assert d.dtype == np.float32 and d.shape == shape
        assert np.array_equal(d, _brute_distance(hand)), shape


def test_hand_distance_does_not_depend_on_where_the_mask_lives() -> None:
    rng = np.random.default_rng(4)
    hand = blobs(rng, (97, 83), 3) > 0
    ref = palm.hand_distance(hand)
    for offset in range(1, 9):  # the same mask at other addresses, in a bigger buffer
        buf = np.zeros(hand.size + offset, bool)[offset:].reshape(hand.shape)
        buf[:] = hand
        assert np.array_equal(palm.hand_distance(buf), ref), offset


@pytest.mark.skipif(kernels() is None, reason="needs numba")
def test_palm_circle_is_the_same_on_both_backends(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(5)
    for i in range(60):
        shape = (int(rng.integers(40, 140)), int(rng.integers(40, 140)))
        hand = blobs(rng, shape, int(rng.integers(1, 4))) > 0
        if not hand.any():
            continue
        fast = palm.palm_circle(hand, 4.0, 0.9)
        monkeypatch.setattr(palm._fast, "density_start", lambda *a: None)
        ref = palm.palm_circle(hand, 4.0, 0.9)
        monkeypatch.undo()
        assert fast == ref, i
