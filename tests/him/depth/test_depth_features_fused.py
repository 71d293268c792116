"""The compiled distance and curvature steps of the Kinect features against the numpy code they replace:
the polar coordinates and sector maxima of the contour, and the window, gradient, disc sums and
histograms of the curvature in two calls."""

from __future__ import annotations

import importlib.util

import cv2
import numpy as np
import pytest

from him.depth import curvature, features
from him.depth.features import hand_contour

pytestmark = pytest.mark.skipif(importlib.util.find_spec("numba") is None, reason="numba is not installed")


def _mask(rng: np.random.Generator, shape: tuple[int, int], edge: int) -> np.ndarray:
    m = np.zeros(shape, np.uint8)
    h, w = shape
    for _ in range(4):
        centre = (int(rng.integers(0, w)), int(rng.integers(0, h)))
        axes = (int(rng.integers(3, max(4, w // 3))), int(rng.integers(3, max(4, h // 3))))
        cv2.ellipse(m, centre, axes, float(rng.uniform(0, 180)), 0, 360, 1, -1)
    m[:, :edge] = 1  # the mask leaves the frame
    return m > 0


def test_polar_coordinates_match_numpy_at_every_offset(kernels) -> None:
    if not features._polar_matches(64):
        pytest.skip("compiled hypot or atan2 not used on this platform")
    side = 2 * 64 + 1
    pts = np.stack(np.meshgrid(np.arange(side), np.arange(side), indexing="ij"), -1).reshape(-1, 2)
    d, theta = np.empty(pts.shape[0]), np.empty(pts.shape[0])
    kernels.polar(pts, 64.0, 64.0, d, theta)
    du, dv = pts[:, 0] - 64.0, pts[:, 1] - 64.0
    assert np.array_equal(d, np.hypot(du, dv)) and np.array_equal(theta, np.arctan2(-dv, du))
    assert np.signbit(theta[(dv == 0) & (du < 0)]).all()  # −0 above a negative offset: −π, as numpy


@pytest.mark.parametrize("alignment", ["image", "max"])
def test_distance_vector_matches_numpy(kernels, alignment: str) -> None:
    rng = np.random.default_rng(21)
    for i in range(8):
        m = _mask(rng, (90, 120), 3 * i)
        contour = hand_contour(m)
        centre = (float(rng.integers(0, 120)), float(rng.integers(0, 90)))
        for n_sectors in (4, 36, 360):
            fast = features._distance(contour, *centre, n_sectors, alignment, kernels)
            ref = features._distance(contour.astype(np.float64), *centre, n_sectors, alignment, None)
            assert np.array_equal(fast, ref)
    one = np.array([[5, 7]] * 9, np.int64)  # every point on the centre: zeros
    assert not features._distance(one, 5.0, 7.0, 36, alignment, kernels).any()


def test_contour_curvature_histogram_equals_numpy(kernels, monkeypatch: pytest.MonkeyPatch) -> None:
    if not curvature._norms_match():
        pytest.skip("compiled float32 hypot not used on this platform")
    rng = np.random.default_rng(23)
    for i in range(8):
        m = _mask(rng, (80, 100), 4 * (i % 3))
        contour = hand_contour(m)
        radii = np.sort(rng.uniform(0.6, 30.0, 15))
        for n_bins in (2, 11):
            fast = curvature.contour_curvature_histogram(m, contour, radii, n_bins, kernels)
            monkeypatch.setenv("HIM_DEPTH_BACKEND", "numpy")
            ref = curvature.curvature_histogram(curvature.disc_fractions_at(m, contour, radii), n_bins)
            monkeypatch.setenv("HIM_DEPTH_BACKEND", "auto")
            assert np.array_equal(fast, ref)


def test_contour_window_is_the_padded_crop(kernels) -> None:
    rng = np.random.default_rng(24)
    m = _mask(rng, (50, 70), 5)
    pts = hand_contour(m)
    big, window, u, v = kernels.contour_window(m, pts, 9, 4)
    (u_lo, v_lo), (u_hi, v_hi) = pts.min(axis=0), pts.max(axis=0)
    c0, r0 = max(u_lo - 9, 0), max(v_lo - 9, 0)
    c1, r1 = min(u_hi + 10, 70), min(v_hi + 10, 50)
    want = np.pad(m[r0:r1, c0:c1].astype(np.uint8), 5)
    assert np.array_equal(big, want) and np.array_equal(window, want[4:-4, 4:-4].astype(np.float32))
    assert np.array_equal(u, pts[:, 0] - c0 + 1) and np.array_equal(v, pts[:, 1] - r0 + 1)
    assert (big[v + 4, u + 4] == 1).all()  # the contour points are hand pixels


def test_row_transitions_are_the_next_change_of_each_row(kernels) -> None:
    rng = np.random.default_rng(25)
    for shape in ((1, 1), (1, 2), (3, 1), (6, 9), (20, 33)):
        for p in (0.0, 0.2, 0.5, 0.9, 1.0):
            m = (rng.random(shape) < p).astype(np.uint8)
            nxt = np.full((shape[0], shape[1] + 1), -7, np.int32)
            kernels.row_transitions(m, nxt)
            h, w = shape
            for y in range(h):
                change = [t for t in range(1, w) if m[y, t] != m[y, t - 1]]
                want = [min([t for t in change if t >= max(x, 1)], default=w) for x in range(w + 1)]
                assert nxt[y].tolist() == want
