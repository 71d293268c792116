"""Colour conversion of the paper's Eq. 16 (ITU-R BT.601 studio swing RGB → YCbCr).

OpenCV's ``COLOR_RGB2YCrCb`` uses the full-range JPEG coefficients (Cr = 0.713 (R − Y) + 128), which
give different Cr values for the same pixel; the skin range Cr ∈ [125, 188] of the paper refers to
the coefficients below, so this module implements them directly.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from him.errors import InvalidInputError

__all__ = ["SKIN_CR_RANGE", "rgb_to_cr", "rgb_to_ycbcr"]

SKIN_CR_RANGE: tuple[float, float] = (125.0, 188.0)
"""The paper's skin interval for the Cr component of Eq. 16."""

_M = np.array(
    [
        [0.257, 0.564, 0.098],
        [-0.148, -0.291, 0.439],
        [0.439, -0.368, -0.071],
    ]
)
_OFFSET = np.array([16.0, 128.0, 128.0])


def _as_rgb(rgb: npt.ArrayLike) -> np.ndarray:
    a = np.asarray(rgb)
    if a.shape[-1:] != (3,):
        raise InvalidInputError(f"RGB input must end in a channel axis of 3, got shape {a.shape}")
    return a.astype(np.float64, copy=False)


def rgb_to_ycbcr(rgb: npt.ArrayLike) -> np.ndarray:
    """Eq. 16: ``(..., 3)`` RGB in 0–255 → ``(..., 3)`` float64 (Y, Cb, Cr)."""
    return _as_rgb(rgb) @ _M.T + _OFFSET


def rgb_to_cr(rgb: npt.ArrayLike) -> np.ndarray:
    """The Cr component of Eq. 16 only, ``(...)`` float64; cheaper than :func:`rgb_to_ycbcr`."""
    a = _as_rgb(rgb)
    return 0.439 * a[..., 0] - 0.368 * a[..., 1] - 0.071 * a[..., 2] + 128.0
