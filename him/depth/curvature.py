"""Curvature features of a hand mask (Eq. 22–24): disc fractions at the contour and their histograms.

``V(x_i, u)`` (Eq. 22) is the fraction of an anti-aliased disc of radius ``r_u`` (pixel weight
``clip(r + 0.5 − ρ, 0, 1)``, normalised to sum 1 in float32) covered by the hand mask, sampled
bilinearly half a pixel outside the contour along the outward normal (see :mod:`him.depth.features`).

The disc sums are evaluated only where they are needed, at the bilinear corners of the contour samples
(a few thousand points, against the whole window that a filter would cover), each once, and exactly
(:mod:`him.depth.disc_sums`).

Memory and time grow with the disc radius (the window is padded by the largest radius, and a disc's
rim has about ``2πr`` pixels): radii are limited to :data:`MAX_DISC_RADIUS_PX` = 512 px, about 18 times
the paper's largest disc (3 cm) on a Kinect v1 hand at 0.6 m (29 px), and more than the
half-diagonal of a 640 × 480 frame. :func:`contour_disc_fractions` refuses larger radii;
:func:`him.depth.features.kinect_features` reports such a frame as not valid.

:func:`contour_curvature_histogram` gives the histograms of the contour with every step but OpenCV's
smoothing and gradient in two compiled calls (:func:`him.depth._contour_kernels.contour_window` and
:func:`~him.depth._contour_kernels.contour_curvature`).

The compiled path needs numba (``cache=True``; where no cache directory is writable it compiles per
process, seconds on first use) and discs of at most :data:`~him.depth.disc_sums.TABLE_MAX_PX` = 64 px;
``HIM_DEPTH_BACKEND=numpy`` forces numpy.
"""

from __future__ import annotations

import functools
import logging
from types import SimpleNamespace

import cv2
import numpy as np
import numpy.typing as npt

from him.depth._checks import check_int
from him.depth.disc_sums import TABLE_MAX_PX, compiled_kernels, disc_sums, feature_kernels, row_tables
from him.errors import InvalidInputError

__all__ = [
    "MAX_DISC_RADIUS_PX",
    "MAX_N_BINS",
    "contour_curvature_histogram",
    "contour_disc_fractions",
    "curvature_features",
    "curvature_histogram",
    "disc_fractions_at",
    "feature_kernels",
    "metric_radius_px",
]

log = logging.getLogger(__name__)

MAX_DISC_RADIUS_PX = 512.0
"""Largest disc radius in pixels of the curvature features (see the module docstring)."""
MAX_N_BINS = 1000
"""Largest number of histogram bins of :func:`curvature_features`."""


def metric_radius_px(radius_m: npt.ArrayLike, depth_m: float, fx: float) -> np.ndarray:
    """Pinhole size of a metric radius at depth ``depth_m``: ``r_px = r_m · fx / depth_m`` (pixels).

    Args:
        radius_m: radii in metres, finite and >= 0 (any shape).
        depth_m: depth in metres, finite and > 0.
        fx: focal length in pixels, finite and > 0.

    Returns:
        float64 radii in pixels, the shape of ``radius_m``.
    """
    try:
        z, f = float(depth_m), float(fx)
    except (TypeError, ValueError):
        raise InvalidInputError(f"depth_m and fx must be numbers, got {depth_m!r} and {fx!r}") from None
    if not (np.isfinite(z) and z > 0):
        raise InvalidInputError(f"depth_m must be finite and > 0, got {depth_m!r}")
    if not (np.isfinite(f) and f > 0):
        raise InvalidInputError(f"fx must be finite and > 0, got {fx!r}")
    try:
        r = np.asarray(radius_m, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(f"radius_m must be numbers in metres, got {radius_m!r}") from None
    if not np.all(np.isfinite(r) & (r >= 0)):
        raise InvalidInputError(f"radius_m must be finite radii >= 0 in metres, got {radius_m!r}")
    return r * f / z


def _bilinear_weights(u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, ...]:
    """Corner indices and weights of bilinear sampling at float (u, v), all corners assumed inside."""
    u0, v0 = np.floor(u).astype(np.int64), np.floor(v).astype(np.int64)
    a, b = u - u0, v - v0
    return u0, v0, (1 - a) * (1 - b), a * (1 - b), (1 - a) * b, a * b


def contour_disc_fractions(
    mask: npt.ArrayLike, contour: npt.ArrayLike, radii_px: npt.ArrayLike
) -> np.ndarray:
    """Eq. 22: fraction of each disc ``B_u(x_i)`` inside ``mask``, (U, n) float64 in [0, 1].

    Args:
        mask: (H, W) bool hand mask.
        contour: (n, 2) int contour points (u, v) of the mask.
        radii_px: (U,) disc radii in pixels, in (0, :data:`MAX_DISC_RADIUS_PX`]; at most 256 radii.

    Raises:
        InvalidInputError: a mask that is not 2-D, a contour that is not (n, 2) integers inside the
            mask, radii that are not finite, not positive or larger than :data:`MAX_DISC_RADIUS_PX`.
    """
    m = np.asarray(mask)
    if m.ndim != 2:
        raise InvalidInputError(f"mask must be a 2-D (H, W) image, got shape {m.shape}")
    c = np.asarray(contour)
    if c.size == 0:
        c = np.zeros((0, 2), np.int64)
    integral = c.dtype.kind in "iu" or (
        c.dtype.kind == "f" and bool(np.all(np.isfinite(c) & (c == np.round(c))))
    )
    if not integral or c.ndim != 2 or c.shape[1] != 2:
        raise InvalidInputError(
            f"contour must be an (n, 2) array of integer (u, v) pixels, got shape {c.shape}, dtype {c.dtype}"
        )
    pts = c.astype(np.int64)
    try:
        radii = np.atleast_1d(np.asarray(radii_px, dtype=np.float64))
    except (TypeError, ValueError):
        raise InvalidInputError(f"radii_px must be numbers, got {radii_px!r}") from None
    if radii.ndim != 1 or radii.size == 0 or not np.all(np.isfinite(radii)) or np.any(radii <= 0):
        raise InvalidInputError(f"radii_px must be finite radii > 0, got {radii_px!r}")
    if radii.size > 256 or radii.max() > MAX_DISC_RADIUS_PX:
        raise InvalidInputError(
            f"radii_px must be at most 256 radii of at most {MAX_DISC_RADIUS_PX:g} px, got {radii.size} "
            f"up to {radii.max():.4g} px"
        )
    if pts.shape[0] == 0:
        return np.zeros((radii.size, 0))
    if pts.min() < 0 or pts[:, 0].max() >= m.shape[1] or pts[:, 1].max() >= m.shape[0]:
        raise InvalidInputError(
            f"contour points must lie inside the {m.shape} mask, got u in [{pts[:, 0].min()}, "
            f"{pts[:, 0].max()}], v in [{pts[:, 1].min()}, {pts[:, 1].max()}]"
        )
    return disc_fractions_at(m, pts, radii)


def disc_fractions_at(
    mask: np.ndarray, pts: np.ndarray, radii: np.ndarray, kernels: SimpleNamespace | None = None
) -> np.ndarray:
    """:func:`contour_disc_fractions` of arguments already checked, (U, n) float64 in [0, 1].

    Args:
        mask: (H, W) bool or 0/1 uint8 hand mask.
        pts: (n, 2) int64 contour points (u, v) inside the mask, n >= 1.
        radii: (U,) float64 radii in (0, :data:`MAX_DISC_RADIUS_PX`], at most 256.
        kernels: :func:`~him.depth.disc_sums.feature_kernels` when the caller has them (looked up otherwise).
    """
    m = mask
    # The window around the contour with the largest disc as margin, clipped to the frame, padded with
    # one not-hand pixel; the outward normal comes from the gradient of the lightly smoothed window.
    r_max = float(radii.max())
    margin = int(np.ceil(r_max)) + 2
    h, w = m.shape
    (u_lo, v_lo), (u_hi, v_hi) = pts.min(axis=0).tolist(), pts.max(axis=0).tolist()
    c0, r0 = max(u_lo - margin, 0), max(v_lo - margin, 0)
    c1, r1 = min(u_hi + margin + 1, w), min(v_hi + margin + 1, h)
    # Disc sums at the distinct corners, in the window padded so that every disc lies inside it
    # (outside the frame counts as not-hand).
    m_px = int(np.ceil(r_max + 0.5))
    pad = m_px + 1
    big = np.zeros((r1 - r0 + 2 + 2 * pad, c1 - c0 + 2 + 2 * pad), np.uint8)
    sub_u8 = big[pad:-pad, pad:-pad]
    sub_u8[1:-1, 1:-1] = m[r0:r1, c0:c1]
    c0, r0 = c0 - 1, r0 - 1
    u, v = pts[:, 0] - c0, pts[:, 1] - r0
    smooth = cv2.GaussianBlur(sub_u8.astype(np.float32), (0, 0), 1.0, borderType=cv2.BORDER_CONSTANT)
    gu = cv2.Sobel(smooth, cv2.CV_32F, 1, 0, ksize=3, borderType=cv2.BORDER_CONSTANT)[v, u]
    gv = cv2.Sobel(smooth, cv2.CV_32F, 0, 1, ksize=3, borderType=cv2.BORDER_CONSTANT)[v, u]
    norm = np.hypot(gu, gv)
    k = None
    if m_px <= TABLE_MAX_PX:
        k = kernels if kernels is not None else feature_kernels()
    if k is not None:
        # The samples, then the disc sums along the rows or the columns (one compiled call).
        out = np.empty((radii.size, pts.shape[0]))
        k.window_fractions(big, u, v, gu, gv, norm, pad, *row_tables(k, radii, m_px), out)
        return out
    scale = np.divide(0.5, norm, out=np.zeros_like(norm), where=norm > 1e-6)
    # The mask gradient points into the hand, so the outward half-pixel step is against it.
    iu, iv, w00, w10, w01, w11 = _bilinear_weights(u - gu * scale, v - gv * scale)
    ww = big.shape[1]
    corners = np.stack([iv * ww + iu, iv * ww + iu + 1, (iv + 1) * ww + iu, (iv + 1) * ww + iu + 1])
    corners += pad * ww + pad
    # A corner of weight 0 adds 0 whatever its disc sum: those are not evaluated.
    used = np.stack([w00, w10, w01, w11]) != 0
    uniq, inverse = np.unique(corners[used], return_inverse=True)
    f = np.zeros((radii.size, *corners.shape), dtype=np.float32)
    f[:, used] = disc_sums(big, uniq // ww, uniq % ww, radii)[:, inverse]
    out = f[:, 0] * w00 + f[:, 1] * w10 + f[:, 2] * w01 + f[:, 3] * w11
    return np.clip(out, 0.0, 1.0)


def curvature_features(fractions: npt.ArrayLike, n_bins: int = 11) -> np.ndarray:
    """Eq. 23–24: (U, n) disc fractions → (U, n_bins) histogram rows, each normalised by ``|O| = n``.

    Args:
        fractions: (U, n) finite disc fractions in [0, 1] (values outside go to the end bins).
        n_bins: N, an integer in [2, :data:`MAX_N_BINS`].
    """
    f = np.asarray(fractions)
    if f.dtype.kind not in "biuf":
        raise InvalidInputError(f"fractions must be numeric, got dtype {f.dtype}")
    f = f.astype(np.float64, copy=False)
    if f.ndim != 2:
        raise InvalidInputError(f"fractions must be a 2-D (U, n) array, got shape {f.shape}")
    if not np.all(np.isfinite(f)):
        raise InvalidInputError("fractions must be finite, got NaN or inf")
    return curvature_histogram(f, check_int(n_bins, "n_bins", 2, MAX_N_BINS))


def curvature_histogram(f: np.ndarray, n_bins: int, kernels: SimpleNamespace | None = None) -> np.ndarray:
    """:func:`curvature_features` of arguments already checked: (U, n) finite float64 → (U, n_bins).

    ``kernels``: :func:`~him.depth.disc_sums.feature_kernels` when the caller has them (looked up otherwise).
    """
    out = np.zeros((f.shape[0], n_bins))
    if f.shape[1] == 0:
        return out
    k = kernels if kernels is not None else feature_kernels()
    if k is not None:
        k.fraction_histogram(f, n_bins, out)
        return out
    b = np.clip(np.ceil(f * n_bins), 1, n_bins).astype(np.int64)
    b += np.arange(-1, f.shape[0] * n_bins - 1, n_bins)[:, None]  # radius u counts in row u
    out.ravel()[:] = np.bincount(b.ravel(), minlength=out.size)
    return out / f.shape[1]


@functools.lru_cache(maxsize=1)
def _norms_match() -> bool:
    """Whether the compiled float32 ``hypot`` of the gradients gives numpy's bits (on the gradients of
    smoothed random masks and on random values)."""
    k = compiled_kernels()
    rng = np.random.default_rng(22)
    m = (rng.random((40, 60)) < 0.5).astype(np.float32)
    smooth = cv2.GaussianBlur(m, (0, 0), 1.0, borderType=cv2.BORDER_CONSTANT)
    images = [cv2.Sobel(smooth, cv2.CV_32F, dx, 1 - dx, ksize=3) for dx in (1, 0)]
    images.append(rng.normal(0, 1e3, (40, 60)).astype(np.float32))
    images.append(rng.normal(0, 1e-3, (40, 60)).astype(np.float32))
    v, u = (a.ravel() for a in np.indices((40, 60)))
    for a, b in ((images[0], images[1]), (images[2], images[3]), (images[3], images[0])):
        gu, gv, norm = (
            np.empty(u.size, np.float32),
            np.empty(u.size, np.float32),
            np.empty(u.size, np.float32),
        )
        k.gradient_at(a, b, u, v, gu, gv, norm)
        if not np.array_equal(norm, np.hypot(a[v, u], b[v, u])):
            log.debug("compiled float32 hypot differs from numpy's; the curvature features use numpy")
            return False
    return True


def contour_curvature_histogram(
    mask: np.ndarray, pts: np.ndarray, radii: np.ndarray, n_bins: int, kernels: SimpleNamespace | None = None
) -> np.ndarray:
    """``curvature_histogram(disc_fractions_at(mask, pts, radii), n_bins)``, (U, n_bins) float64, with
    every step but OpenCV's smoothing and gradient in two compiled calls where they are available.

    Args:
        mask: (H, W) bool or 0/1 uint8 hand mask.
        pts: (n, 2) int64 contour points (u, v) inside the mask, n >= 1.
        radii: (U,) float64 radii in (0, :data:`MAX_DISC_RADIUS_PX`], at most 256.
        n_bins: N, in [2, :data:`MAX_N_BINS`].
        kernels: :func:`~him.depth.disc_sums.feature_kernels` when the caller has them (looked up otherwise).
    """
    k = kernels if kernels is not None else feature_kernels()
    r_max = float(radii.max())
    m_px = int(np.ceil(r_max + 0.5))
    if k is None or m_px > TABLE_MAX_PX or not _norms_match():
        return curvature_histogram(disc_fractions_at(mask, pts, radii, k), n_bins, k)
    pad = m_px + 1
    big, window, u, v = k.contour_window(mask, pts, int(np.ceil(r_max)) + 2, pad)
    smooth = cv2.GaussianBlur(window, (0, 0), 1.0, borderType=cv2.BORDER_CONSTANT)
    gu = cv2.Sobel(smooth, cv2.CV_32F, 1, 0, ksize=3, borderType=cv2.BORDER_CONSTANT)
    gv = cv2.Sobel(smooth, cv2.CV_32F, 0, 1, ksize=3, borderType=cv2.BORDER_CONSTANT)
    out = np.empty((radii.size, n_bins))
    k.contour_curvature(big, u, v, gu, gv, pad, *row_tables(k, radii, m_px), n_bins, out)
    return out
