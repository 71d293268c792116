"""Compiled passes of the hand segmentation fused into single calls (:mod:`him.depth.segment`), with
numba, called by :mod:`him.depth._segment_fast`; each gives the bits of the step-by-step kernels of
:mod:`him.depth._segment_kernels` and :mod:`him.depth._mask_kernels` (and so of numpy and OpenCV).

* :func:`median_select`: ``np.median`` of the hand's readings (its float32 mean of the two middle
  values) by a radix selection on the float32 bits (:func:`kth_of`).
* :func:`segment_mask`: the skin test, its median, Eq. 17, the opening and closing, the largest
  component and its median depth in one call.
* :func:`ring_counts_se`: the count of the ring around the mask and of the background in it
  (:func:`him.depth.plausibility.hand_like_reason`) with OpenCV's two dilations, in the hand's
  bounding box.

Kernels named below without a module (``skin_u8``, ``near_mask``) are :mod:`him.depth._segment_kernels`'s.
"""

from __future__ import annotations

import numpy as np

from him.depth import _mask_kernels as mk
from him.depth import _segment_kernels as sk

__all__ = ["kth_of", "median_select", "ring_counts_se", "segment_mask"]


def kth_of(vals: np.ndarray, n: int, k: int, bits: np.ndarray) -> np.float32:
    """The ``k``-th smallest (from 0) of the ``n`` positive finite float32 ``vals[:n]``, exactly: a radix
    selection on their bits (which order positive floats as their values), 11 + 11 + 10 bits.

    ``bits``: (n,) uint32 scratch. ``vals`` is left unchanged.
    """
    src = vals[:n].view(np.uint32)
    count = np.zeros(2048, np.int64)
    m = n
    prefix = np.uint32(0)
    for shift, width in ((21, 11), (10, 11), (0, 10)):
        mask = np.uint32((1 << width) - 1)
        count[:] = 0
        nb = 0
        if shift == 21:
            for i in range(m):
                count[(src[i] >> np.uint32(shift)) & mask] += 1
        else:
            for i in range(m):
                count[(bits[i] >> np.uint32(shift)) & mask] += 1
        b = 0
        while count[b] <= k:
            k -= count[b]
            b += 1
        prefix = prefix | (np.uint32(b) << np.uint32(shift))
        if shift == 0:
            break
        if shift == 21:
            for i in range(m):
                if src[i] >> np.uint32(shift) == prefix >> np.uint32(shift):
                    bits[nb] = src[i]
                    nb += 1
        else:
            for i in range(m):
                if bits[i] >> np.uint32(shift) == prefix >> np.uint32(shift):
                    bits[nb] = bits[i]
                    nb += 1
        m = nb
    out = np.empty(1, np.uint32)
    out[0] = prefix
    return out.view(np.float32)[0]


def median_select(z: np.ndarray, mask: np.ndarray, buf: np.ndarray) -> np.float32:
    """``np.median(z[mask & (z > 0)])`` for float32 ``z`` (−1 when empty), by :func:`kth_of` (the same
    order statistics, so the same bits); ``buf``: (H·W,) scratch."""
    h, w = z.shape
    n = 0
    for y in range(h):
        for x in range(w):
            if mask[y, x] and z[y, x] > 0:
                buf[n] = z[y, x]
                n += 1
    if n == 0:
        return np.float32(-1.0)
    hi = kth_of(buf, n, n // 2, np.empty(n, np.uint32))
    if n % 2:
        return hi
    below = 0
    lo = np.float32(0.0)
    for i in range(n):
        if buf[i] < hi:
            below += 1
            lo = max(lo, buf[i])
    if below <= n // 2 - 1:
        lo = hi  # the value below the middle is the middle one
    return np.float32(lo + hi) / np.float32(2.0)


def segment_mask(
    z: np.ndarray,
    r: np.ndarray,
    g: np.ndarray,
    b: np.ndarray,
    use_rgb: bool,
    m: np.ndarray,
    off: np.ndarray,
    lim: np.ndarray,
    k_median: int,
    near_k: int,
    t: float,
    widths: np.ndarray,
    row_width: np.ndarray,
    min_area: int,
    skin: np.ndarray,
    hand: np.ndarray,
) -> tuple[int, np.float32, int, np.float32]:
    """The mask steps of :func:`him.depth.segment.segment_hand` in one call: the skin test and its median
    filter (:func:`skin_u8`, :func:`~him.depth._mask_kernels.binary_median`), Eq. 17 (:func:`near_mask`),
    the opening and closing (:func:`~him.depth._mask_kernels.open_close`), the largest component and the
    median depth of the hand (:func:`median_select`).

    Args:
        z: (H, W) float32 depth, metres, 0 = no reading.
        r, g, b: (H, W) uint8 colour planes (any arrays without ``use_rgb``); m, off, lim: as
            :func:`skin_u8`; k_median: the median's window side (1: none).
        near_k, t: as :func:`near_mask`.
        widths, row_width: the opening's element as :func:`~him.depth._mask_kernels.binary_morph`
            (``widths`` empty: no opening and closing).
        min_area: the smallest hand, pixels: below it the median depth is not taken.
        skin: (H, W) bool, filled with the skin mask when ``use_rgb``; hand: (H, W) bool, filled.

    Returns:
        ``(code, V, area, z_hand)``: code 0 (a mask), 1 (no valid depth), 2 (no skin with a valid
        depth) or 3 (a hand smaller than ``min_area``); ``V`` of Eq. 17 (−1 when none); the hand's area;
        its median depth (−1 when not taken or without a reading).
    """
    h, w = z.shape
    if use_rgb:
        m255 = np.empty((h, w), np.uint8)
        sk.skin_u8(r, g, b, m, off, lim, m255)
        if k_median > 1:
            mk.binary_median(
                m255, k_median, np.empty(w + k_median - 1, np.int32), np.empty(w + k_median, np.int32), skin
            )
        else:
            for y in range(h):
                for x in range(w):
                    skin[y, x] = m255[y, x] != 0
    any_valid = False
    any_skin = False
    for y in range(h):
        for x in range(w):
            if z[y, x] > 0:
                any_valid = True
                if not use_rgb or skin[y, x]:
                    any_skin = True
                    break
        if any_skin:
            break
    if not any_valid:
        return 1, np.float32(-1.0), 0, np.float32(-1.0)
    if not any_skin:
        return 2, np.float32(-1.0), 0, np.float32(-1.0)
    near = np.zeros((h, w), np.uint8)
    buf = np.empty(h * w, np.float32)
    v = sk.near_mask(z, skin, use_rgb, near_k, t, buf, near)
    if widths.size:
        # Each pass grows the mask by at most a half-size: the result is 0 outside the box of the mask
        # grown by three, and there the pixels within a half-size of the window's edge are 0 at each
        # erosion, which its border of 1s then cannot change.
        y0, y1, x0, x1 = _window(near, 3 * (row_width.size // 2))
        if y1 > y0:
            sub = np.ascontiguousarray(near[y0:y1, x0:x1])
            mk.open_close(sub, widths, row_width)
            near[y0:y1, x0:x1] = sub
    area = sk.largest_component_runs(near, hand)
    if area < min_area:
        return 3, v, area, np.float32(-1.0)
    return 0, v, area, median_select(z, hand, buf)


def _window(m: np.ndarray, margin: int) -> tuple[int, int, int, int]:
    """``y0, y1, x0, x1`` (exclusive ends): the bounding box of the nonzero pixels of ``m`` grown by
    ``margin`` and clipped to the frame; ``(0, 0, 0, 0)`` when there is none."""
    h, w = m.shape
    y0, y1, x0, x1 = h, -1, w, -1
    for y in range(h):
        row = m[y]
        n = 0
        for x in range(w):  # a count first (vectorised): most rows of a crop are empty or short
            n += row[x] != 0
        if n == 0:
            continue
        y0, y1 = min(y0, y), y
        a = 0
        while not row[a]:
            a += 1
        b = w - 1
        while not row[b]:
            b -= 1
        x0, x1 = min(x0, a), max(x1, b)
    if y1 < 0:
        return 0, 0, 0, 0
    return max(y0 - margin, 0), min(y1 + margin + 1, h), max(x0 - margin, 0), min(x1 + margin + 1, w)


def ring_counts_se(
    hand: np.ndarray,
    z: np.ndarray,
    skin: np.ndarray,
    use_skin: bool,
    widths: np.ndarray,
    row_width: np.ndarray,
    step: np.float32,
) -> tuple[int, int]:
    """Pixels of the ring (the hand's dilation, not the hand) and the background among them (no reading,
    at least ``step`` behind the dilated depth of the hand, a float32 sum, or with ``use_skin`` not
    skin), with the two dilations (of the hand, of the depth on the hand) by the element ``widths``,
    ``row_width`` (:func:`~him.depth._mask_kernels.binary_morph`) in one call; the depth's only where
    the ring is.

    Only the hand's bounding box grown by the element's half-size is filtered: the ring lies in it, and
    outside it both images are 0, as the dilations' border is.
    """
    k = row_width.size
    ra = k // 2
    for i in range(widths.size):
        ra = max(ra, widths[i])
    y0, y1, x0, x1 = _window(hand, ra)
    h, w = y1 - y0, x1 - x0
    if h == 0:
        return 0, 0
    hand_u8 = np.empty((h, w), np.uint8)
    for y in range(h):
        for x in range(w):
            hand_u8[y, x] = hand[y0 + y, x0 + x]
    ring = np.empty((h, w), np.uint8)
    mk.binary_morph(
        hand_u8,
        widths,
        row_width,
        True,
        0.0,
        np.empty((h + k - 1, w + 2 * ra), np.uint8),
        np.empty((widths.size, h + k - 1, w), np.uint8),
        ring,
    )
    # The dilation of the depth on the hand at the ring's pixels only (the largest z · hand, a float32
    # product, 0 off the hand, of the element's window, the frame's outside left out), and the counts.
    r = k // 2
    n_ring = 0
    n_bg = 0
    for y in range(h):
        for x in range(w):
            if ring[y, x] and not hand_u8[y, x]:
                near = np.float32(0.0)
                for i in range(k):
                    j = row_width[i]
                    yy = y + i - r
                    if j < 0 or yy < 0 or yy >= h:
                        continue
                    a = widths[j]
                    for xx in range(max(x - a, 0), min(x + a, w - 1) + 1):
                        if hand_u8[yy, xx]:
                            near = max(near, z[y0 + yy, x0 + xx] * np.float32(1.0))
                n_ring += 1
                zz = z[y0 + y, x0 + x]
                if zz == 0 or zz >= near + step or (use_skin and not skin[y0 + y, x0 + x]):
                    n_bg += 1
    return n_ring, n_bg
