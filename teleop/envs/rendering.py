"""Offscreen frames of a manipulation task: colour and the Kinect-like depth frame of its camera.

:class:`TaskRenderer` renders the camera of a :class:`teleop.manip.ManipulationTask` (its ``model``,
``data`` and ``camera``) headless through :class:`teleop.sim.kinect.KinectCamera`, which sets up the
renderer as a Kinect sees a scene: no shadows, reflections, skybox, fog or haze, no sites, joints,
contacts or other decorations, geom groups 0–2 only. ``MUJOCO_GL`` defaults to ``egl`` when
:mod:`teleop` is imported, so no display is needed.

* :meth:`TaskRenderer.rgb` → ``(H, W, 3) uint8`` colour of the camera (the scene's lights, no shadows).
* :meth:`TaskRenderer.depth` → ``(H, W) uint16`` millimetres along the optical axis, ``0`` = no
  reading: MuJoCo's metric depth through the Kinect v1 sensor model of :mod:`him.depth.noise`
  (projector shadow, 0.4–4 m working range, incidence cut-off, axial noise and disparity
  quantisation, lateral jitter). Everything closer than 0.4 m or farther than 4 m reads 0, as on the
  device. ``noise=None`` gives the ideal depth rounded to millimetres instead.

**Viewpoint.** A Kinect reads nothing closer than 0.4 m, and a task's camera may frame the hand
more closely (the manipulation scene's view camera is about 0.42 m from the hand). The renderer
therefore moves the camera back along its optical axis until the centre of the scene (the mean
position of the model's bodies) lies ``view_depth_m`` (default 0.7 m) along it, keeping its direction
and field of view; ``view_depth_m=None`` renders from the task's camera as it is. The move is made on
a copy of the model, which the renderer poses from the task's ``qpos`` and mocap bodies at every
frame: rendering neither changes nor recomputes anything of the task's ``data``.

The image size is free (default 320 × 240, half the Kinect's 640 × 480); the intrinsics are those of
the camera's ``fovy`` at that size (square pixels, centred principal point), so the focal length is
``0.5 · H / tan(fovy / 2)`` pixels (290 px at 240 px and 45°) and the sensor model's depth steps follow
it.

The OpenGL context is created at the first frame (an environment that never renders creates none, and
one made in a worker process creates it there) and freed by :meth:`TaskRenderer.close`.
"""

from __future__ import annotations

import copy
from typing import Any

import mujoco
import numpy as np

from him._validation import check_real
from him.depth.camera import CameraIntrinsics
from him.depth.noise import KINECT_V1_PARAMS, KinectV1Params
from him.errors import HimError, InvalidInputError
from teleop.sim.kinect import KinectCamera

__all__ = ["DEFAULT_HEIGHT", "DEFAULT_VIEW_DEPTH_M", "DEFAULT_WIDTH", "MAX_SIZE", "TaskRenderer"]

DEFAULT_WIDTH = 320
"""Default image width, pixels."""
DEFAULT_HEIGHT = 240
"""Default image height, pixels."""
DEFAULT_VIEW_DEPTH_M = 0.7
"""Default depth of the scene's centre in the camera's view, m (within the Kinect's 0.4–4 m)."""
MAX_SIZE = 4096
"""Largest width or height, pixels."""


def _size(value: object, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or not 16 <= value <= MAX_SIZE:
        raise InvalidInputError(f"{name} must be an integer number of pixels in 16–{MAX_SIZE}, got {value!r}")
    return int(value)


def _seed(rng: object) -> np.random.Generator:
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or (isinstance(rng, int | np.integer) and not isinstance(rng, bool) and rng >= 0):
        return np.random.default_rng(None if rng is None else int(rng))
    raise InvalidInputError(
        f"rng must be None, a non-negative int seed or a numpy.random.Generator, got {rng!r}"
    )


class TaskRenderer:
    """Colour and Kinect-like depth frames of a manipulation task's camera (see the module docstring).

    Args:
        task: the task to render: a :class:`teleop.manip.ManipulationTask`, or any object with its
            ``model`` (``mujoco.MjModel``), ``data`` (``mujoco.MjData``) and ``camera`` (the name of
            a perspective camera of ``model``, defined by ``fovy``).
        width, height: image size, pixels (16–:data:`MAX_SIZE`).
        noise: the Kinect sensor model's parameters, or None for ideal depth in millimetres.
        view_depth_m: depth of the scene's centre along the moved camera's axis, m (0.1–4), or None
            for the task's camera unchanged (see the module docstring).
        rng: seed or generator of the sensor noise (see :meth:`seed`).

    Raises:
        InvalidInputError: a task without ``model``, ``data`` and ``camera``, an unknown camera (the
            message lists the model's cameras), a size out of range or one whose focal length falls
            outside :data:`him.depth.camera.FOCAL_RANGE_PX`, a ``noise`` that is not a
            ``KinectV1Params``, a bad ``rng``.

    Use it from the thread that created it; free it with :meth:`close` (or as a context manager).
    """

    def __init__(
        self,
        task: Any,
        width: int = DEFAULT_WIDTH,
        height: int = DEFAULT_HEIGHT,
        *,
        noise: KinectV1Params | None = KINECT_V1_PARAMS,
        view_depth_m: float | None = DEFAULT_VIEW_DEPTH_M,
        rng: int | np.random.Generator | None = None,
    ) -> None:
        model, data = getattr(task, "model", None), getattr(task, "data", None)
        camera = getattr(task, "camera", None)
        if not isinstance(model, mujoco.MjModel) or not isinstance(data, mujoco.MjData) or camera is None:
            raise InvalidInputError(
                f"task must be a ManipulationTask (an object with model: MjModel, data: MjData and "
                f"camera: str), got {type(task).__name__}"
            )
        self.width, self.height = _size(width, "width"), _size(height, "height")
        if noise is not None and not isinstance(noise, KinectV1Params):
            raise InvalidInputError(f"noise must be a KinectV1Params or None, got {type(noise).__name__}")
        cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) if isinstance(camera, str) else -1
        if cam < 0:
            names = ", ".join(repr(model.camera(i).name) for i in range(model.ncam)) or "(none)"
            raise InvalidInputError(
                f"the task's camera {camera!r} is not in its model; the model has: {names}"
            )
        if view_depth_m is not None:
            view_depth_m = check_real(view_depth_m, "view_depth_m", low=0.1, high=4.0, unit="m")
        self.task, self.camera_id = task, cam
        self.model = copy.copy(model)
        """The renderer's copy of the task's model (its camera moved, see the module docstring)."""
        self.data = mujoco.MjData(self.model)
        """The renderer's own data, posed from the task's at every frame."""
        self._source = data
        self._pose()
        if view_depth_m is not None:
            self._move_camera(view_depth_m)
        self.intrinsics = CameraIntrinsics.from_fovy(self.width, self.height, float(model.cam_fovy[cam]))
        """The pinhole intrinsics of the frames (the camera's fovy at this size)."""
        self.noise = noise
        self._rng = _seed(rng)
        self._camera: KinectCamera | None = None
        self._closed = False

    def seed(self, rng: int | np.random.Generator | None) -> None:
        """Set the generator of the sensor noise (a seed, a generator, or None for fresh entropy)."""
        self._rng = _seed(rng)
        if self._camera is not None:
            self._camera.rng = self._rng

    @property
    def kinect(self) -> KinectCamera:
        """The underlying :class:`KinectCamera` (created, with its OpenGL context, at first use)."""
        if self._closed:
            raise HimError("the TaskRenderer is closed; create a new one to render")
        if self._camera is None:
            glob = self.model.vis.global_
            glob.offwidth, glob.offheight = max(glob.offwidth, self.width), max(glob.offheight, self.height)
            self._camera = KinectCamera(
                self.model, self.camera_id, self.intrinsics, noise=self.noise, rng=self._rng
            )
        return self._camera

    def _pose(self) -> None:
        """Pose the renderer's copy as the task's data is now (positions only)."""
        src, d = self._source, self.data
        d.qpos[:] = src.qpos
        d.mocap_pos[:], d.mocap_quat[:] = src.mocap_pos, src.mocap_quat
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_camlight(self.model, d)

    def _move_camera(self, depth_m: float) -> None:
        m, d, cam = self.model, self.data, self.camera_id
        forward = -d.cam_xmat[cam].reshape(3, 3)[:, 2]  # MuJoCo cameras look along their -z
        centre = d.xpos[1:].mean(axis=0) if m.nbody > 1 else np.zeros(3)
        back = depth_m - float((centre - d.cam_xpos[cam]) @ forward)
        local = np.empty(9)
        mujoco.mju_quat2Mat(local, m.cam_quat[cam])
        m.cam_pos[cam] = m.cam_pos[cam] + back * local.reshape(3, 3)[:, 2]
        self._pose()

    def rgb(self) -> np.ndarray:
        """The colour frame: (H, W, 3) uint8."""
        cam = self.kinect
        self._pose()
        r = cam.renderer
        r.update_scene(self.data, self.camera_id, cam.scene_option)
        return r.render()

    def depth(self) -> np.ndarray:
        """The Kinect-like depth frame: (H, W) uint16 millimetres along the optical axis, 0 = no reading."""
        cam = self.kinect
        self._pose()
        return cam.render(self.data, rgb=False).depth_mm

    def close(self) -> None:
        """Free the OpenGL context (idempotent); further frames raise :class:`HimError`."""
        if self._camera is not None:
            self._camera.close()
            self._camera = None
        self._closed = True

    def __enter__(self) -> TaskRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
