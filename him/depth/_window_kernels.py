"""Compiled kernels of the Kinect v1 sensor model's correlation window (:mod:`him.depth.disparity`),
compiled with numba by :func:`him.depth._kernels.load_kernels`.

* :func:`window_row_sums`: one row into the window's column sums of the reading count, the ideal
  disparity and its square (row prefix sums whose ``k``-px differences accumulate down the columns, as
  :func:`him.depth.disparity.box_sum` adds them, float64 in the same order).
* :func:`window_row_test`: no reading where the window sees too few dots or the pixel is on its minority
  surface (:func:`him.depth.disparity.window_keep`); :func:`tested_row` applies it to a row held in a
  ring and writes the frame's row.
* :func:`window_filter`: the same, frame after frame.
"""

from __future__ import annotations

import numpy as np

__all__ = ["tested_row", "window_filter", "window_row_sums", "window_row_test"]

_ZERO = np.float32(0.0)


def window_row_sums(
    rd: np.ndarray, dv: np.ndarray, r: int, row: np.ndarray, prev: np.ndarray, cur: np.ndarray
) -> None:
    """One row into the window's column sums: ``cur = prev +`` the ``2r + 1``-px row sums of the reading
    count, the ideal disparity and its square over the pixels with a reading (``rd > 0``).

    Args:
        rd, dv: (W,) float32 readings and ideal disparity of the row.
        r: half the window's side; row: (3, W + 1) float64 scratch; prev, cur: (3, W) float64.
    """
    w = rd.size
    a0 = 0.0
    a1 = 0.0
    a2 = 0.0
    row[0, 0] = 0.0
    row[1, 0] = 0.0
    row[2, 0] = 0.0
    for u in range(w):
        ok = rd[u] > 0
        x = np.float64(dv[u]) if ok else 0.0
        a0 += 1.0 if ok else 0.0
        a1 += x
        a2 += x * x
        row[0, u + 1] = a0
        row[1, u + 1] = a1
        row[2, u + 1] = a2
    for c in range(3):
        rc, pc, cc = row[c], prev[c], cur[c]
        for u in range(min(r, w)):
            cc[u] = pc[u] + (rc[min(u + r + 1, w)] - rc[0])
        n_mid = w - 2 * r
        if n_mid > 0:
            a, b, pm, cm = rc[2 * r + 1 : w + 1], rc[0:n_mid], pc[r : w - r], cc[r : w - r]
            for u in range(n_mid):
                cm[u] = pm[u] + (a[u] - b[u])
        for u in range(max(w - r, min(r, w)), w):
            cc[u] = pc[u] + (rc[w] - rc[max(u - r, 0)])


def window_row_test(
    rd: np.ndarray,
    dv: np.ndarray,
    hi: np.ndarray,
    lo: np.ndarray,
    n_v: float,
    nx: np.ndarray,
    min_fraction: float,
    ratio: float,
) -> None:
    """The window test of a row, in place: 0 where the window (column sums ``hi − lo``) has fewer than
    ``min_fraction · n_v · nx`` readings (``n_v`` rows and ``nx`` columns of it inside the image) or the
    pixel is on its minority surface, else the reading made positive.

    The tests of :func:`him.depth.disparity.window_keep`, times n² (no division), branch-free so that it
    vectorises.
    """
    for u in range(rd.size):
        nn = hi[0, u] - lo[0, u]
        s1 = hi[1, u] - lo[1, u]
        nv = nn * (hi[2, u] - lo[2, u]) - s1 * s1  # n² var
        e = s1 - nn * np.float64(dv[u])  # n (m − d)
        minority = (nv > (ratio * s1) * (ratio * s1)) & (e * e > nv)
        rd[u] = _ZERO if (nn < min_fraction * (n_v * nx[u])) | minority else abs(rd[u])


def window_filter(
    reading: np.ndarray,
    disp: np.ndarray,
    k: int,
    ny: np.ndarray,
    nx: np.ndarray,
    min_fraction: float,
    ratio: float,
    row: np.ndarray,
    cols: np.ndarray,
) -> None:
    """The window test of :func:`window_row_test` over a frame of readings, in place.

    Args:
        reading, disp: (H, W) float32 readings and ideal disparity.
        k: window side (odd); ny, nx: (H,), (W,) float64 rows and columns of each window in the image.
        min_fraction, ratio: the least fraction of the window with a reading, the mixed-depth ratio.
        row: (3, W + 1) float64 scratch; cols: (k + 1, 3, W) float64 scratch (a ring of column sums).
    """
    h = reading.shape[0]
    r = k // 2
    ring = cols.shape[0]
    cols[0] = 0.0
    for t in range(h + r):
        if t < h:
            window_row_sums(reading[t], disp[t], r, row, cols[t % ring], cols[(t + 1) % ring])
        v = t - r
        if v >= 0:
            hi, lo = cols[min(v + r + 1, h) % ring], cols[max(v - r, 0) % ring]
            window_row_test(reading[v], disp[v], hi, lo, ny[v], nx, min_fraction, ratio)


def tested_row(
    v: int,
    h: int,
    r: int,
    rd: np.ndarray,
    disp: np.ndarray,
    sums: np.ndarray,
    ny: np.ndarray,
    nx: np.ndarray,
    min_fraction: float,
    ratio: float,
    out: np.ndarray,
) -> None:
    """:func:`window_row_test` of row ``v`` (its readings and column sums in their rings) into ``out``."""
    nd, ns = rd.shape[0], sums.shape[0]
    hi, lo = sums[min(v + r + 1, h) % ns], sums[max(v - r, 0) % ns]
    x = rd[v % nd]
    window_row_test(x, disp[v % nd], hi, lo, ny[v], nx, min_fraction, ratio)
    o = out[v]
    for u in range(o.size):
        o[u] = x[u]
