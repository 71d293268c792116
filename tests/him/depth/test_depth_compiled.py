"""The compiled kernels of him.depth against the numpy and OpenCV code they reproduce, bit for bit."""

from __future__ import annotations

import importlib.util

import cv2
import numpy as np
import pytest
from scipy import ndimage

from him.depth import _segment_fast, curvature
from him.depth.camera import KINECT_V1
from him.depth.color import skin_ycbcr
from him.depth.disparity import correlated_noise_int, noise_margin
from him.depth.noise import KinectDepthSimulator

pytestmark = pytest.mark.skipif(importlib.util.find_spec("numba") is None, reason="numba is not installed")


def _blobs(rng: np.random.Generator, shape: tuple[int, int], n: int = 4) -> np.ndarray:
    m = np.zeros(shape, np.uint8)
    h, w = shape
    for _ in range(n):
        centre = (int(rng.integers(0, w)), int(rng.integers(0, h)))
        axes = (int(rng.integers(2, max(3, w // 3))), int(rng.integers(2, max(3, h // 3))))
        cv2.ellipse(m, centre, axes, float(rng.uniform(0, 180)), 0, 360, 1, -1)
    m[rng.random(shape) < 0.01] ^= 1
    return m


@pytest.fixture(scope="module")
def k():
    kernels = _segment_fast.kernels()
    assert kernels is not None
    return kernels


def test_skin_test_matches_numpy(k) -> None:
    rgb = np.random.default_rng(0).integers(0, 256, (37, 53, 3), dtype=np.uint8)
    lim = (125.0, 188.0, 77.0, 127.0, 36.0)
    out = _segment_fast.skin_u8(rgb, lim)
    if out is None:  # this machine's BLAS rounds Eq. 16 otherwise: the numpy path runs
        pytest.skip("compiled Eq. 16 not used on this platform")
    assert np.array_equal(out > 0, skin_ycbcr(rgb))


def test_order_statistics_and_largest_component_match_numpy_and_opencv(k) -> None:
    rng = np.random.default_rng(1)
    z = np.where(rng.random((41, 67)) < 0.2, 0, rng.random((41, 67))).astype(np.float32)
    sel = rng.random(z.shape) < 0.5
    for kk in (0, 5, 20, 100, 10_000):
        ref = z[(z > 0) & sel]
        assert (
            _segment_fast.kth_smallest(z, sel, kk)
            == np.partition(ref, min(kk, ref.size - 1))[min(kk, ref.size - 1)]
        )
    assert _segment_fast.median_depth(z, sel) == float(np.median(z[sel & (z > 0)]))
    for seed in range(20):
        m = _blobs(np.random.default_rng(seed), (60, 90), 6)
        if seed % 4 == 0:  # two components of the same area: the first in raster order wins
            m[:] = 0
            m[5:15, 60:70] = m[30:40, 5:15] = 1
        _, labels, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
        best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        hand, area = _segment_fast.largest_component(m)
        assert np.array_equal(hand, labels == best) and area == stats[best, cv2.CC_STAT_AREA]


@pytest.mark.parametrize("width", [7, 45, 106, 200, 203])
def test_gaussian_density_matches_opencv(k, width: int) -> None:
    lanes = _segment_fast._density_lanes(width)
    if not lanes:
        pytest.skip("OpenCV's Gaussian is not reproduced on this platform")
    rng = np.random.default_rng(width)
    m = _blobs(rng, (31, width))
    for sigma in (0.9, 3.3, 16.6):
        ref = cv2.GaussianBlur(m.astype(np.float32), (0, 0), sigma, borderType=cv2.BORDER_CONSTANT)
        box = (0, m.shape[0] - 1, 0, width - 1)
        assert np.array_equal(_segment_fast._density(k, m, sigma, width - width % lanes, box), ref)


def test_palm_climb_reads_the_exact_distance_transform(k) -> None:
    rng = np.random.default_rng(4)
    for _ in range(10):
        m = _blobs(rng, (50, 70), 3)
        exact = np.sqrt(np.rint(ndimage.distance_transform_edt(np.pad(m, 1)) ** 2))[1:-1, 1:-1]
        dist = np.empty(m.shape, np.float32)
        r, c, d = k.palm_circle(m, np.empty(m.shape, np.int64), dist, 25, 35, 2)
        seen = ~np.isnan(dist)
        assert np.array_equal(dist[seen], exact[seen].astype(np.float32)) and d == np.float32(exact[r, c])
        win = exact[max(r - 2, 0) : r + 3, max(c - 2, 0) : c + 3]
        assert d == np.float32(win.max())  # a local maximum of its window


@pytest.mark.parametrize("n_radii", [3, 15, 20])
def test_disc_sums_compiled_equal_numpy(n_radii: int) -> None:
    rng = np.random.default_rng(n_radii)
    m = np.pad(_blobs(rng, (90, 110), 5), 30)
    ys, xs = np.nonzero(cv2.morphologyEx(m, cv2.MORPH_GRADIENT, np.ones((3, 3), np.uint8)))
    radii = np.sort(rng.uniform(0.6, 28.0, n_radii))
    fast = curvature._disc_sums(m, ys, xs, radii)
    assert np.array_equal(fast, curvature._disc_sums_numpy(m, ys, xs, radii))
    flipped = curvature._disc_sums(np.ascontiguousarray(m.T), xs, ys, radii)
    assert np.array_equal(flipped, fast)  # symmetric discs, exact sums


def test_compiled_noise_field_is_the_integer_field() -> None:
    sim = KinectDepthSimulator(KINECT_V1.cropped((100, 100), (37, 61)), backend="numba")
    f = sim._fast
    rng = np.random.default_rng(5)
    bits = rng.bit_generator.random_raw((sim._n_bits + 3) // 4).view(np.uint16)
    f._k.noise_field(f._gauss, bits, 9, f._scales, f._whites, f._tents, f._work, f._field)
    white = np.take(f._gauss, bits[: sim._n_white]).reshape(
        37 + 2 * noise_margin(9), 61 + 2 * noise_margin(9)
    )
    assert np.array_equal(f._field, correlated_noise_int(white, 9, np.empty((37, 61), np.float32)))
