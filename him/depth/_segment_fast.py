"""The compiled path of the hand segmentation: :mod:`him.depth._segment_kernels` and
:mod:`him.depth._mask_kernels` behind checks.

Each function returns what the numpy and OpenCV code of :mod:`him.depth.segment` and
:mod:`him.depth.plausibility` computes, bit for bit, or None where the compiled path is not available
(numba missing, ``HIM_DEPTH_BACKEND=numpy``, or a probe of this frame size where the kernel and the
library it reproduces disagree: a BLAS or an OpenCV build that rounds otherwise), and the caller then
runs its own code. The probes run once per frame size (a few milliseconds).
"""

from __future__ import annotations

import functools
import logging
from types import SimpleNamespace

import cv2
import numpy as np

from him.depth import _mask_kernels as mk
from him.depth import _segment_kernels as sk
from him.depth._kernels import resolve_backend
from him.depth._numba import compile_kernels
from him.depth.color import YCBCR_MATRIX, YCBCR_OFFSET, rgb_to_ycbcr

__all__ = [
    "density_start",
    "kernels",
    "kth_smallest",
    "largest_component",
    "median_depth",
    "near_mask",
    "ring_counts",
    "skin_median",
    "skin_u8",
]

log = logging.getLogger(__name__)

_MIN_TAPS = 7
"""Smallest Gaussian kernel reproduced (OpenCV filters shorter symmetric kernels with other code)."""
_MAX_TAPS = 511
"""Largest Gaussian kernel whose running-sum table (1 MB) is built; wider ones go to OpenCV."""


@functools.lru_cache(maxsize=1)
def _compiled() -> SimpleNamespace | None:
    return compile_kernels(
        (
            sk.ycbcr_values,
            sk.skin_u8,
            sk.kth_smallest,
            sk.median_of,
            sk.largest_component,
            sk.ring_background,
            sk.palm_start,
            sk._edt,
            sk.palm_circle,
            mk.binary_median,
            mk.gaussian_density,
            sk.palm_fit,
            sk.near_mask,
        )
    )


def kernels() -> SimpleNamespace | None:
    """The compiled kernels, or None (numba missing or ``HIM_DEPTH_BACKEND=numpy``)."""
    if resolve_backend(None) == "numpy":
        return None
    return _compiled()


@functools.lru_cache(maxsize=256)
def _skin_matches(width: int) -> bool:
    """Whether the compiled Eq. 16 gives numpy's bits on random colours of frames of this width (numpy
    multiplies each row of pixels by the matrix with one BLAS call)."""
    k = _compiled()
    rgb = np.random.default_rng(16).integers(0, 256, (4, width, 3), dtype=np.uint8)
    out = np.empty((4, width, 3))
    k.ycbcr_values(rgb, YCBCR_MATRIX, YCBCR_OFFSET, out)
    same = bool(np.array_equal(out, rgb_to_ycbcr(rgb)))
    if not same:
        log.debug("compiled Eq. 16 differs from numpy's for frames %d px wide; using numpy", width)
    return same


def skin_u8(rgb: np.ndarray, lim: tuple[float, float, float, float, float]) -> np.ndarray | None:
    """(H, W) uint8 0/255 skin test of :func:`him.depth.color.skin_ycbcr`, or None."""
    k = kernels()
    if k is None or not _skin_matches(rgb.shape[1]):
        return None
    out = np.empty(rgb.shape[:2], np.uint8)
    r, g, b = cv2.split(np.ascontiguousarray(rgb))
    k.skin_u8(r, g, b, YCBCR_MATRIX, YCBCR_OFFSET, np.array(lim, np.float64), out)
    return out


@functools.lru_cache(maxsize=64)
def _median_matches(k: int) -> bool:
    """Whether the compiled binary median gives ``cv2.medianBlur``'s result for windows of side ``k``
    on random masks of a few sizes (the frame's edges included)."""
    kk = _compiled()
    rng = np.random.default_rng(k)
    for h, w in ((1, 1), (3, 40), (37, 53), (64, 7), (2 * k + 3, 2 * k + 5)):
        for p in (0.2, 0.5, 0.8):
            m = (rng.random((h, w)) < p).astype(np.uint8) * 255
            out = np.empty((h, w), bool)
            kk.binary_median(m, k, np.empty(w + k - 1, np.int32), np.empty(w + k, np.int32), out)
            if not np.array_equal(out, cv2.medianBlur(m, k) > 127):
                log.debug("compiled median differs from OpenCV's for %d x %d windows; using OpenCV", k, k)
                return False
    return True


def skin_median(m255: np.ndarray, k: int) -> np.ndarray | None:
    """``cv2.medianBlur(m255, k) > 127`` of a 0/255 (H, W) uint8 mask as (H, W) bool, or None."""
    kk = kernels()
    if kk is None or not _median_matches(k):
        return None
    out = np.empty(m255.shape, bool)
    w = m255.shape[1]
    kk.binary_median(m255, k, np.empty(w + k - 1, np.int32), np.empty(w + k, np.int32), out)
    return out


def kth_smallest(z: np.ndarray, within: np.ndarray | None, k: int) -> float | None:
    """The ``k``-th smallest valid depth (of ``within``), -1.0 when none, or None without kernels."""
    kk = kernels()
    if kk is None:
        return None
    sel = within if within is not None else np.zeros((1, 1), bool)
    return float(kk.kth_smallest(z, sel, within is not None, k, np.empty(z.size, np.float32)))


def near_mask(z: np.ndarray, within: np.ndarray | None, k: int, t: float) -> tuple[np.ndarray, float] | None:
    """Eq. 17 AND ``within``: ``(mask (H, W) uint8 0/1, V)`` as :func:`him.depth.segment.depth_mask`
    gives them (V = 0.0 and an empty mask when no pixel qualifies), or None without kernels."""
    kk = kernels()
    if kk is None:
        return None
    out = np.zeros(z.shape, np.uint8)
    sel = within if within is not None else np.zeros((1, 1), bool)
    v = float(kk.near_mask(z, sel, within is not None, k, t, np.empty(z.size, np.float32), out))
    return out, max(v, 0.0)


def median_depth(z: np.ndarray, mask: np.ndarray) -> float | None:
    """``np.median(z[mask & (z > 0)])`` (-1.0 when empty), or None without kernels."""
    k = kernels()
    if k is None:
        return None
    return float(k.median_of(z, mask, np.empty(z.size, np.float32)))


def largest_component(mask_u8: np.ndarray) -> tuple[np.ndarray, int] | None:
    """The largest 8-connected component of ``mask_u8`` as (H, W) bool and its area, or None."""
    k = kernels()
    if k is None:
        return None
    out = np.empty(mask_u8.shape, bool)
    labels = np.empty(mask_u8.shape, np.int32)
    area = k.largest_component(mask_u8, labels, np.empty(mask_u8.size + 1, np.int32), out)
    return out, int(area)


def ring_counts(
    hand: np.ndarray, z: np.ndarray, skin: np.ndarray | None, kernel: np.ndarray, step: float
) -> tuple[int, int] | None:
    """(ring pixels, background pixels among them) of the hand-likeness test, or None."""
    k = kernels()
    if k is None:
        return None
    ring = cv2.dilate(hand.view(np.uint8), kernel)
    near = cv2.dilate(np.multiply(z, hand, dtype=np.float32), kernel)
    s = skin if skin is not None else np.zeros((1, 1), bool)
    n_ring, n_bg = k.ring_background(ring, hand, near, z, s, skin is not None, np.float32(step))
    return int(n_ring), int(n_bg)


def _taps(sigma: float) -> int:
    """OpenCV's Gaussian kernel size for a float image: ``round(8σ + 1) | 1``."""
    return int(np.rint(sigma * 8 + 1)) | 1


@functools.lru_cache(maxsize=256)
def _density_lanes(width: int) -> int:
    """OpenCV's float32 vector width for the Gaussian of frames of this width (0: not reproduced); its
    arithmetic differs between columns only in the vector lanes and the scalar tail of each row."""
    k = _compiled()
    rng = np.random.default_rng(17)
    h, w = 24, width
    shape = (h, w)
    m = np.zeros(shape, np.uint8)
    for _ in range(4):
        axes = (int(rng.integers(1, max(2, w // 2))), int(rng.integers(1, max(2, h // 2))))
        centre = (int(rng.integers(0, w)), int(rng.integers(0, h)))
        cv2.ellipse(m, centre, axes, float(rng.uniform(0, 180)), 0, 360, 1, -1)
    m[rng.random(shape) < 0.02] ^= 1
    for sigma in (1.3, 4.7):
        ref = cv2.GaussianBlur(m.astype(np.float32), (0, 0), sigma, borderType=cv2.BORDER_CONSTANT)
        for lanes in (8, 16, 4):
            if np.array_equal(_density(k, m, sigma, w - w % lanes, (0, h - 1, 0, w - 1)), ref):
                break
        else:
            log.debug("compiled Gaussian differs from OpenCV's for frames %d px wide; using OpenCV", w)
            return 0
    return lanes


@functools.lru_cache(maxsize=256)
def _gaussian(sigma: float) -> np.ndarray:
    """OpenCV's float32 Gaussian kernel of a float image for ``sigma`` (read-only, shared)."""
    taps = cv2.getGaussianKernel(_taps(sigma), sigma, cv2.CV_32F).ravel()
    taps.flags.writeable = False
    return taps


def _density(
    k: SimpleNamespace, hand_u8: np.ndarray, sigma: float, vec_end: int, box: tuple, hand_only: bool = False
) -> np.ndarray:
    taps = _gaussian(sigma)
    h, w = hand_u8.shape
    out = np.zeros((h, w), np.float32)
    rows = np.empty((h + taps.size - 1, w), np.float32)
    sums = np.empty((taps.size, taps.size), np.float32)
    line = np.zeros(w + taps.size - 1, np.float32)
    k.gaussian_density(hand_u8, taps, vec_end, np.asarray(box, np.int64), sums, rows, line, out, hand_only)
    return out


def density_start(
    hand: np.ndarray, hand_u8: np.ndarray, sigma: float, ratio: float
) -> tuple[int, int, float] | None:
    """The palm circle of :func:`him.depth.segment.segment_hand`: ``(row, col, distance)`` at the end of
    the hill climb from the template pixel nearest the centroid, or None."""
    k = kernels()
    if k is None or not _MIN_TAPS <= _taps(sigma) <= _MAX_TAPS:
        return None
    lanes = _density_lanes(hand.shape[1])
    if not lanes:
        return None
    w = hand.shape[1]
    r, c, d = k.palm_fit(hand, hand_u8, _gaussian(sigma), w - w % lanes, ratio, 2)
    return int(r), int(c), float(d)
