"""The Kinect v1's correlation window: spatially correlated disparity noise and window invalidation.

A Kinect v1 does not measure each pixel on its own: it finds the disparity of the projected speckle
pattern by correlating a window of about 9 × 9 pixels of the IR image against the stored reference
pattern (Khoshelham & Elberink 2012; Gschwandtner et al. 2011, BlenSor; Handa et al. 2014). Windows of
neighbouring pixels share most of their pixels, so

* their disparity errors are correlated: the noise is a smooth field over the window's extent, and the
  1/8-px quantisation turns it into the plateaus and clean staircases of a real frame rather than
  per-pixel dither (Barron & Malik 2013; Bohg et al. 2014 describe the same structure of the readings);
* a window that sees too few pattern dots (part of it in the projector's shadow, out of range or at a
  grazing angle) gives no reading;
* a window that straddles two depths (a silhouette edge) correlates best with the surface that fills
  most of it: a pixel whose own surface is the minority of its window gets no reading. Straight edges
  stay where they are (each side is the majority of its own pixels' windows), corners and gaps narrower
  than half a window are cut: the silhouette is that of a majority filter, without fraying.

The model, for a window of ``k × k`` pixels (``k`` odd; the sums run over the part of the window inside
the image, ``N`` pixels):

1. Noise: white unit Gaussians per pixel (drawn ``k − 1`` px beyond the image edges too), summed over
   the window twice along each axis — the window's own average, and the overlap of the windows of
   neighbouring pixels — i.e. under a separable tent of ``2k − 1`` px, then scaled to unit variance.
   Adjacent pixels' errors then differ by about 0.18 σ (a single box: 0.47 σ, which dithers the
   quantisation like independent noise and leaves too few plateaus against real frames). Each pixel
   keeps an own, uncorrelated share :data:`PIXEL_SHARE` (0.3 σ) of the noise, the speckle seen by
   its own pixel: with it the synthetic hands show the real frames' fraction of plateau pixels (27 %
   against 28 %; 44 % without it) and their 3×3 plane residual (0.61 mm against 0.69 mm). The sensor
   model scales the field by each pixel's σ, so the temporal spread of every pixel is unchanged
   (Nguyen et al. 2012's σz still holds pixel by pixel and over the plane).
2. Dots: with ``V`` the pixels that have a reading and ``n`` their count in the window, no reading
   where ``n < min_dot_fraction · N``.
3. Mixed depths: with ``m`` and ``s²`` the mean and variance of the ideal disparity ``d`` over the
   window's ``V`` pixels, the window straddles depths where ``s > mixed_depth_ratio · m``. For two flat
   layers, the fraction of the window on the centre pixel's layer is ``p = s² / (s² + (m − d)²)``, so
   the pixel is the minority — no reading — where ``(m − d)² > s²``.

The noise field of the sensor model is exact integer arithmetic: its white deviates are whole multiples
of ``2^-WHITE_BITS`` (:data:`WHITE_BITS` = 21; the Gaussian table rounded to 5·10⁻⁷ σ), summed under the
separable tent (``1, 2, …, k, …, 2, 1`` along each axis, two ``k``-px box sums per axis) as int64 without
rounding (:func:`tent_sum_int`, :func:`correlated_noise_int`), then scaled once to float32: the same field
in both backends of :mod:`him.depth.noise`, whatever the order of the additions (the compiled path sums
row by row with running sums). :func:`correlated_noise` is the same field for float deviates, through
one OpenCV separable filter (``cv2.sepFilter2D``) in float32 (:func:`tent_sum`), and
:func:`tent_sum_numpy` the float64 prefix sums it agrees with to float32 rounding (relative 10⁻⁶).
The window sums of the invalidation are prefix sums (float64, sequential), identical in the numpy path
here and the compiled path of :mod:`him.depth._sensor_kernels`; their tests are taken times n² (no
division).
"""

from __future__ import annotations

import cv2
import numpy as np

from him.errors import InvalidInputError

PIXEL_SHARE = 0.3
"""Standard deviation of each pixel's own, uncorrelated part of the unit noise (the rest is the window's)."""
WHITE_BITS = 21
"""The sensor model's white deviates are whole multiples of ``2^-WHITE_BITS`` (|deviate| < 4.4 < 2^3, so
they fit float32 exactly and their tent sums int64 exactly)."""

__all__ = [
    "PIXEL_SHARE",
    "WHITE_BITS",
    "box_sum",
    "correlated_noise",
    "correlated_noise_int",
    "in_image_counts",
    "noise_margin",
    "noise_scales",
    "tent_norm",
    "tent_sum",
    "tent_sum_int",
    "tent_sum_numpy",
    "tent_weights",
    "window_keep",
]


def box_sum(x: np.ndarray, k: int) -> np.ndarray:
    """Sums of ``x`` ((H, W)) over the ``k × k`` window around each pixel, zero outside; (H, W) float64."""
    r = k // 2
    h, w = x.shape
    e = np.zeros((h, w + 2 * r + 1), np.float64)
    np.cumsum(x, axis=1, dtype=np.float64, out=e[:, r + 1 : r + 1 + w])
    e[:, r + 1 + w :] = e[:, r + w : r + 1 + w]
    s = e[:, 2 * r + 1 :] - e[:, :w]
    e = np.zeros((h + 2 * r + 1, w), np.float64)
    np.cumsum(s, axis=0, out=e[r + 1 : r + 1 + h])
    e[r + 1 + h :] = e[r + h : r + 1 + h]
    return e[2 * r + 1 :] - e[:h]


def in_image_counts(shape: tuple[int, int], k: int) -> np.ndarray:
    """(H, W) float64 number of pixels of each pixel's ``k × k`` window inside the image."""
    return box_sum(np.ones(shape, np.float64), k)


def noise_margin(k: int) -> int:
    """Pixels of white noise drawn beyond each image edge for the field of a ``k``-px window."""
    return k - 1


def tent_norm(k: int) -> float:
    """Standard deviation of the sum of unit deviates under the 2-D tent of :func:`correlated_noise`."""
    return k * (2 * k * k + 1) / 3


def tent_weights(k: int) -> np.ndarray:
    """(2k − 1,) weights ``1, 2, …, k, …, 2, 1`` of the tent of two ``k``-px boxes along one axis."""
    return np.concatenate([np.arange(1, k + 1), np.arange(k - 1, 0, -1)]).astype(np.float64)


def tent_sum(white: np.ndarray, k: int, work: np.ndarray | None = None) -> np.ndarray:
    """Sums of ``white`` under the separable 2-D tent of ``2k − 1`` px, on the valid part only.

    Args:
        white: (H + 2(k − 1), W + 2(k − 1)) float32 or float64 deviates.
        k: window side, pixels.
        work: optional array of ``white``'s shape and dtype for OpenCV's output (else allocated).

    Returns:
        (H, W) sums, float32 for float32 input (float32 accumulation: relative error ~10⁻⁶), float64
        otherwise; a view into OpenCV's output (the border of ``k − 1`` px it also computes is cut).
    """
    e = noise_margin(k)
    x = white if white.dtype in (np.float32, np.float64) else white.astype(np.float64)
    t = tent_weights(k).astype(x.dtype)
    depth = cv2.CV_32F if x.dtype == np.float32 else cv2.CV_64F
    y = cv2.sepFilter2D(x, depth, t, t, dst=work, borderType=cv2.BORDER_CONSTANT)
    return y[e : x.shape[0] - e, e : x.shape[1] - e]


def noise_scales(k: int) -> tuple[np.float64, np.float32]:
    """The factors of :func:`correlated_noise`: of the tent sum (float64: the product is rounded once to
    float32) and of the pixel's own deviate (float32)."""
    a, b = PIXEL_SHARE, np.sqrt(1 - PIXEL_SHARE**2)
    # The pixel's own deviate is also the tent's centre (weight k²): their covariance adds to the variance.
    norm = np.sqrt(1 + 2 * a * b * k * k / tent_norm(k))
    return np.float64(b / (tent_norm(k) * norm)), np.float32(a / norm)


def tent_sum_int(white: np.ndarray, k: int) -> np.ndarray:
    """:func:`tent_sum` of integer deviates, exact: (H, W) int64 from (H + 2(k − 1), W + 2(k − 1))."""
    x = white.astype(np.int64)
    for axis in (1, 0):
        for _ in range(2):
            n = x.shape[axis]
            shape = (x.shape[0] + 1, x.shape[1]) if axis == 0 else (x.shape[0], x.shape[1] + 1)
            c = np.zeros(shape, np.int64)
            if axis == 1:
                np.cumsum(x, axis=1, out=c[:, 1:])
                x = c[:, k:] - c[:, : n + 1 - k]
            else:
                np.cumsum(x, axis=0, out=c[1:])
                x = c[k:] - c[: n + 1 - k]
    return x


def correlated_noise_int(white: np.ndarray, k: int, out: np.ndarray) -> np.ndarray:
    """:func:`correlated_noise` of deviates given as integers in units of ``2^-WHITE_BITS``.

    The tent sums are exact (int64), then scaled once: the field is ``float32(T · c / 2^b) +
    c_own · float32(white) / 2^b`` (float32), which the compiled sensor model computes alike.

    Args:
        white: (H + 2(k − 1), W + 2(k − 1)) int32 deviates times ``2^WHITE_BITS``.
        k: window side, pixels.
        out: (H, W) float32, filled.
    """
    h, w = out.shape
    e = noise_margin(k)
    if white.shape != (h + 2 * e, w + 2 * e):
        raise InvalidInputError(
            f"white has shape {white.shape}; expected {(h + 2 * e, w + 2 * e)} for a {k}-px window"
        )
    c_tent, c_own = noise_scales(k)
    unit = np.float32(2.0**-WHITE_BITS)
    np.copyto(out, tent_sum_int(white, k) * (c_tent * 2.0**-WHITE_BITS), casting="same_kind")
    out += c_own * (white[e : e + h, e : e + w].astype(np.float32) * unit)
    return out


def tent_sum_numpy(white: np.ndarray, k: int) -> np.ndarray:
    """:func:`tent_sum` with numpy: two ``k``-px box sums per axis as float64 prefix sums; (H, W) float64."""
    x = white
    for axis in (1, 0):
        for _ in range(2):
            n = x.shape[axis]
            c = np.zeros((x.shape[0] + 1, x.shape[1]) if axis == 0 else (x.shape[0], x.shape[1] + 1))
            if axis == 1:
                np.cumsum(x, axis=1, dtype=np.float64, out=c[:, 1:])
                x = c[:, k:] - c[:, : n + 1 - k]
            else:
                np.cumsum(x, axis=0, dtype=np.float64, out=c[1:])
                x = c[k:] - c[: n + 1 - k]
    return x


def correlated_noise(white: np.ndarray, k: int, out: np.ndarray) -> np.ndarray:
    """Unit-variance noise correlated over the window, into ``out`` ((H, W) float32).

    ``white``: (H + 2(k − 1), W + 2(k − 1)) unit deviates (:func:`noise_margin` on each side), summed
    under the separable tent of ``2k − 1`` px (:func:`tent_sum`, two ``k``-px boxes along each axis)
    and divided by :func:`tent_norm`, plus each pixel's own share :data:`PIXEL_SHARE`.
    """
    h, w = out.shape
    e = noise_margin(k)
    if white.shape != (h + 2 * e, w + 2 * e):
        raise InvalidInputError(
            f"white has shape {white.shape}; expected {(h + 2 * e, w + 2 * e)} for a {k}-px window"
        )
    x = tent_sum(white, k)
    own = white[e : e + h, e : e + w]
    c_tent, c_own = noise_scales(k)
    np.multiply(x, c_tent, out=out, casting="same_kind")
    out += c_own * own
    return out


def window_keep(
    reading: np.ndarray,
    disp: np.ndarray,
    k: int,
    min_count: np.ndarray,
    mixed_ratio: float,
    grazing: np.ndarray | None = None,
) -> np.ndarray:
    """(H, W) bool: pixels whose correlation window gives a reading (see the module docstring).

    Args:
        reading: (H, W) readings before the window test, 0 = no reading.
        disp: (H, W) float32 ideal disparity (any unit proportional to 1/z).
        k: window side, pixels (odd).
        min_count: (H, W) least number of window pixels with a reading, ``min_dot_fraction · N``.
        mixed_ratio: relative disparity spread above which the window straddles depths.
        grazing: (H, W) bool, pixels seen beyond the incidence cut-off: their own dots are not decoded,
            so they do not count as dots of any window, but they read when their window has enough.
    """
    has = reading > 0
    valid = has if grazing is None else has & ~grazing
    d = np.where(valid, disp, 0).astype(np.float64)
    n = box_sum(valid, k)
    s1 = box_sum(d, k)
    s2 = box_sum(d * d, k)
    # The tests on m = s1 / n and var = s2 / n − m², times n² (no division): n² var = n s2 − s1².
    nv = n * s2 - s1 * s1
    mixed = nv > (mixed_ratio * s1) ** 2
    minority = mixed & ((s1 - n * disp.astype(np.float64)) ** 2 > nv)
    return has & (n >= min_count) & ~minority
