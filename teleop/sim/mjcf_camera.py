"""The MJCF camera a Kinect renders through: found by name or id, checked against pinhole intrinsics.

:func:`camera_id` looks the camera up in the model; :func:`check_intrinsics` raises unless MuJoCo renders
it with given pinhole intrinsics (:class:`him.depth.camera.CameraIntrinsics`): a perspective camera defined
by fovy (square pixels, centred principal point), its fovy within :data:`FOVY_TOLERANCE_DEG` of theirs, and
an offscreen buffer that holds the image. :class:`teleop.sim.kinect.KinectCamera` runs both.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from him._validation import format_choices
from him.depth.camera import CameraIntrinsics
from him.errors import InvalidInputError

__all__ = ["FOVY_TOLERANCE_DEG", "camera_id", "check_intrinsics"]

FOVY_TOLERANCE_DEG = 0.01
"""Largest difference between the MJCF camera's fovy and the intrinsics' (0.01° ≈ 0.1 px at 640 px)."""


def camera_id(model: mujoco.MjModel, camera: str | int) -> int:
    """The id of camera ``camera`` (name or id) of ``model``; an unknown one raises, listing the cameras."""
    names = [model.camera(i).name for i in range(model.ncam)]
    if isinstance(camera, str):
        cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
    elif isinstance(camera, (int, np.integer)) and 0 <= int(camera) < model.ncam:
        cam = int(camera)
    else:
        cam = -1
    if cam < 0:
        raise InvalidInputError(
            f"unknown camera {camera!r}; the model's cameras are: "
            f"{format_choices(names) or '(none: load a scene with a camera, e.g. HandModel(scene=True))'}"
        )
    return cam


def check_intrinsics(model: mujoco.MjModel, cam: int, k: CameraIntrinsics) -> None:
    """Raise unless MuJoCo's rendering of camera ``cam`` has the pinhole intrinsics ``k``."""
    name = model.camera(cam).name or f"#{cam}"
    if model.cam_projection[cam] != mujoco.mjtProjection.mjPROJ_PERSPECTIVE:
        raise InvalidInputError(f"camera {name!r} is orthographic; a Kinect needs a perspective camera")
    if np.any(model.cam_sensorsize[cam] > 0):
        raise InvalidInputError(
            f"camera {name!r} is defined by sensorsize/focal; define it by fovy (square pixels, centred "
            "principal point) so that its intrinsics can be checked"
        )
    if not math.isclose(k.fx, k.fy, rel_tol=1e-6):
        raise InvalidInputError(f"MuJoCo renders square pixels; got fx = {k.fx} and fy = {k.fy}")
    centre = ((k.width - 1) / 2, (k.height - 1) / 2)
    if abs(k.cx - centre[0]) > 1e-6 or abs(k.cy - centre[1]) > 1e-6:
        raise InvalidInputError(
            f"MuJoCo renders a centred principal point {centre}; the intrinsics have ({k.cx}, {k.cy})"
        )
    fovy = float(model.cam_fovy[cam])
    if abs(fovy - k.fovy_deg) > FOVY_TOLERANCE_DEG:
        raise InvalidInputError(
            f"camera {name!r} has fovy = {fovy:.4f}°, the intrinsics need {k.fovy_deg:.4f}° "
            f"(f = {k.fy} px at {k.height} px); allowed difference {FOVY_TOLERANCE_DEG}°"
        )
    offw, offh = model.vis.global_.offwidth, model.vis.global_.offheight
    if k.width > offw or k.height > offh:
        raise InvalidInputError(
            f"images of {k.width}×{k.height} px do not fit the model's offscreen buffer {offw}×{offh}; "
            f'set <visual><global offwidth="{k.width}" offheight="{k.height}"/></visual>'
        )
