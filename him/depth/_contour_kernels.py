"""Compiled steps of the curvature features around the disc sums (:mod:`him.depth.curvature`), with
numba: from the contour's smoothed gradient to the histogram, exact as the numpy path.

* :func:`window_fractions` runs the steps after OpenCV's gradient in one call: the bilinear samples half
  a pixel outside the contour (:func:`contour_samples`), the choice of rows or columns, the transitions
  and the disc sums (:mod:`him.depth._disc_kernels`);
* :func:`contour_window` and :func:`contour_curvature` (with :func:`gradient_at`) run every step of
  :func:`him.depth.curvature.disc_fractions_at` but OpenCV's smoothing and gradient, and the histogram.

Kernels named below without a module (``disc_fractions``, ``disc_tables``, ``disc_sums_table``) are
:mod:`him.depth._disc_kernels`'s.
"""

from __future__ import annotations

import numpy as np

from him.depth import _disc_kernels as dk
from him.depth import _histogram_kernels as hk

__all__ = ["contour_curvature", "contour_samples", "contour_window", "gradient_at", "window_fractions"]


def contour_samples(
    u: np.ndarray,
    v: np.ndarray,
    gu: np.ndarray,
    gv: np.ndarray,
    norm: np.ndarray,
    pad: int,
    iu: np.ndarray,
    iv: np.ndarray,
    weights: np.ndarray,
) -> None:
    """Bilinear corners and weights of the points half a pixel against the gradient from ``(u, v)``.

    numpy's arithmetic: the float32 step ``0.5 / |g|`` (0 where ``|g| <= 1e-6``) times the float32
    gradient, subtracted in float64 from the integer point.

    Args:
        u, v: (n,) int64 contour points in the window; gu, gv, norm: (n,) float32 gradient and its norm.
        pad: added to the corners (the window's offset in the padded image).
        iu, iv: (n,) int64, filled with the top-left corners plus ``pad``; weights: (4, n) float64, filled.
    """
    eps = np.float32(1e-6)
    half = np.float32(0.5)
    for j in range(u.size):
        s = half / norm[j] if norm[j] > eps else np.float32(0.0)
        x = np.float64(u[j]) - np.float64(gu[j] * s)
        y = np.float64(v[j]) - np.float64(gv[j] * s)
        x0, y0 = np.floor(x), np.floor(y)
        a, b = x - x0, y - y0
        iu[j], iv[j] = np.int64(x0) + pad, np.int64(y0) + pad
        weights[0, j] = (1.0 - a) * (1.0 - b)
        weights[1, j] = a * (1.0 - b)
        weights[2, j] = (1.0 - a) * b
        weights[3, j] = a * b


def window_fractions(
    big: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    gu: np.ndarray,
    gv: np.ndarray,
    norm: np.ndarray,
    pad: int,
    table: np.ndarray,
    totals: np.ndarray,
    out: np.ndarray,
) -> None:
    """:func:`contour_samples`, then :func:`disc_fractions` along the rows or the columns of ``big``,
    whichever cross fewer edges of the mask (the sums are the same).

    Args:
        big: (H, W) uint8 padded 0/1 window; every disc lies inside it.
        u, v, gu, gv, norm, pad: as :func:`contour_samples`.
        table, totals: from :func:`disc_tables`, as :func:`disc_sums_table`.
        out: (U, n) float64, filled.
    """
    n = u.size
    iu = np.empty(n, np.int64)
    iv = np.empty(n, np.int64)
    weights = np.empty((4, n), np.float64)
    contour_samples(u, v, gu, gv, norm, pad, iu, iv, weights)
    along_rows, along_cols = dk.edge_counts(big)
    flip = along_cols < along_rows
    img = np.ascontiguousarray(big.T) if flip else big
    nxt = np.empty((img.shape[0], img.shape[1] + 1), np.int32)
    dk.row_transitions(img, nxt)
    slot = np.full(big.size, -1, np.int32)
    dk.disc_fractions(img, nxt, iu, iv, weights, table, totals, slot, flip, out)


def contour_window(
    mask: np.ndarray, pts: np.ndarray, margin: int, pad: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The window of :func:`him.depth.curvature.disc_fractions_at`: the contour's bounding box grown by
    ``margin`` and clipped to the frame, with a border of one not-hand pixel, in a 0/1 uint8 image padded
    by ``pad`` more.

    Args:
        mask: (H, W) bool or 0/1 uint8 hand mask; pts: (n, 2) int64 contour points (u, v), n >= 1.
        margin, pad: pixels.

    Returns:
        ``(big, window, u, v)``: the padded uint8 image, the window (``big`` without its pad) as float32,
        and the points' (n,) int64 columns and rows in the window.
    """
    h, w = mask.shape
    n = pts.shape[0]
    u_lo, v_lo, u_hi, v_hi = pts[0, 0], pts[0, 1], pts[0, 0], pts[0, 1]
    for i in range(1, n):
        u_lo, u_hi = min(u_lo, pts[i, 0]), max(u_hi, pts[i, 0])
        v_lo, v_hi = min(v_lo, pts[i, 1]), max(v_hi, pts[i, 1])
    c0, r0 = max(u_lo - margin, 0), max(v_lo - margin, 0)
    c1, r1 = min(u_hi + margin + 1, w), min(v_hi + margin + 1, h)
    big = np.zeros((r1 - r0 + 2 + 2 * pad, c1 - c0 + 2 + 2 * pad), np.uint8)
    window = np.zeros((r1 - r0 + 2, c1 - c0 + 2), np.float32)
    for y in range(r0, r1):
        for x in range(c0, c1):
            if mask[y, x]:
                big[pad + 1 + y - r0, pad + 1 + x - c0] = 1
                window[1 + y - r0, 1 + x - c0] = 1.0
    u = np.empty(n, np.int64)
    v = np.empty(n, np.int64)
    for i in range(n):
        u[i] = pts[i, 0] - (c0 - 1)
        v[i] = pts[i, 1] - (r0 - 1)
    return big, window, u, v


def gradient_at(
    grad_u: np.ndarray,
    grad_v: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    gu: np.ndarray,
    gv: np.ndarray,
    norm: np.ndarray,
) -> None:
    """``gu, gv = grad_u[v, u], grad_v[v, u]`` and ``norm = hypot(gu, gv)`` in float32, as numpy's."""
    for j in range(u.size):
        gu[j] = grad_u[v[j], u[j]]
        gv[j] = grad_v[v[j], u[j]]
        norm[j] = np.hypot(gu[j], gv[j])


def contour_curvature(
    big: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    grad_u: np.ndarray,
    grad_v: np.ndarray,
    pad: int,
    table: np.ndarray,
    totals: np.ndarray,
    n_bins: int,
    out: np.ndarray,
) -> None:
    """Eq. 22–24 from the gradient of the smoothed window: the gradient at the points and its norm
    (float32 ``hypot``, which :mod:`him.depth.curvature` checks against numpy's), :func:`window_fractions`
    and :func:`him.depth._histogram_kernels.fraction_histogram`.

    Args:
        big, u, v: from :func:`contour_window`; grad_u, grad_v: the window's (float32) gradient images.
        pad, table, totals: as :func:`window_fractions`; n_bins: N.
        out: (U, N) float64, filled.
    """
    n = u.size
    gu = np.empty(n, np.float32)
    gv = np.empty(n, np.float32)
    norm = np.empty(n, np.float32)
    gradient_at(grad_u, grad_v, u, v, gu, gv, norm)
    fractions = np.empty((out.shape[0], n))
    window_fractions(big, u, v, gu, gv, norm, pad, table, totals, fractions)
    hk.fraction_histogram(fractions, n_bins, out)
