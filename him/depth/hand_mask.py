"""The hand mask of a Kinect depth frame, with or without its registered colour: steps 1–3 of the hand
segmentation (Eq. 16–17) of :func:`him.depth.segment.segment_hand`.

1. **Skin** (Eq. 16, colour only): Cr of BT.601 studio-swing YCbCr inside ``skin_cr_range`` (the
   paper's [125, 188]), and — because every grey and black pixel has Cr = 128, inside the paper's
   range — Cb inside ``skin_cb_range`` and a chroma of at least ``skin_min_chroma`` from the grey
   axis (:func:`him.depth.color.skin_ycbcr`, whose docstring gives the reasons and the figures); the
   binary skin mask is median filtered (``smoothing_px``) to remove speckle, the paper's "smoothing
   process".
2. **Depth** (Eq. 17): ``S = {P < V + T}``. ``V`` is the nearest depth of the hand, taken robustly as
   the depth of the ``(near_outliers_px + 1)``-th nearest valid pixel (of the valid *skin* pixels when
   colour is given), so that up to ``near_outliers_px`` flying pixels nearer than the hand do not move
   it; a pixel count rather than a percentile keeps this independent of the frame size. 0 (no
   reading) is ignored.
   ``T`` is ``depth_threshold_m``: the paper uses 50 cm with its hand far from any surface; the default
   here is 0.12 m, thick enough for a tilted hand and its wrist (a hand is 3–4 cm thick, fingers tilt
   by a few cm) and thin enough to drop a desk or body 15 cm or more behind the hand.
3. **Mask**: skin AND depth when colour is given, depth alone otherwise; a morphological opening then
   closing with an elliptical ``smoothing_px`` kernel smooths the edge; the largest 8-connected
   component is kept (the hand).

With numba the passes run compiled with the same results (:mod:`him.depth._segment_fast`).
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

import cv2
import numpy as np
import numpy.typing as npt

from him.depth import _segment_fast as _fast
from him.depth._checks import check_int, check_real
from him.depth.color import SKIN_CB_RANGE, SKIN_CR_RANGE, SKIN_MIN_CHROMA, check_range, skin_ycbcr
from him.errors import InvalidInputError

if TYPE_CHECKING:
    from him.depth.segment import SegmentationParams

__all__ = [
    "MAX_SMOOTHING_PX",
    "as_depth_m",
    "depth_mask",
    "mask_steps",
    "skin_mask",
]

MAX_SMOOTHING_PX = 51
"""Largest median and open/close kernel: the cost of a filter grows with the square of its size."""


@functools.lru_cache(maxsize=MAX_SMOOTHING_PX)
def _ellipse(k: int) -> np.ndarray:
    """The elliptical ``k × k`` structuring element of the open/close (read-only, shared)."""
    e = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))
    e.flags.writeable = False
    return e


def as_depth_m(depth: npt.ArrayLike) -> np.ndarray:
    """A depth frame as (H, W) float32 metres, 0 where there is no reading.

    Args:
        depth: (H, W) uint16 millimetres with 0 = no reading (the Kinect format), or floating-point
            metres with 0, negative or non-finite (NaN, ±inf) = no reading; at least one pixel.

    Raises:
        InvalidInputError: None, not 2-D, empty, or of another dtype.
    """
    if depth is None:
        raise InvalidInputError("depth must be an (H, W) uint16 millimetre or float metre image, got None")
    d = np.asarray(depth)
    if d.ndim != 2:
        raise InvalidInputError(f"depth must be a 2-D (H, W) image, got shape {d.shape}")
    if d.size == 0:
        raise InvalidInputError(f"depth must have at least one pixel, got shape {d.shape}")
    if d.dtype == np.uint16:
        return np.multiply(d, np.float32(1e-3), dtype=np.float32)
    if d.dtype.kind == "f":
        with np.errstate(over="ignore", invalid="ignore"):
            out = d.astype(np.float32)
        out[~np.isfinite(out) | (out < 0)] = 0.0
        return out
    raise InvalidInputError(f"depth must be uint16 millimetres or floating-point metres, got dtype {d.dtype}")


def skin_mask(
    rgb: npt.ArrayLike,
    cr_range: tuple[float, float] = SKIN_CR_RANGE,
    smoothing_px: int = 5,
    *,
    cb_range: tuple[float, float] = SKIN_CB_RANGE,
    min_chroma: float = SKIN_MIN_CHROMA,
) -> np.ndarray:
    """Eq. 16 skin mask: (H, W, 3) uint8 RGB → (H, W) bool, median filtered.

    A pixel is skin when its Cr is in ``cr_range`` (the paper's test), its Cb in ``cb_range`` and its
    chroma at least ``min_chroma`` (:func:`him.depth.color.skin_ycbcr`: grey and black are not skin).

    Args:
        rgb: (H, W, 3) uint8 colour frame.
        cr_range: (low, high) Cr interval, Eq. 16 units.
        smoothing_px: odd median kernel size in [1, 51]; 1 disables the filter.
        cb_range: (low, high) Cb interval, Eq. 16 units.
        min_chroma: smallest distance of (Cb, Cr) from (128, 128).
    """
    if rgb is None:
        raise InvalidInputError("rgb must be an (H, W, 3) uint8 image, got None")
    c = np.asarray(rgb)
    if c.ndim != 3 or c.shape[2] != 3 or c.dtype != np.uint8:
        raise InvalidInputError(f"rgb must be an (H, W, 3) uint8 image, got shape {c.shape}, dtype {c.dtype}")
    k = check_int(smoothing_px, "smoothing_px", 1, MAX_SMOOTHING_PX)
    if k % 2 == 0:
        raise InvalidInputError(f"smoothing_px must be an odd integer in [1, {MAX_SMOOTHING_PX}], got {k!r}")
    lim = (*check_range(cr_range, "cr_range"), *check_range(cb_range, "cb_range"))
    return _skin(c, (*lim, check_real(min_chroma, "min_chroma", 0.0, 128.0)), k)


def _skin(c: np.ndarray, lim: tuple[float, float, float, float, float], k: int) -> np.ndarray:
    """:func:`skin_mask` of checked values: ``lim`` = Cr low, high, Cb low, high, min_chroma."""
    m255 = _fast.skin_u8(c, (*lim[:4], lim[4] ** 2)) if c.size else None
    if m255 is None:
        m255 = skin_ycbcr(c, lim[:2], lim[2:4], lim[4]).astype(np.uint8) * 255
    if k > 1 and m255.size:
        fast = _fast.skin_median(m255, k)
        return fast if fast is not None else cv2.medianBlur(m255, k) > 127
    return m255 > 0


def depth_mask(
    depth_m: np.ndarray, threshold_m: float, near_outliers_px: int = 20, within: np.ndarray | None = None
) -> tuple[np.ndarray, float]:
    """Eq. 17: pixels nearer than ``V + T``; returns ``(mask (H, W) bool, V in metres)``.

    Args:
        depth_m: (H, W) depth in metres, 0 = no reading (see :func:`as_depth_m`).
        threshold_m: T in metres, > 0.
        near_outliers_px: ``V`` is the depth of the ``(near_outliers_px + 1)``-th nearest valid pixel
            (the farthest valid pixel if there are fewer), >= 0.
        within: (H, W) bool, restricts the pixels that define ``V`` (e.g. the skin mask).

    When no pixel qualifies the mask is empty and ``V`` is 0.0.
    """
    z = as_depth_m(depth_m)
    t = check_real(threshold_m, "threshold_m", 0, 10, lo_open=True)
    k = check_int(near_outliers_px, "near_outliers_px", 0, 10**9)
    w = None
    if within is not None:
        w = np.asarray(within)
        if w.shape != z.shape:
            raise InvalidInputError(f"within must have the depth's shape {z.shape}, got {w.shape}")
        w = w if w.dtype == bool else w.astype(bool)
    return _depth_mask(z, z > 0, t, k, w)


def _depth_mask(
    z: np.ndarray, valid: np.ndarray, t: float, k: int, w: np.ndarray | None
) -> tuple[np.ndarray, float]:
    """:func:`depth_mask` of checked values: float32 ``z``, ``valid = z > 0``, bool ``w`` or None."""
    v = _fast.kth_smallest(z, w, k)
    if v is None:
        zr = z[valid if w is None else valid & w]
        v = float(np.partition(zr, min(k, zr.size - 1))[min(k, zr.size - 1)]) if zr.size else -1.0
    if v < 0:
        return np.zeros(z.shape, dtype=bool), 0.0
    return valid & (z < np.float32(v + t)), v


def _largest_component(mask_u8: np.ndarray) -> tuple[np.ndarray, int]:
    """The largest 8-connected component of ``mask_u8`` as (H, W) bool, and its area in pixels."""
    fast = _fast.largest_component(mask_u8)
    if fast is not None:
        return fast
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask_u8, connectivity=8)
    if n <= 1:
        return np.zeros(mask_u8.shape, dtype=bool), 0
    best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return labels == best, int(stats[best, cv2.CC_STAT_AREA])


def mask_steps(
    z: np.ndarray, c: np.ndarray | None, lim: tuple[float, float, float, float, float], p: SegmentationParams
) -> tuple[np.ndarray | None, np.ndarray | None, float, int, float]:
    """Steps 1–3 of the module docstring and the hand's median depth, step by step.

    The arguments are not checked here: :func:`him.depth.segment.segment_hand` checks them.

    Args:
        z: (H, W) float32 depth in metres, 0 = no reading (see :func:`as_depth_m`).
        c: (H, W, 3) uint8 colour frame, or None for depth alone.
        lim: Cr low, high, Cb low, high and min_chroma of the skin test.
        p: the segmentation parameters.

    Returns:
        ``(hand, skin, V, area, z_hand)``; ``hand`` None when there is no valid depth (``skin`` None) or
        no skin with one (``skin`` the skin mask); ``z_hand`` −1 when the hand has no reading (or is
        smaller than ``min_area_px``).
    """
    skin = None if c is None else _skin(c, lim, p.smoothing_px)
    valid = z > 0
    if not valid.any():
        return None, None, 0.0, 0, -1.0
    if skin is not None and not (skin & valid).any():
        return None, skin, 0.0, 0, -1.0
    fast = _fast.near_mask(z, skin, p.near_outliers_px, p.depth_threshold_m)
    if fast is None:
        near, v_near = _depth_mask(z, valid, p.depth_threshold_m, p.near_outliers_px, skin)
        fast = (near if skin is None else near & skin).view(np.uint8), v_near
    m_u8, v_near = fast
    if p.smoothing_px > 1:
        kernel = _ellipse(p.smoothing_px)
        m_u8 = cv2.morphologyEx(m_u8, cv2.MORPH_OPEN, kernel)
        m_u8 = cv2.morphologyEx(m_u8, cv2.MORPH_CLOSE, kernel)
    hand, area = _largest_component(m_u8)
    if area < p.min_area_px:
        return hand, skin, v_near, area, -1.0
    z_hand = _fast.median_depth(z, hand)  # of the pixels with a reading (closing may add others)
    if z_hand is None:
        read = hand & (z > 0)
        z_hand = float(np.median(z[read])) if read.any() else -1.0
    return hand, skin, v_near, area, z_hand
