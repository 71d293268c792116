"""Compiled passes of the hand segmentation (:mod:`him.depth.segment`), with numba.

Each kernel gives the bits of the numpy and OpenCV code it replaces, and :mod:`him.depth._segment_fast`
checks that on probe images of each frame size before using it (where a platform's BLAS or OpenCV
rounds otherwise, the numpy path runs):

* :func:`skin_u8`: Eq. 16 as numpy's ``rgb @ M.T + offset`` evaluates it (a fused multiply-add chain
  per component, as the BLAS kernel does), then the skin test, as 0/255 for the median filter.
* :func:`kth_smallest`: an order statistic of the selected pixels (``np.partition``), and
  :func:`median_of` with ``np.median``'s float32 mean of the two middle values; :func:`near_mask`:
  Eq. 17's mask from the order statistic, with the skin, in one call.
* :func:`largest_component`: 8-connected labelling in raster order (a component is numbered by its
  first pixel, as ``cv2.connectedComponentsWithStats`` numbers them) and the largest one, ties to the
  first.
* :func:`ring_background`: the count of the ring around the mask and of the background in it
  (:func:`him.depth.plausibility.hand_like_reason`), in one pass over OpenCV's two dilations.
* :func:`palm_start` and :func:`palm_circle`: the template pixel nearest the mask's centroid, then
  the hill climb on the exact Euclidean distance to the nearest non-hand pixel, evaluated only where
  the climb looks (``cv2.distanceTransform(DIST_L2, DIST_MASK_PRECISE)`` over the frame is exact,
  ``sqrt`` of an integer squared distance in float32), in the hand's bounding box; :func:`palm_fit`
  runs the Gaussian density, both and the bounding box in one call.

The Gaussian density and the median filter of the skin mask are in :mod:`him.depth._mask_kernels`.
"""

from __future__ import annotations

import numpy as np

from him.depth import _mask_kernels as mk
from him.depth._numba import fma64

__all__ = [
    "kth_smallest",
    "largest_component",
    "median_of",
    "near_mask",
    "palm_circle",
    "palm_fit",
    "palm_start",
    "ring_background",
    "skin_u8",
    "ycbcr_values",
]


def ycbcr_values(rgb: np.ndarray, m: np.ndarray, off: np.ndarray, out: np.ndarray) -> None:
    """(H, W, 3) uint8 → (H, W, 3) float64 (Y, Cb, Cr) of Eq. 16, as ``rgb @ m.T + off``."""
    h, w = rgb.shape[:2]
    for y in range(h):
        for x in range(w):
            a0, a1, a2 = np.float64(rgb[y, x, 0]), np.float64(rgb[y, x, 1]), np.float64(rgb[y, x, 2])
            for c in range(3):
                out[y, x, c] = fma64(a2, m[c, 2], fma64(a1, m[c, 1], a0 * m[c, 0])) + off[c]


def skin_u8(
    r: np.ndarray,
    g: np.ndarray,
    b: np.ndarray,
    m: np.ndarray,
    off: np.ndarray,
    lim: np.ndarray,
    out: np.ndarray,
) -> None:
    """255 where the pixel is skin (Cr and Cb in range, chroma² at least ``lim[4]``), else 0.

    Args:
        r, g, b: (H, W) uint8 colour planes (contiguous rows: the compiler vectorises the loop).
        m, off: the (3, 3) matrix and (3,) offset of Eq. 16.
        lim: (5,) float64: Cr low, Cr high, Cb low, Cb high, smallest squared chroma.
        out: (H, W) uint8, filled.
    """
    h, w = out.shape
    m10, m11, m12, m20, m21, m22 = m[1, 0], m[1, 1], m[1, 2], m[2, 0], m[2, 1], m[2, 2]
    for y in range(h):
        rr, gg, bb, o = r[y], g[y], b[y], out[y]
        for x in range(w):
            a0, a1, a2 = np.float64(rr[x]), np.float64(gg[x]), np.float64(bb[x])
            cb = fma64(a2, m12, fma64(a1, m11, a0 * m10)) + off[1]
            cr = fma64(a2, m22, fma64(a1, m21, a0 * m20)) + off[2]
            d1, d2 = cb - 128.0, cr - 128.0
            ok = (cr >= lim[0]) & (cr <= lim[1]) & (cb >= lim[2]) & (cb <= lim[3])  # no branches
            o[x] = np.uint8(255) * (ok & (d1 * d1 + d2 * d2 >= lim[4]))


def kth_smallest(z: np.ndarray, sel: np.ndarray, use_sel: bool, k: int, buf: np.ndarray) -> np.float32:
    """The ``min(k, n − 1)``-th smallest (from 0) of the ``n`` pixels of ``z`` with ``z > 0`` (and ``sel``
    when ``use_sel``); −1 when there is none. ``buf``: (H·W,) float32 scratch.

    For ``k < 64`` the ``k + 1`` smallest are kept sorted while scanning (one comparison for most
    pixels); otherwise ``np.partition``. Either gives the order statistic, the same value.
    """
    h, w = z.shape
    n = 0
    if k < 64:
        top = k + 1
        for y in range(h):
            for x in range(w):
                v = z[y, x]
                if v > 0 and (not use_sel or sel[y, x]):
                    if n < top:
                        i = n
                        n += 1
                    elif v < buf[top - 1]:
                        i = top - 1
                    else:
                        continue
                    while i > 0 and buf[i - 1] > v:
                        buf[i] = buf[i - 1]
                        i -= 1
                    buf[i] = v
        if n == 0:
            return np.float32(-1.0)
        return buf[min(k, n - 1)]
    for y in range(h):
        for x in range(w):
            if z[y, x] > 0 and (not use_sel or sel[y, x]):
                buf[n] = z[y, x]
                n += 1
    if n == 0:
        return np.float32(-1.0)
    k = min(k, n - 1)
    return np.partition(buf[:n], k)[k]


def median_of(z: np.ndarray, mask: np.ndarray, buf: np.ndarray) -> np.float32:
    """``np.median(z[mask & (z > 0)])`` for float32 ``z`` (−1 when empty); ``buf``: (H·W,) scratch."""
    h, w = z.shape
    n = 0
    for y in range(h):
        for x in range(w):
            if mask[y, x] and z[y, x] > 0:
                buf[n] = z[y, x]
                n += 1
    if n == 0:
        return np.float32(-1.0)
    part = np.partition(buf[:n], n // 2)
    hi = part[n // 2]
    if n % 2:
        return hi
    lo = part[0]
    for i in range(1, n // 2):
        lo = max(lo, part[i])
    return np.float32(lo + hi) / np.float32(2.0)


def largest_component(m: np.ndarray, labels: np.ndarray, parent: np.ndarray, out: np.ndarray) -> int:
    """The largest 8-connected component of ``m`` (nonzero pixels) into ``out`` (bool); its area.

    Ties go to the component whose first pixel comes first in raster order. ``labels``: (H, W) int32
    scratch; ``parent``: (H·W + 1,) int32 scratch.
    """
    h, w = m.shape
    nxt = 1
    for y in range(h):
        for x in range(w):
            if not m[y, x]:
                labels[y, x] = 0
                continue
            best = 0
            for dy, dx in ((-1, -1), (-1, 0), (-1, 1), (0, -1)):
                yy, xx = y + dy, x + dx
                if 0 <= yy and 0 <= xx < w and labels[yy, xx]:
                    r = labels[yy, xx]
                    while parent[r] != r:
                        r = parent[r]
                    if best == 0:
                        best = r
                    elif r != best:  # merge under the smaller (older) label
                        if r < best:
                            parent[best] = r
                            best = r
                        else:
                            parent[r] = best
            if best == 0:
                parent[nxt] = nxt
                best = nxt
                nxt += 1
            labels[y, x] = best
    area = np.zeros(nxt, np.int64)
    for y in range(h):
        for x in range(w):
            r = labels[y, x]
            if r:
                while parent[r] != r:
                    r = parent[r]
                labels[y, x] = r
                area[r] += 1
    top = 0
    for r in range(1, nxt):
        if area[r] > area[top]:
            top = r
    for y in range(h):
        for x in range(w):
            out[y, x] = top != 0 and labels[y, x] == top
    return area[top] if top else 0


def ring_background(
    ring: np.ndarray,
    hand: np.ndarray,
    near: np.ndarray,
    z: np.ndarray,
    skin: np.ndarray,
    use_skin: bool,
    step: np.float32,
) -> tuple[int, int]:
    """Pixels of the ring (``ring`` nonzero and not ``hand``) and the background among them: no reading,
    at least ``step`` behind ``near`` (float32 sum), or (with ``use_skin``) not skin."""
    h, w = z.shape
    n_ring = 0
    n_bg = 0
    for y in range(h):
        for x in range(w):
            if ring[y, x] and not hand[y, x]:
                n_ring += 1
                zz = z[y, x]
                if zz == 0 or zz >= near[y, x] + step or (use_skin and not skin[y, x]):
                    n_bg += 1
    return n_ring, n_bg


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


def near_mask(
    z: np.ndarray, sel: np.ndarray, use_sel: bool, k: int, t: float, buf: np.ndarray, out: np.ndarray
) -> np.float32:
    """Eq. 17: ``V`` = :func:`kth_smallest`, then ``out`` = 1 where ``0 < z < float32(V + t)`` (and ``sel``
    when ``use_sel``), else 0; returns ``V`` (−1 when no pixel qualifies, ``out`` then untouched).

    Args:
        z: (H, W) float32 depth, metres; sel: (H, W) bool (or any array without ``use_sel``).
        k, buf: as :func:`kth_smallest`; t: ``T`` in metres.
        out: (H, W) uint8.
    """
    v = kth_smallest(z, sel, use_sel, k, buf)
    if v < 0:
        return v
    lim = np.float32(np.float64(v) + t)
    h, w = z.shape
    for y in range(h):
        for x in range(w):
            zz = z[y, x]
            out[y, x] = (zz > 0) & (zz < lim) & (not use_sel or sel[y, x])
    return v
