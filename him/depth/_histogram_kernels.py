"""Compiled histograms of the Kinect feature vector (:mod:`him.depth.features`), with numba.

:func:`fraction_histogram` (Eq. 23–24, the curvature features) and :func:`sector_maxima` (Eq. 20–21,
the distance features) give the bits of the numpy code of :mod:`him.depth.curvature` and
:mod:`him.depth.features`: the counts and maxima are exact, and the few float64 operations on each
value (product, ceiling, clip; modulo, division, floor) are the same, in the same order.
:func:`distance_vector` runs the distance features from the contour, with the polar coordinates of
:func:`polar` (libm's ``hypot`` and ``atan2``, which :mod:`him.depth.features` checks against numpy's
for every offset of a frame size before using them).
"""

from __future__ import annotations

import numpy as np

__all__ = ["distance_vector", "fraction_histogram", "polar", "sector_maxima"]


def fraction_histogram(f: np.ndarray, n_bins: int, out: np.ndarray) -> None:
    """Eq. 23–24: ``out[u, b − 1]`` = the share of ``f[u]`` in ``((b − 1)/N, b/N]``, ``clip(ceil(f · N),
    1, N)``; ``f``: (U, n) finite float64 with n >= 1; ``out``: (U, N) float64, filled."""
    n = f.shape[1]
    top = np.float64(n_bins)
    out[:] = 0.0
    for u in range(f.shape[0]):
        for j in range(n):
            b = min(max(np.ceil(f[u, j] * n_bins), 1.0), top)
            out[u, np.int64(b) - 1] += 1.0
    for u in range(f.shape[0]):
        for b in range(n_bins):
            out[u, b] = out[u, b] / n


def sector_maxima(theta: np.ndarray, d: np.ndarray, width: float, out: np.ndarray) -> None:
    """Eq. 20–21: ``out[q]`` = the largest ``d`` of the angles ``theta`` in sector ``q`` of ``width``
    (``floor(mod(θ, 2π) / width) mod Q``) over the largest ``d``; ``d``: (n,) finite >= 0 with a
    positive maximum; ``out``: (Q,) float64, filled."""
    n_sectors = out.size
    two_pi = 2 * np.pi
    out[:] = 0.0
    top = 0.0
    for i in range(theta.size):
        q = np.int64(np.floor(np.mod(theta[i], two_pi) / width)) % n_sectors
        if d[i] > out[q]:
            out[q] = d[i]
        top = max(top, d[i])
    for q in range(n_sectors):
        out[q] = out[q] / top


def polar(pts: np.ndarray, cu: float, cv: float, d: np.ndarray, theta: np.ndarray) -> None:
    """``d = hypot(u − cu, v − cv)`` and ``theta = arctan2(−(v − cv), u − cu)`` of the (n, 2) points
    ``pts`` (u, v), float64 as numpy computes them; ``d``, ``theta``: (n,) float64, filled."""
    for i in range(pts.shape[0]):
        du = np.float64(pts[i, 0]) - cu
        dv = np.float64(pts[i, 1]) - cv
        d[i] = np.hypot(du, dv)
        theta[i] = np.arctan2(-dv, du)


def distance_vector(
    pts: np.ndarray, cu: float, cv: float, width: float, align_max: bool, out: np.ndarray
) -> None:
    """Eq. 20–21 of the (n, 2) contour ``pts`` about ``(cu, cv)``: :func:`polar`, the rotation of the
    alignment ``"max"`` (``align_max``: ``θ − θ[argmax d] + width / 2``), then :func:`sector_maxima`;
    ``out``: (Q,) float64, filled (zeros when no point lies off the centre)."""
    n = pts.shape[0]
    d = np.empty(n)
    theta = np.empty(n)
    polar(pts, cu, cv, d, theta)
    top = -np.inf
    at = 0
    for i in range(n):
        if d[i] > top:
            top, at = d[i], i
    if n == 0 or top <= 0:
        out[:] = 0.0
        return
    if align_max:
        t0 = theta[at]
        half = width / 2
        for i in range(n):
            theta[i] = theta[i] - t0 + half
    sector_maxima(theta, d, width, out)
