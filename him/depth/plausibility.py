"""Is a segmented mask a hand? Tests that reject what Eq. 17 selects in a frame without a hand.

Eq. 17 always selects something: a flat wall, an empty scene at 65.535 m or a tilted desk gives a
mask that fills the frame or a band of it. :func:`him.depth.segment.segment_hand` accepts its largest
component as a hand only if it has at least ``min_area_px`` pixels and :func:`hand_like_reason` finds
that

* it covers at most ``max_fill_fraction`` of the frame (default 0.9; the tight crops of the real
  ASL Kinect images reach 0.85), so that something around it can be seen;
* its metric area, ``pixels · z² / (fx · fy)`` at the median hand depth ``z`` (the area of a
  fronto-parallel surface covering those pixels), lies in ``hand_area_m2`` (default 0.001–0.05 m²).
  An adult hand seen from the front is 0.01–0.02 m² (palm about 0.0085 m², with the fingers about
  1 % of the body surface), 0.018–0.04 m² with the forearm a crop may hold; a fist from the front
  about 0.004 m². The lower bound, 10 cm², leaves room for a hand seen edge-on or largely hidden
  by the object it holds, and is ten times a fingertip; the upper bound rejects a flat
  200 × 200 px frame at 1 m (0.12 m² at 580 px). Out of range usually means wrong intrinsics or
  depth in another unit (float millimetres taken as metres);
* it stands out from its surroundings: of the pixels within :data:`RING_PX` = 2 px outside the mask, at least
  ``min_background_fraction`` (default 0.5) are *background* — no reading (a projector shadow,
  something out of range), at least ``max(min_depth_step_m, 2 Δ(z))`` farther than the farthest
  hand pixel within 2 px (a depth step; ``Δ(z)`` is the Kinect v1 depth quantum
  :func:`him.depth.kinect_v1.depth_step`, so that one quantum of a continuous surface is not a
  step; ``min_depth_step_m`` defaults to 3 cm, more than a surface seen at the 80° at which the
  Kinect stops reading rises over 2 px at 1 m), or, with colour, not skin. On the real ASL images
  at least 77 % of these pixels are background; a tilted plane cut by Eq. 17 has none.
"""

from __future__ import annotations

import cv2
import numpy as np

from him.depth._segment_fast import ring_counts
from him.depth.camera import CameraIntrinsics
from him.depth.kinect_v1 import depth_step

__all__ = [
    "HAND_AREA_M2",
    "MAX_FILL_FRACTION",
    "MIN_BACKGROUND_FRACTION",
    "MIN_DEPTH_STEP_M",
    "RING_PX",
    "hand_like_reason",
]

MAX_FILL_FRACTION = 0.9
"""Largest fraction of the frame a hand mask may cover."""
HAND_AREA_M2: tuple[float, float] = (0.001, 0.05)
"""Plausible metric area of a hand mask, (low, high) in m²."""
MIN_DEPTH_STEP_M = 0.03
"""Smallest depth step between the hand and its background, metres (raised to 2 Kinect quanta)."""
MIN_BACKGROUND_FRACTION = 0.5
"""Smallest fraction of background pixels within :data:`RING_PX` around the mask."""
RING_PX = 2
"""Width in pixels of the band around the mask whose pixels must be mostly background."""


def hand_like_reason(
    hand: np.ndarray,
    depth_m: np.ndarray,
    skin: np.ndarray | None,
    depth_hand_m: float,
    intrinsics: CameraIntrinsics,
    *,
    max_fill_fraction: float = MAX_FILL_FRACTION,
    hand_area_m2: tuple[float, float] = HAND_AREA_M2,
    min_depth_step_m: float = MIN_DEPTH_STEP_M,
    min_background_fraction: float = MIN_BACKGROUND_FRACTION,
) -> str:
    """Why the mask ``hand`` is not hand-like (the tests of the module docstring), or "" if it is.

    Args:
        hand: (H, W) bool candidate hand mask (one component, at least ``min_area_px`` pixels).
        depth_m: (H, W) float32 depth in metres, 0 = no reading.
        skin: (H, W) bool skin mask, or None without colour.
        depth_hand_m: median depth of the mask in metres, > 0.
        intrinsics: the camera of the frame.
        max_fill_fraction: largest fraction of the frame the mask may cover.
        hand_area_m2: (low, high) plausible metric area of the mask, m².
        min_depth_step_m: smallest depth step to the background, metres.
        min_background_fraction: smallest fraction of background pixels around the mask.

    The arguments are not checked here: :class:`him.depth.segment.SegmentationParams` checks the
    thresholds, :func:`him.depth.segment.segment_hand` the images.
    """
    area = int(np.count_nonzero(hand))
    fill = area / hand.size
    if fill > max_fill_fraction:
        return (
            f"hand mask covers {fill:.0%} of the frame, more than max_fill_fraction={max_fill_fraction:g}: "
            "nothing around it sets a hand apart from a flat or empty scene"
        )
    area_m2 = area * depth_hand_m**2 / (intrinsics.fx * intrinsics.fy)
    lo, hi = hand_area_m2
    if not lo <= area_m2 <= hi:
        return (
            f"hand mask of {area} px at {depth_hand_m:.3f} m covers {area_m2:.4g} m² (focal length "
            f"{intrinsics.fx:g} px), outside the plausible hand area [{lo:g}, {hi:g}] m²: check the "
            "intrinsics and the depth unit (uint16 millimetres or float metres)"
        )
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * RING_PX + 1, 2 * RING_PX + 1))
    step = max(min_depth_step_m, 2.0 * float(depth_step(depth_hand_m, intrinsics.fx)))
    counts = None
    if hand.dtype == bool and depth_m.dtype == np.float32 and (skin is None or skin.dtype == bool):
        counts = ring_counts(hand, depth_m, skin, kernel, step)
    if counts is None:
        ring = cv2.dilate(hand.astype(np.uint8), kernel).astype(bool) & ~hand
        near_hand = cv2.dilate(np.where(hand, depth_m, 0).astype(np.float32), kernel)[ring]
        z_ring = depth_m[ring]
        background = (z_ring == 0) | (z_ring >= near_hand + step)
        if skin is not None:
            background |= ~skin[ring]
        counts = int(ring.sum()), int(background.sum())
    if counts[0] == 0:
        return "no pixel around the hand mask: nothing sets it apart from its surroundings"
    frac = counts[1] / counts[0]
    if frac < min_background_fraction:
        behind = f"lie {100 * step:.1f} cm or more behind it"
        what = f"{behind} or have no reading"
        if skin is not None:
            what = f"{behind}, have no reading or are not skin"
        return (
            f"only {frac:.0%} of the pixels around the hand mask {what}, fewer than "
            f"min_background_fraction={min_background_fraction:g}: the mask does not stand out from its "
            "surroundings (a flat or tilted surface?)"
        )
    return ""
