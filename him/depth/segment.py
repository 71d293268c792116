"""Hand segmentation from a Kinect depth frame, with or without its registered colour (Eq. 16–19).

The pipeline, in the paper's order:

1. **Skin** (Eq. 16, colour only): Cr, Cb and chroma of the colour in range, median filtered.
2. **Depth** (Eq. 17): ``S = {P < V + T}``, ``V`` the nearest depth of the hand (past
   ``near_outliers_px`` flying pixels), ``T`` = ``depth_threshold_m``.
3. **Mask**: skin AND depth, opened then closed, its largest 8-connected component (the hand).
   Steps 1–3 are :func:`him.depth.hand_mask.mask_steps`, whose module docstring gives the reasons and
   the figures.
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
(:mod:`him.depth._segment_fast`), bit for bit.
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from him.depth import _segment_fast as _fast
from him.depth._checks import check_int, check_real
from him.depth.camera import CameraIntrinsics, check_intrinsics
from him.depth.color import SKIN_CB_RANGE, SKIN_CR_RANGE, SKIN_MIN_CHROMA, check_range
from him.depth.hand_mask import MAX_SMOOTHING_PX, as_depth_m, depth_mask, mask_steps, skin_mask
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


@dataclass(frozen=True)
class SegmentationParams:
    """Parameters of :func:`segment_hand` (see the module docstrings of this module and of
    :mod:`him.depth.hand_mask` for the role of each).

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
                f"smoothing_px must be an odd integer in [1, {MAX_SMOOTHING_PX}], got {self.smoothing_px!r}"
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
    "smoothing_px": (1, MAX_SMOOTHING_PX),
    "min_area_px": (1, 10**8),
}
"""Inclusive (low, high) of the integer fields of :class:`SegmentationParams`."""


@functools.lru_cache(maxsize=1)
def _default_params() -> SegmentationParams:
    return SegmentationParams()  # frozen: one instance serves every call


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


def _check_rgb(rgb: npt.ArrayLike, shape: tuple[int, int]) -> np.ndarray:
    c = np.asarray(rgb)
    if c.shape != (*shape, 3):
        raise InvalidInputError(f"rgb must have shape {(*shape, 3)} to match depth {shape}, got {c.shape}")
    if c.dtype != np.uint8:
        raise InvalidInputError(f"rgb must be uint8, got dtype {c.dtype}")
    return c


_NO_DEPTH = "no valid depth pixels (all 0 = no reading)"
_NO_SKIN = "no skin pixels (Cr, Cb and chroma in range) with a valid depth"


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
        hand, skin, v_near, area, z_hand = mask_steps(z, c, lim, p)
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
