"""The palm circle of a hand mask (Eq. 18–19 and the circle fit of :mod:`him.depth.segment`).

The point density is the mask filtered with a Gaussian, the template the mask where the density reaches
``template_threshold`` times its largest value on the hand, the start the template pixel nearest the
mask's centroid, and the circle the end of a hill climb on the Euclidean distance transform of the mask
(:func:`hand_distance`). With numba the steps run compiled with the same result
(:func:`him.depth._segment_fast.density_start`).
"""

from __future__ import annotations

import cv2
import numpy as np

from him.depth import _segment_fast as _fast

__all__ = ["hand_distance", "palm_circle"]


def hand_distance(hand: np.ndarray) -> np.ndarray:
    """(H, W) float32 Euclidean distance of each hand pixel to the nearest pixel that is not hand (pixels
    outside the frame count as not-hand), correctly rounded; 0 off the hand.

    ``cv2.distanceTransform(DIST_L2, DIST_MASK_PRECISE)`` is exact in the squared distance (Felzenszwalb
    and Huttenlocher's algorithm), but its float32 square roots differ in the last bit from the correctly
    rounded ones, and from run to run with the addresses of its buffers. So the integer squared distance
    is recovered from it (one ulp of a distance below 2¹² px moves its square by far less than ½) and its
    square root taken again in float64, then rounded to float32 (for square roots the double rounding is
    harmless): the compiled path's distance, bit for bit.
    """
    d = cv2.distanceTransform(np.pad(hand.view(np.uint8), 1), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    d2 = d[1:-1, 1:-1].astype(np.float64)
    d2 *= d2
    return np.sqrt(np.rint(d2, out=d2), out=d2).astype(np.float32)


def _hill_climb(dist: np.ndarray, start: tuple[int, int], step: int = 2) -> tuple[int, int]:
    """Move from ``start = (row, col)`` to a local maximum of ``dist`` (windows of ± ``step``)."""
    h, w = dist.shape
    r, c = start
    for _ in range(h + w):
        r0, c0 = max(r - step, 0), max(c - step, 0)
        win = dist[r0 : r + step + 1, c0 : c + step + 1]
        k = int(np.argmax(win))
        rr, cc = r0 + k // win.shape[1], c0 + k % win.shape[1]
        if dist[rr, cc] <= dist[r, c]:
            break
        r, c = rr, cc
    return r, c


def palm_circle(
    hand: np.ndarray, sigma_px: float, template_threshold: float
) -> tuple[tuple[float, float], float]:
    """The palm centre ``(u, v)`` in pixels and the palm radius in pixels (at least 0.5) of a hand mask.

    Args:
        hand: (H, W) bool mask, one component with at least one pixel.
        sigma_px: standard deviation of the point density's Gaussian, pixels, > 0.
        template_threshold: ``T_v`` of Eq. 19, in (0, 1].

    The arguments are not checked here: :func:`him.depth.segment.segment_hand` checks them.
    """
    hand_u8 = hand.view(np.uint8)
    fast = _fast.density_start(hand, hand_u8, sigma_px, template_threshold)
    if fast is not None:
        r, c, d = fast
        return (float(c), float(r)), max(d - 0.5, 0.5)
    density = cv2.GaussianBlur(hand_u8.astype(np.float32), (0, 0), sigma_px, borderType=cv2.BORDER_CONSTANT)
    m_max = float(density[hand].max())
    template = hand & (density >= template_threshold * m_max)
    rows, cols = np.nonzero(template)
    vv, uu = np.nonzero(hand)
    cy, cx = vv.mean(), uu.mean()
    k = int(np.argmin((rows - cy) ** 2 + (cols - cx) ** 2))
    dist = hand_distance(hand)
    r, c = _hill_climb(dist, (int(rows[k]), int(cols[k])))
    return (float(c), float(r)), max(float(dist[r, c]) - 0.5, 0.5)
