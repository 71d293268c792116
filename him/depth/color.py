"""Colour conversion of the paper's Eq. 16 (ITU-R BT.601 studio swing RGB → YCbCr) and its skin test.

OpenCV's ``COLOR_RGB2YCrCb`` uses the full-range JPEG coefficients (Cr = 0.713 (R − Y) + 128), which
give different Cr values for the same pixel; the skin range Cr ∈ [125, 188] of the paper refers to
the coefficients below, so this module implements them directly.

**Skin test.** The paper's test is Cr ∈ [125, 188] alone. Every unsaturated pixel — black, white and
every grey — has Cb = Cr = 128 under Eq. 16 (each row of coefficients of Cb and Cr sums to 0), so it
passes that test: an all-black frame is skin everywhere. :func:`skin_ycbcr` therefore adds two
conditions on the chroma of Eq. 16, both satisfied by skin of every tone under any lighting bright
enough to see it:

* ``Cb`` in :data:`SKIN_CB_RANGE` = [77, 127], the Cb interval of the classic YCbCr skin model (Chai &
  Ngan 1999, "Face segmentation using skin-color map in videophone applications", whose Cr interval is
  [133, 173], inside the paper's). Skin is never bluish: Cb < 128. This removes grey (Cb = 128)
  and the blue and purple pixels whose Cr falls inside the paper's range.
* A chroma distance from the grey axis ``√((Cb − 128)² + (Cr − 128)²)`` of at least
  :data:`SKIN_MIN_CHROMA` = 6. Near-grey pixels (a dark room, sensor noise on black) have a chroma of a
  few units; skin has 15–35 (the Macbeth "light skin" and "dark skin" patches 25 and 19, the
  simulated hand's lit skin 8–33), and still about 10 for dark skin at half its brightness, because
  chroma scales with brightness. Camera noise of σ = 2 per channel gives a chroma of about 1.1 per
  pixel, so 6 is more than five of its standard deviations.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from him.depth._checks import check_real
from him.errors import InvalidInputError

__all__ = [
    "SKIN_CB_RANGE",
    "SKIN_CR_RANGE",
    "SKIN_MIN_CHROMA",
    "YCBCR_MATRIX",
    "YCBCR_OFFSET",
    "check_range",
    "rgb_to_cr",
    "rgb_to_ycbcr",
    "skin_ycbcr",
]

SKIN_CR_RANGE: tuple[float, float] = (125.0, 188.0)
"""The paper's skin interval for the Cr component of Eq. 16."""

SKIN_CB_RANGE: tuple[float, float] = (77.0, 127.0)
"""Skin interval of the Cb component of Eq. 16 (Chai & Ngan 1999); excludes grey (Cb = 128)."""

SKIN_MIN_CHROMA: float = 6.0
"""Smallest distance of a skin pixel's (Cb, Cr) from the grey axis (128, 128), Eq. 16 units."""

YCBCR_MATRIX = np.array(
    [
        [0.257, 0.564, 0.098],
        [-0.148, -0.291, 0.439],
        [0.439, -0.368, -0.071],
    ]
)
"""(3, 3) Eq. 16: rows give Y, Cb, Cr from (R, G, B)."""
YCBCR_OFFSET = np.array([16.0, 128.0, 128.0])
"""(3,) Eq. 16: the offsets of Y, Cb, Cr."""
YCBCR_MATRIX.flags.writeable = False
YCBCR_OFFSET.flags.writeable = False


def _as_rgb(rgb: npt.ArrayLike) -> np.ndarray:
    if rgb is None:
        raise InvalidInputError("rgb must be an (..., 3) array of 0–255 values, got None")
    a = np.asarray(rgb)
    if a.shape[-1:] != (3,):
        raise InvalidInputError(f"RGB input must end in a channel axis of 3, got shape {a.shape}")
    if a.dtype.kind not in "uif":
        raise InvalidInputError(f"RGB input must be numeric (uint8 or 0–255 floats), got dtype {a.dtype}")
    return a.astype(np.float64, copy=False)


def check_range(value: object, name: str, lo: float = 0.0, hi: float = 255.0) -> tuple[float, float]:
    """Return ``value`` as ``(low, high)`` floats with ``lo <= low < high <= hi``, else raise naming it."""
    try:
        a, b = (float(v) for v in value)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be (low, high) numbers, got {value!r}") from None
    if not (lo <= a < b <= hi):
        raise InvalidInputError(
            f"{name} must be (low, high) with {lo:g} <= low < high <= {hi:g}, got {(a, b)!r}"
        )
    return a, b


def rgb_to_ycbcr(rgb: npt.ArrayLike) -> np.ndarray:
    """Eq. 16: ``(..., 3)`` RGB in 0–255 → ``(..., 3)`` float64 (Y, Cb, Cr)."""
    return _as_rgb(rgb) @ YCBCR_MATRIX.T + YCBCR_OFFSET


def rgb_to_cr(rgb: npt.ArrayLike) -> np.ndarray:
    """The Cr component of Eq. 16 only, ``(...)`` float64; cheaper than :func:`rgb_to_ycbcr`."""
    a = _as_rgb(rgb)
    return 0.439 * a[..., 0] - 0.368 * a[..., 1] - 0.071 * a[..., 2] + 128.0


def skin_ycbcr(
    rgb: npt.ArrayLike,
    cr_range: tuple[float, float] = SKIN_CR_RANGE,
    cb_range: tuple[float, float] = SKIN_CB_RANGE,
    min_chroma: float = SKIN_MIN_CHROMA,
) -> np.ndarray:
    """Per-pixel skin test on Eq. 16 (see the module docstring): ``(..., 3)`` RGB → ``(...)`` bool.

    Args:
        rgb: (..., 3) RGB in 0–255.
        cr_range: inclusive (low, high) Cr interval, the paper's [125, 188] by default.
        cb_range: inclusive (low, high) Cb interval, [77, 127] by default.
        min_chroma: smallest distance of (Cb, Cr) from (128, 128), >= 0 (0 = the paper's test on Cr
            and the Cb interval only).

    Returns:
        True where all three conditions hold.
    """
    cr_lo, cr_hi = check_range(cr_range, "cr_range")
    cb_lo, cb_hi = check_range(cb_range, "cb_range")
    chroma_min = check_real(min_chroma, "min_chroma", 0.0, 128.0)
    ycc = rgb_to_ycbcr(rgb)
    cb, cr = ycc[..., 1], ycc[..., 2]
    chroma2 = (cb - 128.0) ** 2 + (cr - 128.0) ** 2
    return (cr >= cr_lo) & (cr <= cr_hi) & (cb >= cb_lo) & (cb <= cb_hi) & (chroma2 >= chroma_min**2)
