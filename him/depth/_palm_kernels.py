"""Compiled kernels of the palm circle (:func:`him.depth.palm.palm_circle`), with numba, called by
:mod:`him.depth._segment_fast`; each gives the bits of the numpy and OpenCV code it replaces.

* :func:`palm_start` and :func:`palm_circle`: the template pixel nearest the mask's centroid, then
  the hill climb on the exact Euclidean distance to the nearest non-hand pixel, evaluated only where
  the climb looks (:func:`him.depth.palm.hand_distance` over the frame: ``sqrt`` of an exact integer
  squared distance, correctly rounded to float32), in the hand's bounding box;
* :func:`palm_fit`: the Gaussian density (:func:`him.depth._mask_kernels.gaussian_density`), both and
  the bounding box in one call.
"""

from __future__ import annotations

import numpy as np

from him.depth import _mask_kernels as mk

__all__ = ["palm_circle", "palm_fit", "palm_start"]


def palm_start(hand: np.ndarray, density: np.ndarray, ratio: float, box: np.ndarray) -> tuple[int, int]:
    """The template pixel (hand with ``density >= float32(ratio · max)``) nearest the hand's centroid,
    ``(row, col)``, ties to the first in raster order; (−1, −1) for an empty hand. ``box``: (4,) int64
    ``y0, y1, x0, x1`` (inclusive) holding every hand pixel."""
    n = 0
    sy = 0
    sx = 0
    top = np.float32(-np.inf)
    for y in range(box[0], box[1] + 1):
        for x in range(box[2], box[3] + 1):
            if hand[y, x]:
                n += 1
                sy += y
                sx += x
                top = max(top, density[y, x])
    if n == 0:
        return -1, -1
    cy, cx = np.float64(sy) / n, np.float64(sx) / n
    thr = np.float32(ratio * np.float64(top))
    best = np.inf
    br, bc = -1, -1
    for y in range(box[0], box[1] + 1):
        for x in range(box[2], box[3] + 1):
            if hand[y, x] and density[y, x] >= thr:
                dy, dx = np.float64(y) - cy, np.float64(x) - cx
                d = dy * dy + dx * dx
                if d < best:
                    best, br, bc = d, y, x
    return br, bc


def _edt(hand: np.ndarray, gap: np.ndarray, y: int, x: int, y0: int, y1: int) -> np.float32:
    """Exact distance from ``(y, x)`` to the nearest non-hand pixel, the frame's outside included (``gap``
    is read in the rows ``y0 … y1`` that hold the hand)."""
    h = hand.shape[0]
    if not hand[y, x]:
        return np.float32(0.0)
    best = gap[y, x] * gap[y, x]
    for d in range(1, h + 1):
        if d * d >= best:
            break
        if y - d < 0 or y + d >= h:
            best = min(best, d * d)
            break
        for yy in (y - d, y + d):
            g = gap[yy, x] if y0 <= yy <= y1 else 0
            best = min(best, g * g + d * d)
    return np.float32(np.sqrt(np.float64(best)))


def palm_circle(
    hand: np.ndarray, gap: np.ndarray, dist: np.ndarray, r: int, c: int, step: int, box: np.ndarray
) -> tuple[int, int, np.float32]:
    """The hill climb of ``palm._hill_climb`` from ``(r, c)`` on the exact distance transform.

    Args:
        hand: (H, W) uint8 binary mask.
        gap: (H, W) int64 scratch: per row, each pixel's distance to the nearest non-hand pixel of its
            row (the frame's outside included).
        dist: (H, W) float32 scratch: the distances evaluated (NaN: not yet).
        r, c: the start pixel, of the hand; step: half-size of the window.
        box: (4,) int64 ``y0, y1, x0, x1`` (inclusive) holding every hand pixel: ``gap`` is filled there,
            ``dist`` around it.

    Returns:
        ``(row, col, distance)`` of the local maximum reached.
    """
    h, w = hand.shape
    y0, y1, x0, x1 = box[0], box[1], box[2], box[3]
    for y in range(y0, y1 + 1):
        run = 0
        for x in range(x0, x1 + 1):
            run = run + 1 if hand[y, x] else 0
            gap[y, x] = run
        run = 0
        for x in range(x1, x0 - 1, -1):
            run = run + 1 if hand[y, x] else 0
            gap[y, x] = min(gap[y, x], run)
    for y in range(max(y0 - step, 0), min(y1 + step, h - 1) + 1):  # the climb's windows
        for x in range(max(x0 - step, 0), min(x1 + step, w - 1) + 1):
            dist[y, x] = np.nan
    for _ in range(h + w):
        r0, c0 = max(r - step, 0), max(c - step, 0)
        r1, c1 = min(r + step, h - 1), min(c + step, w - 1)
        br, bc = r0, c0
        bv = np.float32(-1.0)
        for y in range(r0, r1 + 1):
            for x in range(c0, c1 + 1):
                if np.isnan(dist[y, x]):
                    dist[y, x] = _edt(hand, gap, y, x, y0, y1)
                if dist[y, x] > bv:
                    bv, br, bc = dist[y, x], y, x
        if np.isnan(dist[r, c]):
            dist[r, c] = _edt(hand, gap, r, c, y0, y1)
        if bv <= dist[r, c]:
            break
        r, c = br, bc
    if np.isnan(dist[r, c]):
        dist[r, c] = _edt(hand, gap, r, c, y0, y1)
    return r, c, dist[r, c]


def palm_fit(
    hand: np.ndarray, hand_u8: np.ndarray, taps: np.ndarray, vec_end: int, ratio: float, step: int
) -> tuple[int, int, np.float32]:
    """:func:`palm_start` on the Gaussian density of the hand (:func:`him.depth._mask_kernels.
    gaussian_density`, ``hand_only``), then :func:`palm_circle`, in the hand's bounding box.

    Args:
        hand: (H, W) bool mask with at least one pixel; hand_u8: the same as uint8.
        taps: (K,) float32 Gaussian kernel, K odd and at least 7; vec_end: as ``gaussian_density``.
        ratio: ``T_v``; step: half-size of the climb's windows.

    Returns:
        ``(row, col, distance)`` of the local maximum reached.
    """
    h, w = hand.shape
    y0, y1, x0, x1 = h, -1, w, -1
    for y in range(h):
        for x in range(w):
            if hand[y, x]:
                y0, y1, x0, x1 = min(y0, y), max(y1, y), min(x0, x), max(x1, x)
    box = np.array((y0, y1, x0, x1), np.int64)
    ks = taps.size
    density = np.zeros((h, w), np.float32)
    rows = np.empty((h + ks - 1, w), np.float32)
    line = np.zeros(w + ks - 1, np.float32)
    sums = np.empty((ks, ks), np.float32)
    mk.gaussian_density(hand_u8, taps, vec_end, box, sums, rows, line, density, True)
    r, c = palm_start(hand, density, ratio, box)
    return palm_circle(hand_u8, np.empty((h, w), np.int64), np.empty((h, w), np.float32), r, c, step, box)
