"""Hand segmentation from a Kinect depth frame, with or without its registered colour (Eq. 16–19).

The pipeline, in the paper's order:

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
4. **Is it a hand?** Eq. 17 always selects something: a flat wall, an empty scene at 65.535 m or a
   tilted desk gives a mask that fills the frame or a band of it. The mask is accepted as a hand only
   if it has at least ``min_area_px`` pixels and passes the tests of :mod:`him.depth.plausibility`
   (it leaves part of the frame free, has the metric area of a hand at its depth, and stands out
   from what surrounds it by a depth step, a missing reading or, with colour, a non-skin colour).
5. **Density and template** (Eq. 18–19): the point density ``M`` is the hand mask filtered with a
   Gaussian of standard deviation ``density_sigma_m`` (metres at the hand's depth, so the same for a
   near and a far hand); it peaks in the palm, where hand points are densest. The template is
   ``M^T = mask ∧ (M ≥ T_v · max M)``, ``T_v = template_threshold`` (the paper's 0.95).
6. **Start point and circle fit**: "the start of the hand detection" is taken as the centroid of the
   hand mask; ``G_start`` is the template pixel nearest to it. The palm circle is fitted as the
   maximum inscribed circle reached from ``G_start``: hill climbing on the Euclidean distance transform
   of the mask (the radius of the largest circle inside the hand centred at each pixel) until no
   neighbour gives a larger circle. Its centre is the palm centre ``C`` and its radius the palm radius.
   Pixels outside the frame count as not-hand, so the circle stays inside the crop.

A frame that cannot be segmented gives ``valid=False`` and a ``reason``; nothing here raises on
image content, only on malformed input. With numba the passes run compiled with the same results
(:mod:`him.depth._segment_fast`; the palm radius is then the correctly rounded distance).
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass
from typing import NamedTuple

import cv2
import numpy as np
import numpy.typing as npt

from him.depth import _segment_fast as _fast
from him.depth._checks import check_int, check_real
from him.depth.camera import CameraIntrinsics, check_intrinsics
from him.depth.color import SKIN_CB_RANGE, SKIN_CR_RANGE, SKIN_MIN_CHROMA, check_range, skin_ycbcr
from him.depth.palm import palm_circle
from him.depth.plausibility import (
    HAND_AREA_M2,
    MAX_FILL_FRACTION,
    MIN_BACKGROUND_FRACTION,
    MIN_DEPTH_STEP_M,
    hand_like_reason,
)
from him.errors import InvalidInputError

__all__ = [
    "HandSegmentation",
    "SegmentationParams",
    "as_depth_m",
    "depth_mask",
    "segment_hand",
    "skin_mask",
]

logger = logging.getLogger(__name__)

_MAX_SMOOTHING_PX = 51
"""Largest median and open/close kernel: the cost of a filter grows with the square of its size."""


@dataclass(frozen=True)
class SegmentationParams:
    """Parameters of :func:`segment_hand` (see the module docstring for the role of each).

    Attributes:
        depth_threshold_m: ``T`` of Eq. 17 in metres, in (0, 10].
        near_outliers_px: number of nearest valid pixels ignored when taking ``V``, in [0, 10⁶].
        template_threshold: ``T_v`` of Eq. 19, in (0, 1].
        skin_cr_range: (low, high) Cr interval of skin, Eq. 16 units (0–255), low < high.
        skin_cb_range: (low, high) Cb interval of skin, Eq. 16 units (0–255), low < high.
        skin_min_chroma: smallest distance of a skin pixel's (Cb, Cr) from grey (128, 128), in [0, 128].
        smoothing_px: odd kernel size in pixels of the median filter and the open/close, in [1, 51];
            1 = none.
        density_sigma_m: standard deviation of the Gaussian point density, metres at the hand, in
            (0, 0.1].
        min_area_px: smallest hand mask, in pixels, accepted as a hand, >= 1.
        max_fill_fraction, hand_area_m2, min_depth_step_m, min_background_fraction: the hand-likeness
            tests of :func:`him.depth.plausibility.hand_like_reason` (fraction of the frame in (0, 1];
            (low, high) m² with 0 <= low < high <= 1; metres in [0, 1]; fraction in [0, 1]).

    Raises:
        InvalidInputError: a value outside its range, naming it.
    """

    depth_threshold_m: float = 0.12
    near_outliers_px: int = 20
    template_threshold: float = 0.95
    skin_cr_range: tuple[float, float] = SKIN_CR_RANGE
    smoothing_px: int = 5
    density_sigma_m: float = 0.02
    min_area_px: int = 100
    skin_cb_range: tuple[float, float] = SKIN_CB_RANGE
    skin_min_chroma: float = SKIN_MIN_CHROMA
    max_fill_fraction: float = MAX_FILL_FRACTION
    hand_area_m2: tuple[float, float] = HAND_AREA_M2
    min_depth_step_m: float = MIN_DEPTH_STEP_M
    min_background_fraction: float = MIN_BACKGROUND_FRACTION

    def __post_init__(self) -> None:
        for name, (lo, hi, lo_open) in _REAL_BOUNDS.items():
            object.__setattr__(self, name, check_real(getattr(self, name), name, lo, hi, lo_open=lo_open))
        for name, (lo, hi) in _INT_BOUNDS.items():
            object.__setattr__(self, name, check_int(getattr(self, name), name, lo, hi))
        if self.smoothing_px % 2 == 0:
            raise InvalidInputError(
                f"smoothing_px must be an odd integer in [1, {_MAX_SMOOTHING_PX}], got {self.smoothing_px!r}"
            )
        for name, hi in (("skin_cr_range", 255.0), ("skin_cb_range", 255.0), ("hand_area_m2", 1.0)):
            object.__setattr__(self, name, check_range(getattr(self, name), name, 0.0, hi))


_REAL_BOUNDS: dict[str, tuple[float, float, bool]] = {
    "depth_threshold_m": (0.0, 10.0, True),
    "template_threshold": (0.0, 1.0, True),
    "skin_min_chroma": (0.0, 128.0, False),
    "density_sigma_m": (0.0, 0.1, True),
    "max_fill_fraction": (0.0, 1.0, True),
    "min_depth_step_m": (0.0, 1.0, False),
    "min_background_fraction": (0.0, 1.0, False),
}
"""(low, high, low excluded) of the float fields of :class:`SegmentationParams`."""
_INT_BOUNDS: dict[str, tuple[int, int]] = {
    "near_outliers_px": (0, 10**6),
    "smoothing_px": (1, _MAX_SMOOTHING_PX),
    "min_area_px": (1, 10**8),
}
"""Inclusive (low, high) of the integer fields of :class:`SegmentationParams`."""


@functools.lru_cache(maxsize=1)
def _default_params() -> SegmentationParams:
    return SegmentationParams()  # frozen: one instance serves every call


@functools.lru_cache(maxsize=_MAX_SMOOTHING_PX)
def _ellipse(k: int) -> np.ndarray:
    """The elliptical ``k × k`` structuring element of the open/close (read-only, shared)."""
    e = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))
    e.flags.writeable = False
    return e


class HandSegmentation(NamedTuple):
    """Result of :func:`segment_hand`.

    When ``valid`` is False the mask is all False, the numbers are 0.0 and ``reason`` says why.

    Attributes:
        mask: (H, W) bool, the hand.
        center: (u, v) palm centre C in pixels (column, row).
        palm_radius_px: radius of the palm circle in pixels.
        depth_ref_m: V of Eq. 17, the nearest depth of the hand, metres.
        depth_hand_m: median depth of the hand mask, metres (used to turn metric sizes into pixels).
        valid: whether a hand was found.
        reason: "" when valid, else what went wrong.
    """

    mask: np.ndarray
    center: tuple[float, float]
    palm_radius_px: float
    depth_ref_m: float
    depth_hand_m: float
    valid: bool
    reason: str


def _invalid(shape: tuple[int, int], reason: str, depth_ref_m: float = 0.0) -> HandSegmentation:
    logger.debug("hand segmentation failed: %s", reason)
    return HandSegmentation(np.zeros(shape, dtype=bool), (0.0, 0.0), 0.0, depth_ref_m, 0.0, False, reason)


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


def _check_rgb(rgb: npt.ArrayLike, shape: tuple[int, int]) -> np.ndarray:
    c = np.asarray(rgb)
    if c.shape != (*shape, 3):
        raise InvalidInputError(f"rgb must have shape {(*shape, 3)} to match depth {shape}, got {c.shape}")
    if c.dtype != np.uint8:
        raise InvalidInputError(f"rgb must be uint8, got dtype {c.dtype}")
    return c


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
    k = check_int(smoothing_px, "smoothing_px", 1, _MAX_SMOOTHING_PX)
    if k % 2 == 0:
        raise InvalidInputError(f"smoothing_px must be an odd integer in [1, {_MAX_SMOOTHING_PX}], got {k!r}")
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


_NO_DEPTH = "no valid depth pixels (all 0 = no reading)"
_NO_SKIN = "no skin pixels (Cr, Cb and chroma in range) with a valid depth"


def _mask_steps(
    z: np.ndarray, c: np.ndarray | None, lim: tuple[float, float, float, float, float], p: SegmentationParams
) -> tuple[np.ndarray | None, np.ndarray | None, float, int, float]:
    """Steps 1–3 of the module docstring and the hand's median depth, step by step:
    ``(hand, skin, V, area, z_hand)``; ``hand`` None when there is no valid depth (``skin`` None) or no
    skin with one (``skin`` the skin mask); ``z_hand`` −1 when the hand has no reading (or is smaller
    than ``min_area_px``)."""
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


def segment_hand(
    depth: npt.ArrayLike,
    rgb: npt.ArrayLike | None,
    intrinsics: CameraIntrinsics,
    params: SegmentationParams | None = None,
) -> HandSegmentation:
    """Segment the hand and fit the palm circle (Eq. 16–19; see the module docstring).

    Args:
        depth: (H, W) uint16 millimetres (0 = no reading) or float metres (see :func:`as_depth_m`).
        rgb: (H, W, 3) uint8 registered colour frame, or None for depth alone.
        intrinsics: the camera of this (cropped) frame; its shape must be (H, W); ``fx`` turns metric
            sizes into pixels.
        params: segmentation parameters; defaults to ``SegmentationParams()``.

    Returns:
        A :class:`HandSegmentation`; ``valid=False`` with a reason for a frame without a hand.

    Raises:
        InvalidInputError: depth None, not 2-D, empty or of another dtype; rgb of another shape or
            dtype; intrinsics not a :class:`CameraIntrinsics` or of another image size; params not a
            :class:`SegmentationParams`.
    """
    if params is not None and not isinstance(params, SegmentationParams):
        raise InvalidInputError(f"params must be a SegmentationParams or None, got {type(params).__name__}")
    p = _default_params() if params is None else params
    check_intrinsics(intrinsics)
    z = as_depth_m(depth)
    shape = z.shape
    if intrinsics.shape != shape:
        raise InvalidInputError(f"intrinsics are for an image of shape {intrinsics.shape}, depth has {shape}")
    c = None if rgb is None else _check_rgb(rgb, shape)
    lim = (*p.skin_cr_range, *p.skin_cb_range, p.skin_min_chroma)
    fused = _fast.segment_mask(
        z, c, lim, p.smoothing_px, p.near_outliers_px, p.depth_threshold_m, p.min_area_px
    )
    if fused is not None:
        code, skin, hand, v_near, area, z_hand = fused
        if code == 1:
            return _invalid(shape, _NO_DEPTH)
        if code == 2:
            return _invalid(shape, _NO_SKIN)
    else:
        hand, skin, v_near, area, z_hand = _mask_steps(z, c, lim, p)
        if hand is None:
            return _invalid(shape, _NO_DEPTH if skin is None else _NO_SKIN)
    if area < p.min_area_px:
        return _invalid(shape, f"hand mask has {area} pixels, fewer than min_area_px={p.min_area_px}", v_near)
    if z_hand < 0:
        return _invalid(shape, "hand mask has no pixel with a depth reading", v_near)
    reason = hand_like_reason(
        hand,
        z,
        skin,
        z_hand,
        intrinsics,
        max_fill_fraction=p.max_fill_fraction,
        hand_area_m2=p.hand_area_m2,
        min_depth_step_m=p.min_depth_step_m,
        min_background_fraction=p.min_background_fraction,
    )
    if reason:
        return _invalid(shape, reason, v_near)
    # At most the frame's size: a wider Gaussian is flat over the frame (and costs more).
    sigma_px = min(max(p.density_sigma_m * intrinsics.fx / z_hand, 0.5), float(max(shape)))
    center, radius = palm_circle(hand, sigma_px, p.template_threshold)
    return HandSegmentation(hand, center, radius, v_near, z_hand, True, "")
