"""The compiled kernels of him.depth against the numpy and OpenCV code they reproduce, bit for bit."""

from __future__ import annotations

import importlib.util

import cv2
import numpy as np
import pytest
from mask_fixtures import blobs
from scipy import ndimage

from him.depth import _segment_fast, curvature, disc_sums
from him.depth.camera import KINECT_V1
from him.depth.color import skin_ycbcr
from him.depth.disparity import correlated_noise_int, noise_margin
from him.depth.kinect_v1 import KinectV1Params
from him.depth.noise import KinectDepthSimulator

pytestmark = pytest.mark.skipif(importlib.util.find_spec("numba") is None, reason="numba is not installed")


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
        m = blobs(np.random.default_rng(seed), (60, 90), 6)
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
    m = blobs(rng, (31, width))
    for sigma in (0.9, 3.3, 16.6):
        ref = cv2.GaussianBlur(m.astype(np.float32), (0, 0), sigma, borderType=cv2.BORDER_CONSTANT)
        box = (0, m.shape[0] - 1, 0, width - 1)
        assert np.array_equal(_segment_fast._density(k, m, sigma, width - width % lanes, box), ref)


def test_hand_only_density_is_the_full_density_on_the_hand(k) -> None:
    lanes = _segment_fast._density_lanes(120)
    if not lanes:
        pytest.skip("OpenCV's Gaussian is not reproduced on this platform")
    m = blobs(np.random.default_rng(6), (90, 120), 5)
    x, y, bw, bh = cv2.boundingRect(m)
    box = (y, y + bh - 1, x, x + bw - 1)
    full = _segment_fast._density(k, m, 7.3, 120 - 120 % lanes, box)
    hand = _segment_fast._density(k, m, 7.3, 120 - 120 % lanes, box, True)
    assert np.array_equal(hand[m > 0], full[m > 0])


@pytest.mark.parametrize("size", [3, 5, 7, 11])
def test_binary_median_matches_opencv(k, size: int) -> None:
    rng = np.random.default_rng(size)
    for shape in ((1, 9), (6, 1), (40, 57), (2 * size, 3)):
        m = (rng.random(shape) < 0.5).astype(np.uint8) * 255
        assert np.array_equal(_segment_fast.skin_median(m, size), cv2.medianBlur(m, size) > 127)


def test_ring_counts_match_opencv_dilations(k) -> None:
    rng = np.random.default_rng(8)
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5))
    for i in range(8):
        hand = blobs(rng, (45, 60), 2) > 0
        if i % 2:
            hand[:, :4] = True  # the mask meets the frame's edge
        z = np.where(rng.random(hand.shape) < 0.1, 0, rng.uniform(0.5, 0.8, hand.shape)).astype(np.float32)
        skin = rng.random(hand.shape) < 0.7 if i % 3 else None
        ring = cv2.dilate(hand.astype(np.uint8), kernel).astype(bool) & ~hand
        near = cv2.dilate(np.where(hand, z, 0).astype(np.float32), kernel)[ring]
        bg = (z[ring] == 0) | (z[ring] >= near + np.float32(0.03))
        if skin is not None:
            bg |= ~skin[ring]
        assert _segment_fast.ring_counts(hand, z, skin, kernel, 0.03) == (int(ring.sum()), int(bg.sum()))


def test_contour_disc_fractions_compiled_equal_numpy(monkeypatch: pytest.MonkeyPatch) -> None:
    from him.depth.features import hand_contour

    rng = np.random.default_rng(7)
    for i in range(6):
        m = blobs(rng, (70, 90), 4) > 0
        m[:, : 3 * i] = True  # some masks leave the frame
        contour = hand_contour(m)
        radii = np.sort(rng.uniform(0.6, 20.0, 15))
        monkeypatch.setenv("HIM_DEPTH_BACKEND", "auto")
        fast = curvature.contour_disc_fractions(m, contour, radii)
        monkeypatch.setenv("HIM_DEPTH_BACKEND", "numpy")
        assert np.array_equal(fast, curvature.contour_disc_fractions(m, contour, radii))


def test_palm_climb_reads_the_exact_distance_transform(k) -> None:
    rng = np.random.default_rng(4)
    for _ in range(10):
        m = blobs(rng, (50, 70), 3)
        exact = np.sqrt(np.rint(ndimage.distance_transform_edt(np.pad(m, 1)) ** 2))[1:-1, 1:-1]
        dist = np.empty(m.shape, np.float32)
        box = np.array((0, m.shape[0] - 1, 0, m.shape[1] - 1), np.int64)
        r, c, d = k.palm_circle(m, np.empty(m.shape, np.int64), dist, 25, 35, 2, box)
        seen = ~np.isnan(dist)
        assert np.array_equal(dist[seen], exact[seen].astype(np.float32)) and d == np.float32(exact[r, c])
        win = exact[max(r - 2, 0) : r + 3, max(c - 2, 0) : c + 3]
        assert d == np.float32(win.max())  # a local maximum of its window
        if m[25, 35]:  # the same climb where only the hand's bounding box is filled
            x, y, bw, bh = cv2.boundingRect(m)
            tight = np.array((y, y + bh - 1, x, x + bw - 1), np.int64)
            gap = np.full(m.shape, -7, np.int64)
            assert k.palm_circle(m, gap, np.empty(m.shape, np.float32), 25, 35, 2, tight) == (r, c, d)


@pytest.mark.parametrize("n_radii", [3, 15, 20])
def test_disc_sums_compiled_equal_numpy(n_radii: int) -> None:
    rng = np.random.default_rng(n_radii)
    m = np.pad(blobs(rng, (90, 110), 5), 30)
    ys, xs = np.nonzero(cv2.morphologyEx(m, cv2.MORPH_GRADIENT, np.ones((3, 3), np.uint8)))
    radii = np.sort(rng.uniform(0.6, 28.0, n_radii))
    fast = disc_sums.disc_sums(m, ys, xs, radii)
    assert np.array_equal(fast, disc_sums._disc_sums_numpy(m, ys, xs, radii))
    flipped = disc_sums.disc_sums(np.ascontiguousarray(m.T), xs, ys, radii)
    assert np.array_equal(flipped, fast)  # symmetric discs, exact sums


@pytest.mark.parametrize(
    ("k", "shape"), [(9, (37, 61)), (3, (2, 2)), (15, (20, 3)), (17, (9, 40)), (31, (33, 35))]
)
def test_compiled_noise_field_is_the_integer_field(k: int, shape: tuple[int, int]) -> None:
    params = KinectV1Params(window_px=k)
    sim = KinectDepthSimulator(KINECT_V1.cropped((100, 100), shape), params, backend="numba")
    f = sim._fast
    rng = np.random.default_rng(5)
    bits = rng.bit_generator.random_raw((sim._n_bits + 3) // 4).view(np.uint16)
    bits[:7] = np.array([0, 65535, 0, 65535, 0, 0, 65535], np.uint16)  # the table's extremes
    field = np.empty(shape, np.float32)
    f._k.noise_field(f._gauss, bits, k, f._scales, *f._noise_rings[:2], field)
    e = noise_margin(k)
    white = np.take(f._gauss, bits[: sim._n_white]).reshape(shape[0] + 2 * e, shape[1] + 2 * e)
    assert np.array_equal(field, correlated_noise_int(white, k, np.empty(shape, np.float32)))
