"""Compiled filters of binary masks for the hand segmentation (:mod:`him.depth.hand_mask`), with numba.

Each kernel gives the bits of the OpenCV call it replaces, and :mod:`him.depth._segment_fast` checks
that on probe images before using it:

* :func:`binary_median`: ``cv2.medianBlur`` of a 0/255 image (``BORDER_REPLICATE``): the median of a
  ``k × k`` window of two values is the larger one when at least ``(k² + 1) / 2`` of its pixels hold it.
  The window counts are running sums down the columns, then along the rows.
* :func:`gaussian_density`: ``cv2.GaussianBlur`` of the binary mask with a float32 kernel of at
  least 7 taps and zero borders, on the mask's rows and columns only. OpenCV's separable filter adds
  the row taps in order (for 0/1 pixels a sum of taps, read from a table of running sums when the
  window holds one run of the mask) and the column taps as symmetric pairs with a fused multiply-add
  on its vector lanes, and without one on the last ``W mod lanes`` columns. A row's taps are added
  only where they meet its hand pixels, and (``hand_only``) the density is evaluated only from the
  first to the last hand pixel of each row: the other terms are zeros, which change no sum.
* :func:`binary_morph` and :func:`open_close`: ``cv2.dilate``, ``cv2.erode`` and ``cv2.morphologyEx``
  (opening, then closing) by an elliptical element, exact maxima and minima of its windows.
"""

from __future__ import annotations

import numpy as np

from him.depth._numba import fma32

__all__ = ["binary_median", "binary_morph", "gaussian_density", "open_close"]


def binary_median(m: np.ndarray, k: int, cols: np.ndarray, run: np.ndarray, out: np.ndarray) -> None:
    """``out[y, x]``: whether at least half of the ``k × k`` window of ``m`` around ``(y, x)`` is nonzero
    (more than ``k² // 2`` pixels), the frame's edge pixels repeated outside it.

    Args:
        m: (H, W) uint8 image of 0 and one other value.
        k: odd window side, at least 1.
        cols: (W + k − 1,) int32 scratch: the column counts of the current row, edges repeated.
        run: (W + k,) int32 scratch, ``run[0] = 0``: their running sums.
        out: (H, W) bool, filled.
    """
    h, w = m.shape
    r = k // 2
    need = k * k // 2 + 1
    run[0] = 0
    for x in range(w):
        c = 0
        for dy in range(-r, r + 1):
            c += m[min(max(dy, 0), h - 1), x] != 0
        cols[x + r] = c
    for y in range(h):
        if y > 0:  # the window moves down a row: one row leaves it, one enters
            top, bottom = m[max(y - 1 - r, 0)], m[min(y + r, h - 1)]
            for x in range(w):
                cols[x + r] += np.int32(bottom[x] != 0) - np.int32(top[x] != 0)
        for x in range(r):
            cols[x] = cols[r]
            cols[w + r + x] = cols[w + r - 1]
        s = np.int32(0)
        for x in range(w + k - 1):  # running sums of the column counts
            s += cols[x]
            run[x + 1] = s
        o = out[y]
        for x in range(w):
            o[x] = run[x + k] - run[x] >= need


def gaussian_density(
    hand: np.ndarray,
    k: np.ndarray,
    vec_end: int,
    box: np.ndarray,
    sums: np.ndarray,
    rows: np.ndarray,
    line: np.ndarray,
    out: np.ndarray,
    hand_only: bool,
) -> None:
    """``cv2.GaussianBlur(hand, ksize, σ, BORDER_CONSTANT)`` on the rows and columns of ``box``.

    Args:
        hand: (H, W) uint8 binary mask.
        k: (K,) float32 Gaussian kernel, K odd and at least 7.
        vec_end: columns below it get OpenCV's vector arithmetic (fused multiply-add), the rest its
            scalar tail.
        box: (4,) int64 ``y0, y1, x0, x1`` (inclusive): where the density is needed.
        sums: (K, K) float32 scratch for the running sums of the taps (upper triangle filled here).
        rows: (H + K − 1, W) float32 scratch, the row pass (K // 2 zero rows above and below).
        line: (W + K − 1,) float32 scratch, zero at both ends: a mask row with K // 2 zeros each side.
        out: (H, W) float32, the density inside ``box`` (not written elsewhere).
        hand_only: only from the first to the last hand pixel of each row (the rest not written).
    """
    h, w = hand.shape
    ks = k.size
    r = ks // 2
    y0, y1, x0, x1 = box[0], box[1], box[2], box[3]
    for i0 in range(ks):
        s = np.float32(0.0)
        for i1 in range(i0, ks):
            s += k[i1]
            sums[i0, i1] = s
    for y in range(max(y0 - r, 0), min(y1 + r, h - 1) + 1):
        dst = rows[y + r]
        # The row's runs: with one, each window reads its running sum from the table.
        n_runs = 0
        first = -1
        a = -1
        b = -1
        for x in range(w):
            line[x + r] = np.float32(1.0) if hand[y, x] else np.float32(0.0)
            if hand[y, x]:
                if x == 0 or not hand[y, x - 1]:
                    n_runs += 1
                    a = x
                    first = x if n_runs == 1 else first
                b = x
        if n_runs <= 1:
            for x in range(x0, x1 + 1):
                i0 = max(a - x + r, 0)
                i1 = min(b - x + r, ks - 1)
                dst[x] = sums[i0, i1] if n_runs == 1 and i0 <= i1 else np.float32(0.0)
        else:  # the taps in order, where they meet the row's hand: adding f·0 = 0 changes no sum
            d = dst[x0 : x1 + 1]
            for x in range(d.size):
                d[x] = 0.0
            for i in range(ks):
                lo, hi = max(x0, first - i + r), min(x1, b - i + r)
                f = k[i]
                d = dst[lo : hi + 1]
                src = line[lo + i : hi + 1 + i]
                for x in range(d.size):
                    d[x] = d[x] + f * src[x]
    for y in range(y0 - r, y0):
        if y < 0:
            for x in range(x0, x1 + 1):
                rows[y + r, x] = 0.0
    for y in range(y1 + 1, y1 + r + 1):
        if y >= h:
            for x in range(x0, x1 + 1):
                rows[y + r, x] = 0.0
    c0 = k[r]
    for y in range(y0, y1 + 1):
        a = x0
        b = x1 + 1
        if hand_only:  # from the row's first hand pixel to its last: [a, b)
            while a <= x1 and not hand[y, a]:
                a += 1
            while b > a and not hand[y, b - 1]:
                b -= 1
        if a < b:
            xa, xb = max(min(b, vec_end), a), max(a, vec_end)
            o = out[y, a:b]  # views from 0: the compiler vectorises loops over them
            c = rows[y + r, a:b]
            for x in range(o.size):
                o[x] = c0 * c[x]
            ov, ot = out[y, a:xa], out[y, xb:b]
            for i in range(1, r + 1):
                f = k[r + i]
                lo, hi = rows[y + r - i, a:xa], rows[y + r + i, a:xa]
                for x in range(ov.size):
                    ov[x] = fma32(hi[x] + lo[x], f, ov[x])
            for i in range(1, r + 1):
                f = k[r + i]
                lo, hi = rows[y + r - i, xb:b], rows[y + r + i, xb:b]
                for x in range(ot.size):
                    ot[x] = ot[x] + f * (hi[x] + lo[x])


def binary_morph(
    src: np.ndarray,
    widths: np.ndarray,
    row_width: np.ndarray,
    dilate: bool,
    fill: float,
    pad: np.ndarray,
    hb: np.ndarray,
    out: np.ndarray,
) -> None:
    """``cv2.dilate`` (or ``cv2.erode``) of a 0/1 uint8 image, or ``cv2.dilate`` of a float32 image >= 0,
    by a structuring element whose rows are centred runs (``cv2.MORPH_ELLIPSE``, ``MORPH_RECT``, …).

    OpenCV's default border leaves a dilation and an erosion unchanged by the outside of the frame; here
    the outside holds ``fill``: 0 for a dilation of an image >= 0 (every window holds its centre, which is
    in the frame), 1 for an erosion of a 0/1 image. The maximum (minimum) of each window is exact: the
    maximum over each run along the rows (once per distinct run width), then over the element's rows.

    Args:
        src: (H, W) uint8 0/1 or float32 >= 0 image.
        widths: (n,) int64 distinct half-widths of the element's rows.
        row_width: (K,) int64, K odd: the index into ``widths`` of each element row, −1 for an empty row.
        dilate: dilation (True) or erosion (False); fill: the outside value (see above).
        pad: (H + K − 1, W + 2 max(widths)) scratch of ``src``'s dtype.
        hb: (n, H + K − 1, W) scratch of ``src``'s dtype: the row pass.
        out: (H, W) of ``src``'s dtype, filled (may not be ``src``).
    """
    h, w = src.shape
    r = row_width.size // 2
    ra = 0
    for i in range(widths.size):
        ra = max(ra, widths[i])
    for y in range(pad.shape[0]):
        pr = pad[y]
        for x in range(pad.shape[1]):
            pr[x] = fill
    for y in range(h):
        pr = pad[y + r, ra : ra + w]
        s = src[y]
        for x in range(w):
            pr[x] = s[x]
    for i in range(widths.size):
        a = widths[i]
        for y in range(pad.shape[0]):
            o = hb[i, y]
            c = pad[y, ra : ra + w]
            for x in range(w):
                o[x] = c[x]
            for d in range(1, a + 1):
                lo, hi = pad[y, ra - d : ra - d + w], pad[y, ra + d : ra + d + w]
                if dilate:  # selects rather than max(): the compiler vectorises them
                    for x in range(w):
                        e = lo[x] if lo[x] > hi[x] else hi[x]
                        o[x] = o[x] if o[x] > e else e
                else:
                    for x in range(w):
                        e = lo[x] if lo[x] < hi[x] else hi[x]
                        o[x] = o[x] if o[x] < e else e
    for y in range(h):
        o = out[y]
        first = True
        for i in range(row_width.size):
            j = row_width[i]
            if j < 0:
                continue
            s = hb[j, y + i]
            if first:
                for x in range(w):
                    o[x] = s[x]
                first = False
            elif dilate:
                for x in range(w):
                    o[x] = o[x] if o[x] > s[x] else s[x]
            else:
                for x in range(w):
                    o[x] = o[x] if o[x] < s[x] else s[x]
        if first:
            for x in range(w):
                o[x] = fill


def open_close(m: np.ndarray, widths: np.ndarray, row_width: np.ndarray) -> None:
    """``cv2.morphologyEx`` opening, then closing, of the 0/1 uint8 mask ``m`` in place (see
    :func:`binary_morph` for the element: ``widths``, ``row_width``)."""
    h, w = m.shape
    k = row_width.size
    ra = 0
    for i in range(widths.size):
        ra = max(ra, widths[i])
    pad = np.empty((h + k - 1, w + 2 * ra), np.uint8)
    hb = np.empty((widths.size, h + k - 1, w), np.uint8)
    tmp = np.empty((h, w), np.uint8)
    binary_morph(m, widths, row_width, False, 1.0, pad, hb, tmp)
    binary_morph(tmp, widths, row_width, True, 0.0, pad, hb, m)
    binary_morph(m, widths, row_width, True, 0.0, pad, hb, tmp)
    binary_morph(tmp, widths, row_width, False, 1.0, pad, hb, m)
