"""The compiled path of the hand segmentation: :mod:`him.depth._segment_kernels` and
:mod:`him.depth._mask_kernels` behind checks.

Each function returns what the numpy and OpenCV code of :mod:`him.depth.hand_mask`, :mod:`him.depth.palm` and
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
from him.depth import _palm_kernels as pk
from him.depth import _segment_fused_kernels as fk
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
    "segment_mask",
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
            sk.largest_component,
            sk._root,
            sk.largest_component_runs,
            pk.palm_start,
            pk._edt,
            pk.palm_circle,
            mk.binary_median,
            mk.gaussian_density,
            pk.palm_fit,
            sk.near_mask,
            mk.binary_morph,
            mk.open_close,
            fk.kth_of,
            fk.median_select,
            fk._window,
            fk.segment_mask,
            fk.ring_counts_se,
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
    """Eq. 17 AND ``within``: ``(mask (H, W) uint8 0/1, V)`` as :func:`him.depth.hand_mask.depth_mask`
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
    return float(k.median_select(z, mask, np.empty(z.size, np.float32)))


def largest_component(mask_u8: np.ndarray) -> tuple[np.ndarray, int] | None:
    """The largest 8-connected component of ``mask_u8`` as (H, W) bool and its area, or None."""
    k = kernels()
    if k is None:
        return None
    out = np.empty(mask_u8.shape, bool)
    return out, int(k.largest_component_runs(mask_u8, out))


def ring_counts(
    hand: np.ndarray, z: np.ndarray, skin: np.ndarray | None, kernel: np.ndarray, step: float
) -> tuple[int, int] | None:
    """(ring pixels, background pixels among them) of the hand-likeness test, or None."""
    k = kernels()
    if k is None:
        return None
    elem = _element(kernel)
    if elem is None or not _morph_matches(elem[2]):
        return None
    s = skin if skin is not None else np.zeros((1, 1), bool)
    n_ring, n_bg = k.ring_counts_se(hand, z, s, skin is not None, elem[0], elem[1], np.float32(step))
    return int(n_ring), int(n_bg)


_elements: dict[bytes, tuple[np.ndarray, np.ndarray, bytes] | None] = {}


def _element(kernel: np.ndarray) -> tuple[np.ndarray, np.ndarray, bytes] | None:
    """A structuring element as :func:`him.depth._mask_kernels.binary_morph` takes it: ``(widths,
    row_width, key)``, or None when it is not a square of odd side whose rows are centred runs."""
    e = np.ascontiguousarray(kernel, np.uint8)
    key = e.tobytes() + bytes(str(e.shape), "ascii")
    if key in _elements:
        return _elements[key]
    out = None
    k = e.shape[0]
    if e.ndim == 2 and e.shape == (k, k) and k % 2 == 1:
        half = []
        for row in e != 0:
            nz = np.flatnonzero(row)
            centred = nz.size == 0 or (nz[0] + nz[-1] == k - 1 and nz.size == nz[-1] - nz[0] + 1)
            if not centred:
                half = None
                break
            half.append(-1 if nz.size == 0 else int(nz.size // 2))
        if half is not None and max(half) >= 0:
            widths = np.array(sorted({a for a in half if a >= 0}), np.int64)
            rows = np.array([-1 if a < 0 else int(np.searchsorted(widths, a)) for a in half], np.int64)
            widths.flags.writeable = rows.flags.writeable = False
            out = (widths, rows, key)
    _elements[key] = out
    return out


@functools.lru_cache(maxsize=64)
def _morph_matches(key: bytes) -> bool:
    """Whether the compiled dilation and erosion by the element ``key`` (of :func:`_element`) and the
    opening then closing give OpenCV's results on random masks of a few sizes (the frame's edges
    included)."""
    kk = _compiled()
    widths, rows, _ = _elements[key]
    se = np.frombuffer(key[: rows.size**2], np.uint8).reshape(rows.size, rows.size)
    rng = np.random.default_rng(rows.size)
    for h, w in ((1, 1), (3, 40), (37, 53), (64, 7)):
        for p in (0.2, 0.5, 0.8):
            m = (rng.random((h, w)) < p).astype(np.uint8)
            ref = cv2.morphologyEx(cv2.morphologyEx(m, cv2.MORPH_OPEN, se), cv2.MORPH_CLOSE, se)
            got = m.copy()
            kk.open_close(got, widths, rows)
            z = (rng.random((h, w)) * m).astype(np.float32)
            pad = rows.size - 1, w + 2 * int(widths.max())
            near = np.empty((h, w), np.float32)
            kk.binary_morph(
                z,
                widths,
                rows,
                True,
                0.0,
                np.empty((h + pad[0], pad[1]), np.float32),
                np.empty((widths.size, h + pad[0], w), np.float32),
                near,
            )
            if not (np.array_equal(got, ref) and np.array_equal(near, cv2.dilate(z, se))):
                log.debug("compiled morphology differs from OpenCV's for a %d x %d element", *se.shape)
                return False
    return True


@functools.lru_cache(maxsize=64)
def _ellipse_element(k: int) -> tuple[np.ndarray, np.ndarray, bytes] | None:
    return _element(cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k)))


def segment_mask(
    z: np.ndarray,
    rgb: np.ndarray | None,
    lim: tuple[float, float, float, float, float],
    k_median: int,
    near_k: int,
    t: float,
    min_area: int,
) -> tuple[int, np.ndarray | None, np.ndarray, float, int, float] | None:
    """The mask steps of :func:`him.depth.segment.segment_hand` in one compiled call
    (:func:`him.depth._segment_fused_kernels.segment_mask`), or None where a step's kernel is not used.

    Args:
        z: (H, W) float32 depth, metres; rgb: (H, W, 3) uint8 colour or None.
        lim: Cr low, Cr high, Cb low, Cb high, smallest chroma; k_median: the median filter's and the
            opening's window side (odd; 1: neither).
        near_k, t: Eq. 17's ``near_outliers_px`` and ``T``; min_area: the smallest hand, pixels.

    Returns:
        ``(code, skin or None, hand, V, area, z_hand)`` (see the kernel).
    """
    k = kernels()
    if k is None:
        return None
    h, w = z.shape
    if k_median > 1:
        elem = _ellipse_element(k_median)
        if elem is None or not _morph_matches(elem[2]):
            return None
        widths, rows = elem[0], elem[1]
    else:
        widths = rows = np.zeros(0, np.int64)
    hand = np.empty((h, w), bool)
    if rgb is not None:
        if not _skin_matches(w) or (k_median > 1 and not _median_matches(k_median)):
            return None
        r, g, b = cv2.split(np.ascontiguousarray(rgb))
        skin = np.empty((h, w), bool)
    else:
        r = g = b = np.zeros((1, 1), np.uint8)
        skin = np.zeros((1, 1), bool)
    lims = np.array((*lim[:4], lim[4] ** 2), np.float64)
    code, v, area, z_hand = k.segment_mask(
        z,
        r,
        g,
        b,
        rgb is not None,
        YCBCR_MATRIX,
        YCBCR_OFFSET,
        lims,
        k_median,
        near_k,
        t,
        widths,
        rows,
        min_area,
        skin,
        hand,
    )
    return int(code), skin if rgb is not None else None, hand, max(float(v), 0.0), int(area), float(z_hand)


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
