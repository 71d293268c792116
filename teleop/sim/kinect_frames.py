"""What the synthetic Kinect delivers: a full frame (:class:`KinectFrame`) or a square crop around the hand.

:class:`KinectFrame` and :class:`KinectCrop` are made by :class:`teleop.sim.kinect.KinectCamera`:
registered colour, the ideal depth (metres along the optical axis, NaN where no surface is hit) and the
sensor's depth (uint16 millimetres, 0 = no reading), mirrored left-right when the camera mirrors.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from him.depth.camera import CameraIntrinsics

__all__ = ["KinectCrop", "KinectFrame"]


class KinectFrame(NamedTuple):
    """One full frame of the synthetic Kinect.

    Attributes:
        rgb: (H, W, 3) uint8 registered colour, or ``None`` when not requested.
        depth_ideal: (H, W) float32 metres along the optical axis, NaN where no surface is hit.
        depth_mm: (H, W) uint16 millimetres after the sensor model, 0 = no reading.
    """

    rgb: np.ndarray | None
    depth_ideal: np.ndarray
    depth_mm: np.ndarray


class KinectCrop(NamedTuple):
    """The paper's square sample around the hand centre ("red centre point").

    Attributes:
        rgb: (size, size, 3) uint8 or ``None``; parts outside the image are 0.
        depth_ideal: (size, size) float32 metres, NaN where no surface or outside the image.
        depth_mm: (size, size) uint16 millimetres after the sensor model, 0 = no reading.
        origin: ``(row0, col0)`` of the crop's top-left pixel in the full (delivered, so mirrored when
            the camera mirrors) image; may be negative.
        center_uv: ``(u, v)`` pixel coordinates of the projected centre in that image.
        intrinsics: the crop's own intrinsics (:meth:`CameraIntrinsics.cropped`).
    """

    rgb: np.ndarray | None
    depth_ideal: np.ndarray
    depth_mm: np.ndarray
    origin: tuple[int, int]
    center_uv: tuple[float, float]
    intrinsics: CameraIntrinsics
