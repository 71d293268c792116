"""Compiled passes of the hand segmentation (:mod:`him.depth.segment`), with numba.

Each kernel gives the bits of the numpy and OpenCV code it replaces, and :mod:`him.depth._segment_fast`
checks that on probe images of each frame size before using it (where a platform's BLAS or OpenCV
rounds otherwise, the numpy path runs):

* :func:`skin_u8`: Eq. 16 as numpy's ``rgb @ M.T + offset`` evaluates it (a fused multiply-add chain
  per component, as the BLAS kernel does), then the skin test, as 0/255 for the median filter.
* :func:`kth_smallest`: an order statistic of the selected pixels (``np.partition``); :func:`near_mask`:
  Eq. 17's mask from the order statistic, with the skin, in one call.
* :func:`largest_component`: 8-connected labelling in raster order (a component is numbered by its
  first pixel, as ``cv2.connectedComponentsWithStats`` numbers them) and the largest one, ties to the
  first; :func:`largest_component_runs` the same on the runs of the rows (a union-find of a few
  hundred runs rather than of every pixel).

The passes fused into one call are in :mod:`him.depth._segment_fused_kernels`, the palm circle's
kernels in :mod:`him.depth._palm_kernels`, the Gaussian density and the median filter of the skin
mask in :mod:`him.depth._mask_kernels`.
"""

from __future__ import annotations

import numpy as np

from him.depth._numba import fma64

__all__ = [
    "kth_smallest",
    "largest_component",
    "largest_component_runs",
    "near_mask",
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


def _root(parent: np.ndarray, i: int) -> int:
    """The root of ``i`` in the union-find forest ``parent`` (halving the paths it walks)."""
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


def largest_component_runs(m: np.ndarray, out: np.ndarray) -> int:
    """:func:`largest_component` on the runs of the rows rather than on the pixels: the same component,
    ties to the one whose first pixel comes first in raster order (the run numbered first).

    Args:
        m: (H, W) image, nonzero pixels the mask.
        out: (H, W) bool, filled.

    Returns:
        The component's area in pixels (0 for an empty mask).
    """
    h, w = m.shape
    cap = h * ((w + 1) // 2)
    ra = np.empty(cap, np.int64)
    rb = np.empty(cap, np.int64)
    ry = np.empty(cap, np.int64)
    parent = np.empty(cap, np.int64)
    n = 0
    prev_lo = 0
    prev_hi = 0
    for y in range(h):
        row = m[y]
        cur_lo = n
        q0 = prev_lo
        x = 0
        while x < w:
            if not row[x]:
                x += 1
                continue
            a = x
            while x < w and row[x]:
                x += 1
            b = x - 1
            ra[n], rb[n], ry[n], parent[n] = a, b, y, n
            while q0 < prev_hi and rb[q0] < a - 1:  # runs of the row above that end too far left
                q0 += 1
            q = q0
            while q < prev_hi and ra[q] <= b + 1:  # 8-connected: the runs overlap or touch diagonally
                r1, r2 = _root(parent, n), _root(parent, q)
                if r1 != r2:  # merge under the smaller (earlier) run
                    parent[max(r1, r2)] = min(r1, r2)
                q += 1
            n += 1
        prev_lo, prev_hi = cur_lo, n
    for y in range(h):
        for x in range(w):
            out[y, x] = False
    if n == 0:
        return 0
    area = np.zeros(n, np.int64)
    for i in range(n):
        area[_root(parent, i)] += rb[i] - ra[i] + 1
    top = 0
    for i in range(1, n):
        if area[i] > area[top]:
            top = i
    for i in range(n):
        if _root(parent, i) == top:
            for x in range(ra[i], rb[i] + 1):
                out[ry[i], x] = True
    return area[top]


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
