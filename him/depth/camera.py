"""Pinhole camera intrinsics, projection and back-projection, and the square crop of the paper.

Image coordinates: ``u`` is the column (x to the right), ``v`` the row (y down); the optical axis is
+z in the camera frame and depth is metric along it (what a Kinect and MuJoCo's depth buffer report).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from him._validation import check_positive
from him.errors import InvalidInputError

__all__ = ["KINECT_V1", "CameraIntrinsics", "crop_around"]


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics of a ``width`` × ``height`` image.

    Attributes:
        width, height: image size in pixels.
        fx, fy: focal lengths in pixels.
        cx, cy: principal point in pixels (column, row), pixel centres at integers.
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            v = getattr(self, name)
            if int(v) != v or v <= 0:
                raise InvalidInputError(f"{name} must be a positive integer, got {v!r}")
        for name in ("fx", "fy"):
            check_positive(getattr(self, name), name)

    @classmethod
    def from_fovy(cls, width: int, height: int, fovy_deg: float) -> CameraIntrinsics:
        """Square-pixel intrinsics from a vertical field of view (MuJoCo's ``camera/@fovy``)."""
        check_positive(fovy_deg, "fovy_deg")
        f = 0.5 * height / math.tan(math.radians(fovy_deg) / 2)
        return cls(width, height, f, f, (width - 1) / 2, (height - 1) / 2)

    @property
    def fovy_deg(self) -> float:
        """Vertical field of view in degrees."""
        return math.degrees(2 * math.atan(0.5 * self.height / self.fy))

    @property
    def shape(self) -> tuple[int, int]:
        """``(height, width)``, the shape of an image of this camera."""
        return (self.height, self.width)

    def project(self, points: npt.ArrayLike) -> np.ndarray:
        """Camera-frame points ``(..., 3)`` in metres → pixel coordinates ``(..., 2)`` as (u, v)."""
        p = np.asarray(points, dtype=np.float64)
        if p.shape[-1:] != (3,):
            raise InvalidInputError(f"points must have shape (..., 3), got {p.shape}")
        z = p[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = self.fx * p[..., 0] / z + self.cx
            v = self.fy * p[..., 1] / z + self.cy
        return np.stack([u, v], axis=-1)

    def backproject(self, depth_m: npt.ArrayLike) -> np.ndarray:
        """A depth image ``(H, W)`` in metres → camera-frame points ``(H, W, 3)``; z = depth."""
        z = np.asarray(depth_m, dtype=np.float64)
        if z.shape != self.shape:
            raise InvalidInputError(f"depth image has shape {z.shape}, the camera's is {self.shape}")
        v, u = np.indices(self.shape, dtype=np.float64)
        return np.stack([(u - self.cx) * z / self.fx, (v - self.cy) * z / self.fy, z], axis=-1)

    def cropped(self, origin: tuple[int, int], size: tuple[int, int]) -> CameraIntrinsics:
        """Intrinsics of the sub-image whose top-left pixel is ``origin = (row, col)``."""
        r0, c0 = origin
        h, w = size
        return CameraIntrinsics(int(w), int(h), self.fx, self.fy, self.cx - c0, self.cy - r0)


KINECT_V1 = CameraIntrinsics(width=640, height=480, fx=580.0, fy=580.0, cx=319.5, cy=239.5)
"""Kinect v1 depth camera: 640 × 480, focal length about 580 px (vertical field of view 45°)."""


def crop_around(
    image: npt.ArrayLike, center_uv: tuple[float, float], size: int = 200, fill: float = 0
) -> tuple[np.ndarray, tuple[int, int]]:
    """The ``size`` × ``size`` crop centred on pixel ``center_uv = (u, v)``, the paper's 200 × 200 sample.

    Parts of the crop outside the image are filled with ``fill`` (0 = no reading for depth).

    Returns:
        ``(crop, (row0, col0))``: the crop, shape ``(size, size) + image.shape[2:]``, same dtype, and the
        full-image coordinates of its top-left pixel (may be negative near the border).
    """
    img = np.asarray(image)
    if img.ndim < 2:
        raise InvalidInputError(f"image must be at least 2-D, got shape {img.shape}")
    if int(size) != size or size <= 0:
        raise InvalidInputError(f"crop size must be a positive integer, got {size!r}")
    u, v = (float(c) for c in center_uv)
    if not (math.isfinite(u) and math.isfinite(v)):
        raise InvalidInputError(f"crop centre must be finite, got {center_uv!r}")
    size = int(size)
    r0 = math.floor(v + 0.5) - size // 2
    c0 = math.floor(u + 0.5) - size // 2
    out = np.full((size, size, *img.shape[2:]), fill, dtype=img.dtype)
    h, w = img.shape[:2]
    rs, re = max(r0, 0), min(r0 + size, h)
    cs, ce = max(c0, 0), min(c0 + size, w)
    if rs < re and cs < ce:
        out[rs - r0 : re - r0, cs - c0 : ce - c0] = img[rs:re, cs:ce]
    return out, (r0, c0)
