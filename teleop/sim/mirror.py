"""Left-right mirroring of Kinect images and pixel coordinates, as OpenNI delivers a Kinect v1's frames.

:func:`mirror_image` flips an image (column ``u`` → ``W − 1 − u`` for an image of width ``W``) and
:func:`mirror_uv` maps pixel coordinates alike. :class:`teleop.sim.kinect.KinectCamera` delivers its
frames mirrored when ``mirror`` is True; these two bring what it keeps in the camera's unmirrored image
(projections, segmentation, label images) into the delivered frames.
"""

from __future__ import annotations

import cv2
import numpy as np
import numpy.typing as npt

from him.errors import InvalidInputError
from teleop.sim.validation import as_float_array, check_count

__all__ = ["mirror_image", "mirror_uv"]

_CV_FLIP_TYPES = frozenset("BHhifd")
"""Image types (``dtype.char``) that OpenCV flips (others, e.g. bool, are flipped by numpy)."""


def mirror_image(img: np.ndarray) -> np.ndarray:
    """The image mirrored left-right (column ``u`` → ``W − 1 − u``), as a Kinect frame is delivered.

    Args:
        img: (H, W) or (H, W, C) array (depth, labels, colour).

    Returns:
        A C-contiguous copy of the same shape and dtype.
    """
    a = np.asarray(img)
    if a.ndim not in (2, 3):
        raise InvalidInputError(f"img must be an (H, W) or (H, W, C) image, got shape {a.shape}")
    if a.dtype.char in _CV_FLIP_TYPES and a.size and (a.ndim == 2 or a.shape[2] <= 4):
        out = cv2.flip(a, 1)  # the same copy, about ten times faster than numpy's for colour
        return out if out.ndim == a.ndim else out[..., None]
    return np.ascontiguousarray(a[:, ::-1])


def mirror_uv(uv: npt.ArrayLike, width: int) -> np.ndarray:
    """Pixel coordinates ``(..., 2)`` as (u = column, v = row) mirrored like :func:`mirror_image`.

    ``u → width − 1 − u`` (NaN stays NaN); ``width``: of the image the coordinates refer to, pixels.
    """
    p = as_float_array(uv, "uv").copy()
    if p.shape[-1:] != (2,):
        raise InvalidInputError(f"uv must have shape (..., 2) as (u, v) pixels, got {p.shape}")
    width = check_count(width, "width")
    p[..., 0] = width - 1 - p[..., 0]
    return p
