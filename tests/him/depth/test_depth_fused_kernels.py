"""The fused compiled steps of the Kinect features against the numpy code they replace, and the bounded
cache of the disc tables."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from him.depth import _segment_fast, curvature, disc_sums, segment
from him.depth.features import _distance

pytestmark = pytest.mark.skipif(importlib.util.find_spec("numba") is None, reason="numba is not installed")


def test_fraction_histogram_matches_numpy(kernels, monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(3)
    f = rng.random((5, 400))
    f[:, :40] = np.arange(40).reshape(1, -1) % 12 / 11  # bin edges k / N exactly
    f[0, :6] = (0.0, 1.0, -0.3, 1.7, 1e-300, 1 - 1e-16)  # ends, values outside [0, 1]
    for n_bins in (2, 11, 64):
        fast = curvature.curvature_histogram(f, n_bins, kernels)
        monkeypatch.setenv("HIM_DEPTH_BACKEND", "numpy")
        assert np.array_equal(fast, curvature.curvature_histogram(f, n_bins))
        monkeypatch.setenv("HIM_DEPTH_BACKEND", "auto")


@pytest.mark.parametrize("alignment", ["image", "max"])
def test_sector_maxima_match_numpy(kernels, alignment: str) -> None:
    rng = np.random.default_rng(5)
    angles = np.linspace(-np.pi, np.pi, 73)  # sector edges and ±π included
    pts = np.concatenate(
        [np.stack([50 + 30 * np.cos(angles), 50 - 30 * np.sin(angles)], 1), rng.random((500, 2)) * 100]
    )
    pts = np.rint(pts).astype(np.int64)
    for n_sectors in (4, 36, 360):
        fast = _distance(pts, 50.0, 50.0, n_sectors, alignment, kernels)
        assert np.array_equal(fast, _distance(pts, 50.0, 50.0, n_sectors, alignment, None))


def test_near_mask_is_depth_mask_and_skin(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("HIM_DEPTH_BACKEND", "auto")
    rng = np.random.default_rng(9)
    z = (rng.random((40, 50)) * 2).astype(np.float32)
    z[rng.random(z.shape) < 0.2] = 0
    skin = rng.random(z.shape) < 0.5
    for within, k in ((None, 20), (skin, 0), (skin, 5000), (np.zeros(z.shape, bool), 3)):
        got = _segment_fast.near_mask(z, within, k, 0.12)
        assert got is not None
        near, v = segment.depth_mask(z, 0.12, k, within)
        want = near if within is None else near & within
        assert np.array_equal(got[0], want.view(np.uint8)) and got[1] == v


def test_disc_table_cache_stays_within_its_budget(kernels, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(disc_sums, "_TABLE_CACHE_BYTES", 1 << 20)
    monkeypatch.setattr(disc_sums, "_table_cache", type(disc_sums._table_cache)())
    tables = [disc_sums.row_tables(kernels, np.linspace(2.0, 20.0 + i / 7, 15), 24) for i in range(12)]
    cache = disc_sums._table_cache
    assert 1 <= len(cache) < 12
    assert sum(t.nbytes + s.nbytes for t, s in cache.values()) <= 1 << 20
    again = disc_sums.row_tables(kernels, np.linspace(2.0, 20.0 + 11 / 7, 15), 24)  # the latest is kept
    assert again[0] is tables[-1][0] and not again[0].flags.writeable
