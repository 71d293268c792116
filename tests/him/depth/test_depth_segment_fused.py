"""The one-call mask steps of the hand segmentation against the step-by-step numpy and OpenCV code: the
compiled opening and closing, the dilations of the hand-likeness ring, the median depth by radix
selection, and the fused skin, Eq. 17, morphology, component and median call."""

from __future__ import annotations

import importlib.util

import cv2
import numpy as np
import pytest
from mask_fixtures import blobs

from him.depth import _segment_fast, hand_mask, segment
from him.depth.camera import CameraIntrinsics

pytestmark = pytest.mark.skipif(importlib.util.find_spec("numba") is None, reason="numba is not installed")


@pytest.fixture
def k(monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("HIM_DEPTH_BACKEND", "auto")
    kernels = _segment_fast.kernels()
    assert kernels is not None
    return kernels


@pytest.mark.parametrize("size", [3, 5, 7, 11])
def test_open_close_and_dilation_match_opencv(k, size: int) -> None:
    se = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))
    widths, rows, _ = _segment_fast._element(se)
    rng = np.random.default_rng(size)
    for shape in ((1, 1), (2, 9), (9, 2), (40, 57), (3 * size, 2 * size + 1)):
        for m in ((rng.random(shape) < 0.5).astype(np.uint8), blobs(rng, shape, flip=0.03)):
            got = m.copy()
            k.open_close(got, widths, rows)
            ref = cv2.morphologyEx(cv2.morphologyEx(m, cv2.MORPH_OPEN, se), cv2.MORPH_CLOSE, se)
            assert np.array_equal(got, ref)
            h, w = shape
            ra = int(widths.max())
            for img, dilate, fill, cv in (
                ((rng.random(shape) * m).astype(np.float32), True, 0.0, cv2.dilate),
                (m, True, 0.0, cv2.dilate),
                (m, False, 1.0, cv2.erode),
            ):
                out = np.empty(shape, img.dtype)
                pad = np.empty((h + size - 1, w + 2 * ra), img.dtype)
                hb = np.empty((widths.size, h + size - 1, w), img.dtype)
                k.binary_morph(img, widths, rows, dilate, fill, pad, hb, out)
                assert np.array_equal(out, cv(img, se))


def test_elements_other_than_centred_runs_are_refused() -> None:
    assert _segment_fast._element(np.triu(np.ones((5, 5), np.uint8))) is None  # rows not centred
    assert _segment_fast._element(np.ones((4, 4), np.uint8)) is None  # even side
    assert _segment_fast._element(np.zeros((3, 3), np.uint8)) is None  # empty
    cross = _segment_fast._element(cv2.getStructuringElement(cv2.MORPH_CROSS, (5, 5)))
    assert cross is not None and cross[0].tolist() == [0, 2] and cross[1].tolist() == [0, 0, 1, 0, 0]


def test_ring_counts_of_an_empty_or_edge_hand_match_opencv(k) -> None:
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5))
    rng = np.random.default_rng(11)
    z = rng.uniform(0.5, 0.8, (30, 40)).astype(np.float32)
    for hand in (np.zeros((30, 40), bool), np.ones((30, 40), bool), blobs(rng, (30, 40), 1, flip=0.03) > 0):
        hand[0, :] = hand.any()  # the mask meets the frame's edge where it has pixels
        ring = cv2.dilate(hand.astype(np.uint8), kernel).astype(bool) & ~hand
        near = cv2.dilate(np.where(hand, z, 0).astype(np.float32), kernel)[ring]
        bg = (z[ring] == 0) | (z[ring] >= near + np.float32(0.05))
        assert _segment_fast.ring_counts(hand, z, None, kernel, 0.05) == (int(ring.sum()), int(bg.sum()))


def test_median_by_selection_is_numpy_median(k) -> None:
    rng = np.random.default_rng(12)
    for trial in range(120):
        h, w = (int(v) for v in rng.integers(1, 40, 2))
        if trial % 3 == 0:
            z = rng.random((h, w)).astype(np.float32)
        elif trial % 3 == 1:  # few distinct millimetre depths: ties at the middle
            z = rng.integers(600, 610, (h, w)).astype(np.uint16) * np.float32(1e-3)
        else:  # far apart exponents, values one float32 apart
            z = rng.choice(np.float32([1e-30, 0.7, np.nextafter(np.float32(0.7), 1), 3e30]), (h, w))
        z[rng.random((h, w)) < 0.2] = 0
        mask = rng.random((h, w)) < 0.6
        ref = z[mask & (z > 0)]
        want = float(np.median(ref)) if ref.size else -1.0
        assert _segment_fast.median_depth(z, mask) == want
        for kk in {0, ref.size // 2, max(ref.size - 1, 0)} if ref.size else ():
            got = k.kth_of(np.ascontiguousarray(ref), ref.size, kk, np.empty(ref.size, np.uint32))
            assert got == np.partition(ref, kk)[kk]


def _crop(rng: np.random.Generator, case: int) -> tuple[np.ndarray, np.ndarray]:
    """A depth and colour crop with a skin blob in front of a desk; ``case`` varies the content."""
    blob = blobs(rng, (60, 80), 3, flip=0.03) > 0
    z = np.where(blob, rng.integers(690, 710, blob.shape), 800).astype(np.uint16)
    z[rng.random(blob.shape) < 0.05] = 0
    rgb = np.where(blob[..., None], (224, 172, 150), (110, 120, 140)).astype(np.uint8)
    rgb = np.clip(rgb + rng.normal(0, 4, rgb.shape), 0, 255).astype(np.uint8)
    if case == 1:
        z[:] = 0  # no reading
    elif case == 2:
        rgb[:] = 128  # no skin
    elif case == 3:
        z[:, :] = np.where(np.arange(80) < 3, 700, 900)  # a thin band: a small mask
    return z, rgb


@pytest.mark.parametrize("smoothing_px", [1, 5, 7])
def test_fused_mask_steps_equal_the_steps(k, smoothing_px: int) -> None:
    p = segment.SegmentationParams(smoothing_px=smoothing_px, min_area_px=300)
    lim = (*p.skin_cr_range, *p.skin_cb_range, p.skin_min_chroma)
    rng = np.random.default_rng(smoothing_px)
    seen = set()
    for i in range(24):
        depth, rgb = _crop(rng, i % 4)
        z = segment.as_depth_m(depth)
        for c in (rgb, None):
            fused = _segment_fast.segment_mask(
                z, c, lim, p.smoothing_px, p.near_outliers_px, p.depth_threshold_m, p.min_area_px
            )
            assert fused is not None
            code, skin, hand, v, area, z_hand = fused
            seen.add(code)
            s_hand, s_skin, s_v, s_area, s_z = hand_mask.mask_steps(z, c, lim, p)
            assert (s_hand is None) == (code in (1, 2))
            if code in (1, 2):
                assert (s_skin is None) == (code == 1)
                continue
            assert np.array_equal(hand, s_hand) and (v, area) == (s_v, s_area)
            assert z_hand == s_z and (code == 3) == (area < p.min_area_px)
            assert (skin is None) == (c is None) and (skin is None or np.array_equal(skin, s_skin))
    assert seen == {0, 1, 2, 3}


def test_segment_hand_compiled_equals_numpy(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(13)
    cam = CameraIntrinsics(80, 60, 580.0, 580.0, 0.0, 0.0)
    p = segment.SegmentationParams(min_area_px=50, hand_area_m2=(1e-5, 0.05))
    reasons = set()
    for i in range(16):
        depth, rgb = _crop(rng, i % 4)
        for c in (rgb, None):
            monkeypatch.setenv("HIM_DEPTH_BACKEND", "auto")
            fast = segment.segment_hand(depth, c, cam, p)
            monkeypatch.setenv("HIM_DEPTH_BACKEND", "numpy")
            ref = segment.segment_hand(depth, c, cam, p)
            assert np.array_equal(fast.mask, ref.mask) and fast.reason == ref.reason
            assert (fast.center, fast.palm_radius_px, fast.depth_ref_m, fast.depth_hand_m) == (
                ref.center,
                ref.palm_radius_px,
                ref.depth_ref_m,
                ref.depth_hand_m,
            )
            reasons.add(fast.reason.split(" ")[0] if fast.reason else "valid")
    assert "valid" in reasons and len(reasons) >= 3


def test_largest_component_on_runs_is_the_pixel_labelling(k) -> None:
    rng = np.random.default_rng(14)
    for seed in range(40):
        shape = ((1, 1), (1, 30), (30, 1), (45, 61))[seed % 4]
        if seed % 3:
            m = blobs(rng, shape, 1 + seed % 5, flip=0.03)
        else:
            m = (rng.random(shape) < 0.45).astype(np.uint8)
        if seed % 7 == 0:  # equal areas: the first in raster order wins
            m[:] = 0
            m[-1:, -1:] = 1
            m[:1, :1] = 1
        want = np.empty(shape, bool)
        want_area = k.largest_component(m, np.empty(shape, np.int32), np.empty(m.size + 1, np.int32), want)
        got = np.empty(shape, bool)
        assert k.largest_component_runs(m, got) == want_area and np.array_equal(got, want)
        _, labels, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
        if stats.shape[0] > 1:
            best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
            assert np.array_equal(got, labels == best)
