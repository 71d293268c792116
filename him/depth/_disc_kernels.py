"""Compiled disc sums of the curvature features (:mod:`him.depth.curvature`), with numba.

The disc sums are exact: every normalised disc weight (a float32) is a whole multiple of
``2^-FIXED_BITS`` (:data:`FIXED_BITS` = 61; the smallest weight of a disc of at most 512 px has its last
bit at ``2^-57``), so the weights are summed as int64 integers, without rounding, and only the total is
rounded, once, to float32. Any order of the additions gives the same bits: the row decomposition here and
the numpy path of :mod:`him.depth.disc_sums` agree exactly.

:func:`disc_tables` builds, per radius, the disc kernel of :mod:`him.depth.disc_sums`
(float32 coverage normalised by its float32 sum; numpy's pairwise summation is reproduced, and
:mod:`him.depth.disc_sums` checks the result against numpy before using it) and, per kernel row, the
cumulative sums of its fixed-point weights along the row. :func:`disc_sums_table` then sums a disc over a
binary mask row by row: along a row the mask is a few runs, and a run ``[a, b]`` weighs
``C[b] − C[a − 1]``, read for 16 radii at once (the radii are the table's last axis, added as int64
vectors by :func:`him.depth._numba.add_lanes`). The runs come from :func:`row_transitions`, the next
change of the mask along each row. A disc's rows ``dy`` and ``−dy`` are the same, so the table keeps
``dy >= 0`` (half the memory, which the sums mostly wait on); two centres one row apart are summed in
one walk down their rows; a stretch of rows whose window ends inside the mask adds its row totals as one
difference of their running sums. About 0.6 ms for the 15 paper radii at the ~1500 bilinear corners of
a hand contour in a 200 × 200 crop, against 4 ms for summing each disc's interior runs and rim pixels.

The steps around the disc sums, from the contour to the histogram, are in
:mod:`him.depth._contour_kernels`.
"""

from __future__ import annotations

import numpy as np

from him.depth._numba import LANES, add_lanes

__all__ = [
    "FIXED_BITS",
    "disc_fractions",
    "disc_sums_table",
    "disc_tables",
    "edge_counts",
    "pairwise_sum32",
    "row_transitions",
]

FIXED_BITS = 61
"""Disc weights are summed as integers in units of ``2^-FIXED_BITS``."""
_SCALE = float(2**FIXED_BITS)
_INV_SCALE = np.float32(2.0**-FIXED_BITS)


def pairwise_sum32(a: np.ndarray, n: int) -> np.float32:
    """numpy's float32 sum of ``a[:n]``: pairwise halving down to blocks of at most 128 values, each
    summed with 8 interleaved accumulators (written without recursion)."""
    lo_st = np.empty(64, np.int64)
    n_st = np.empty(64, np.int64)
    stage = np.empty(64, np.int64)
    vals = np.empty(64, np.float32)
    sp, vp = 1, 0
    lo_st[0], n_st[0], stage[0] = 0, n, 0
    while sp > 0:
        lo, k = lo_st[sp - 1], n_st[sp - 1]
        if k <= 128:
            sp -= 1
            if k < 8:
                res = np.float32(0.0)
                for i in range(k):
                    res += a[lo + i]
            else:
                r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
                r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
                i = 8
                while i < k - (k % 8):
                    r0 += a[lo + i]
                    r1 += a[lo + i + 1]
                    r2 += a[lo + i + 2]
                    r3 += a[lo + i + 3]
                    r4 += a[lo + i + 4]
                    r5 += a[lo + i + 5]
                    r6 += a[lo + i + 6]
                    r7 += a[lo + i + 7]
                    i += 8
                res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
                while i < k:
                    res += a[lo + i]
                    i += 1
            vals[vp] = res
            vp += 1
            continue
        half = k // 2
        half -= half % 8
        st = stage[sp - 1]
        if st == 0:  # the first half
            stage[sp - 1] = 1
            lo_st[sp], n_st[sp], stage[sp] = lo, half, 0
            sp += 1
        elif st == 1:  # the second half
            stage[sp - 1] = 2
            lo_st[sp], n_st[sp], stage[sp] = lo + half, k - half, 0
            sp += 1
        else:  # both done
            sp -= 1
            vals[vp - 2] = vals[vp - 2] + vals[vp - 1]
            vp -= 1
    return vals[0]


def disc_tables(radii: np.ndarray, grid: np.ndarray, table: np.ndarray, raw: np.ndarray) -> None:
    """Row-cumulative fixed-point disc weights: ``table[dy, j, u]`` = Σ of disc ``u``'s weights of row
    ``±dy`` at ``dx <= j − m − 1`` (``dy`` in ``[0, m]``, ``j`` in ``[0, 2m + 1]``), in units of
    ``2^-FIXED_BITS``. The rows ``dy`` and ``−dy`` of a disc are the same: one of them is kept.

    Args:
        radii: (U,) float64 disc radii in pixels, ``ceil(r + 0.5) <= m``.
        grid: (2m + 1, 2m + 1) float32 distances of the pixel centres to the centre pixel.
        table: (m + 1, 2m + 2, L) int64 with ``L >= U``, filled (lanes past U with 0).
        raw: ((2m + 1)²,) float32 scratch.
    """
    m = grid.shape[0] // 2
    table[:] = 0
    for u in range(radii.size):
        r = radii[u]
        n = int(np.ceil(r + 0.5))
        top = np.float32(r + 0.5)
        side = 2 * n + 1
        for i in range(side):
            for j in range(side):
                v = top - grid[m - n + i, m - n + j]
                raw[i * side + j] = np.float32(0.0) if v < 0 else (np.float32(1.0) if v > 1 else v)
        total = pairwise_sum32(raw, side * side)
        inner = np.int64(np.rint(np.float64(np.float32(1.0) / total) * _SCALE))
        for dy in range(n + 1):
            acc = np.int64(0)
            at = (dy + n) * side + n
            for j in range(m - n + 1, m + n + 2):  # the disc's columns; 0 before, the row's total after
                v = raw[at + j - 1 - m]
                if v == 1.0:
                    acc += inner
                elif v > 0.0:
                    acc += np.int64(np.rint(np.float64(v / total) * _SCALE))
                table[dy, j, u] = acc
            for j in range(m + n + 2, 2 * m + 2):
                table[dy, j, u] = acc


def row_transitions(mask: np.ndarray, nxt: np.ndarray) -> None:
    """``nxt[y, x]``: the first ``t >= max(x, 1)`` with ``mask[y, t] != mask[y, t − 1]``, else ``W``.

    Each stretch of a row between two changes is filled with the change that ends it (the compiler
    vectorises the fills; most rows of a padded window have none).

    Args:
        mask: (H, W) uint8 binary image.
        nxt: (H, W + 1) int32, filled.
    """
    h, w = mask.shape
    for y in range(h):
        row = mask[y]
        o = nxt[y]
        start = 1
        for x in range(1, w):
            if row[x] != row[x - 1]:
                for i in range(start, x + 1):
                    o[i] = x
                start = x + 1
        for i in range(start, w + 1):
            o[i] = w
        o[0] = o[1] if w > 1 else w


def edge_counts(mask: np.ndarray) -> tuple[int, int]:
    """The number of changes of ``mask`` (H, W) along its rows and along its columns."""
    h, w = mask.shape
    along_rows = 0
    along_cols = 0
    for y in range(h):
        for x in range(1, w):
            along_rows += mask[y, x] != mask[y, x - 1]
        if y > 0:
            for x in range(w):
                along_cols += mask[y, x] != mask[y - 1, x]
    return along_rows, along_cols


def disc_sums_table(
    mask: np.ndarray,
    nxt: np.ndarray,
    ys: np.ndarray,
    xs: np.ndarray,
    below: np.ndarray,
    table: np.ndarray,
    totals: np.ndarray,
    acc: np.ndarray,
    out: np.ndarray,
) -> None:
    """``out[u, j]``: the weighted sum of disc ``u`` over ``mask`` centred on ``(ys[j], xs[j])``, float32.

    Two centres one row apart read the same rows of the mask (but one): such a pair is summed in one walk
    down its rows, each run adding to both. Consecutive rows whose window ends inside the mask add their
    row totals at once, from their running sums ``totals``.

    Args:
        mask: (H, W) uint8 binary image; every disc lies inside it.
        nxt: (H, W + 1) int32 from :func:`row_transitions`.
        ys, xs: (n,) int64 disc centres.
        below: (n,) int64: the index of the centre one row below centre ``j`` summed with it, −1 for
            none, −2 for a centre summed with the one above it.
        table: (m + 1, 2m + 2, L) int64 from :func:`disc_tables`, L a multiple of ``LANES``.
        totals: (2m + 2, L) int64: ``totals[i]`` = Σ of the row totals ``table[|dy|, 2m + 1]`` of the rows
            ``dy < i − m``.
        acc: (2, LANES) int64 scratch.
        out: (U, n) float32 with ``U <= L``, filled.
    """
    m = table.shape[0] - 1
    width, n_lanes = table.shape[1], table.shape[2]
    flat = table.ravel()
    tot = totals.ravel()
    top, bottom = acc[0], acc[1]
    for g in range(0, out.shape[0], LANES):
        for j in range(ys.size):
            q = below[j]
            if q == -2:
                continue
            cy, cx = ys[j], xs[j]
            x0, x1 = cx - m, cx + m
            top[:] = 0
            bottom[:] = 0
            last = cy + m + 1 if q >= 0 else cy + m
            block = -1  # the first row of the current rows ending inside the mask
            for y in range(cy - m, last + 2):
                if y > last or not mask[y, x1]:
                    if block >= 0:  # rows block … y − 1 add their totals
                        a, b = max(block, cy - m), min(y - 1, cy + m)
                        if a <= b:
                            add_lanes(top, tot, (b - cy + m + 1) * n_lanes + g, False)
                            add_lanes(top, tot, (a - cy + m) * n_lanes + g, True)
                        a, b = max(block, cy - m + 1), min(y - 1, cy + m + 1)
                        if q >= 0 and a <= b:
                            add_lanes(bottom, tot, (b - cy + m) * n_lanes + g, False)
                            add_lanes(bottom, tot, (a - cy - 1 + m) * n_lanes + g, True)
                        block = -1
                    if y > last:
                        break
                elif block < 0:
                    block = y
                row_a = abs(y - cy) * width
                row_b = abs(y - cy - 1) * width
                in_a = y <= cy + m
                in_b = q >= 0 and y >= cy - m + 1
                t = nxt[y, x0 + 1]
                while t <= x1:
                    # A run starts at t (less the weights before it) or ended at t − 1.
                    start = mask[y, t] != 0
                    if in_a:
                        add_lanes(top, flat, (row_a + t - cx + m) * n_lanes + g, start)
                    if in_b:
                        add_lanes(bottom, flat, (row_b + t - cx + m) * n_lanes + g, start)
                    t = nxt[y, t + 1]
            for u in range(min(LANES, out.shape[0] - g)):
                out[g + u, j] = np.float32(top[u]) * _INV_SCALE
                if q >= 0:
                    out[g + u, q] = np.float32(bottom[u]) * _INV_SCALE


def disc_fractions(
    mask: np.ndarray,
    nxt: np.ndarray,
    iu: np.ndarray,
    iv: np.ndarray,
    weights: np.ndarray,
    table: np.ndarray,
    totals: np.ndarray,
    slot: np.ndarray,
    transposed: bool,
    out: np.ndarray,
) -> None:
    """Bilinear samples of the disc sums: ``out[u, j]`` = clip(Σ_q f_q · weights[q, j], 0, 1).

    The four corners of sample ``j`` are ``(iv, iu)``, ``(iv, iu + 1)``, ``(iv + 1, iu)`` and
    ``(iv + 1, iu + 1)`` with ``weights[0..3, j]``; a corner of weight 0 is not evaluated (its term is
    0), the others once each whatever the number of samples sharing them. The discs are symmetric and
    their sums exact, so they may be summed on the transposed image (``transposed``: ``mask`` is the
    image's transpose, whose rows cross fewer edges of the mask) with the same bits.

    Args:
        mask: (H, W) uint8 binary image, or its transpose; every disc lies inside it.
        nxt: from :func:`row_transitions` of ``mask``.
        iu, iv: (n,) int64 top-left corners; weights: (4, n) float64.
        table: (m + 1, 2m + 2, L) int64 from :func:`disc_tables`; totals: as :func:`disc_sums_table`.
        slot: (H·W,) int32 scratch, all −1 (left so).
        out: (U, n) float64, filled.
    """
    w = mask.shape[0] if transposed else mask.shape[1]
    n = iu.size
    ys = np.empty(4 * n, np.int64)
    xs = np.empty(4 * n, np.int64)
    at = np.full((4, n), -1, np.int64)
    nc = 0
    for j in range(n):
        for q in range(4):
            if weights[q, j] != 0:
                y, x = iv[j] + q // 2, iu[j] + q % 2
                s = slot[y * w + x]
                if s < 0:
                    s = nc
                    slot[y * w + x] = s
                    ys[nc], xs[nc] = y, x
                    nc += 1
                at[q, j] = s
    # Pairs of centres one row apart in ``mask`` (one column apart when it is transposed).
    below = np.full(nc, -1, np.int64)
    step = 1 if transposed else w
    for c in range(nc):
        if below[c] == -1:
            s = slot[ys[c] * w + xs[c] + step]
            if s >= 0 and below[s] == -1:
                below[c], below[s] = s, -2
    sums = np.empty((out.shape[0], nc), np.float32)
    acc = np.empty((2, LANES), np.int64)
    if transposed:
        disc_sums_table(mask, nxt, xs[:nc], ys[:nc], below, table, totals, acc, sums)
    else:
        disc_sums_table(mask, nxt, ys[:nc], xs[:nc], below, table, totals, acc, sums)
    for c in range(nc):
        slot[ys[c] * w + xs[c]] = -1
    for u in range(out.shape[0]):
        for j in range(n):
            f0 = np.float64(sums[u, at[0, j]]) if at[0, j] >= 0 else 0.0
            f1 = np.float64(sums[u, at[1, j]]) if at[1, j] >= 0 else 0.0
            f2 = np.float64(sums[u, at[2, j]]) if at[2, j] >= 0 else 0.0
            f3 = np.float64(sums[u, at[3, j]]) if at[3, j] >= 0 else 0.0
            v = f0 * weights[0, j] + f1 * weights[1, j] + f2 * weights[2, j] + f3 * weights[3, j]
            out[u, j] = min(max(v, 0.0), 1.0)
