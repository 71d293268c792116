"""The synthetic Kinect v1: MuJoCo renders the scene's camera, :mod:`him.depth.noise` makes it a sensor.

:class:`KinectCamera` owns one offscreen ``mujoco.Renderer`` of the camera's image size. Per frame it
renders MuJoCo's depth buffer, which is metric depth along the optical axis (not the distance along the
ray) and reads the far clip plane where nothing is hit; those pixels become *no hit* (NaN in the ideal
depth) before the Kinect sensor model turns the ideal depth into the sensor's uint16 millimetres
(0 = no reading). Colour comes from a second pass of the same camera with the scene's lights: on a real
Kinect the colour camera sits 25 mm beside the IR camera and its frames must be registered to the depth
frames; here both come from one camera, so RGB and depth coincide pixel for pixel.

Frames: the camera frame of this module is the computer-vision one of :mod:`him.depth.camera` (x right,
y down, z along the optical axis); MuJoCo's camera looks along its own −z with image up along +y, so
``p_cv = (x, −y, −z)`` of MuJoCo's camera coordinates. World quantities are in metres.

The renderer turns off everything a Kinect does not see: shadows, reflections, skybox, fog, haze,
sites (all groups), joints, contacts and other decorations; geom groups 0–2 are drawn (MuJoCo's
default), 3–5 are not. Rendering needs ``mujoco.mj_forward`` (or a step) on ``data`` first.

Mirror: a Kinect v1 read through OpenNI delivers its frames mirrored left-right by default, and so does
this camera (``mirror=True``): :meth:`KinectCamera.render` and :meth:`KinectCamera.render_crop` flip
depth and colour alike, after the sensor model (whose projector shadow is computed in the sensor's own,
unmirrored geometry, so it falls on the right of objects in the delivered frames). The pixel
coordinates of the mirrored image are ``(u, v) → (W − 1 − u, v)`` for an image of width ``W``.
:meth:`~KinectCamera.project` and :meth:`~KinectCamera.render_segmentation` stay in the camera's
unmirrored image; :func:`teleop.sim.mirror.mirror_image` and :func:`teleop.sim.mirror.mirror_uv` bring
label images and pixel coordinates into the delivered frames (apply them when ``camera.mirror`` is True).

The camera is looked up and its projection checked against the intrinsics by :mod:`teleop.sim.mjcf_camera`;
the frames it delivers are the values of :mod:`teleop.sim.kinect_frames`.
"""

from __future__ import annotations

import math
from collections import OrderedDict

import mujoco
import numpy as np
import numpy.typing as npt

from him.depth.camera import KINECT_V1, CameraIntrinsics, crop_around
from him.depth.noise import KINECT_V1_PARAMS, KinectDepthSimulator, KinectV1Params
from him.errors import HimError, InvalidInputError
from teleop.sim.kinect_frames import KinectCrop, KinectFrame
from teleop.sim.mirror import mirror_image, mirror_uv
from teleop.sim.mjcf_camera import FOVY_TOLERANCE_DEG, camera_id, check_intrinsics
from teleop.sim.validation import as_float_array, as_mj_data, as_mj_model, check_count

__all__ = ["FOVY_TOLERANCE_DEG", "KinectCamera", "KinectCrop", "KinectFrame", "mirror_image", "mirror_uv"]

_NO_HIT_FRACTION = 1e-3
"""Depth within this fraction of the far clip plane is taken for the cleared buffer (no surface)."""
_CROP_CACHE = 16
"""Sensor models of this many recent crop positions are kept (each holds its buffers)."""
_SCENE_FLAGS_OFF = (
    mujoco.mjtRndFlag.mjRND_SHADOW,
    mujoco.mjtRndFlag.mjRND_REFLECTION,
    mujoco.mjtRndFlag.mjRND_SKYBOX,
    mujoco.mjtRndFlag.mjRND_FOG,
    mujoco.mjtRndFlag.mjRND_HAZE,
    mujoco.mjtRndFlag.mjRND_WIREFRAME,
)


class KinectCamera:
    """A Kinect v1 on a MuJoCo camera: registered RGB, ideal depth and sensor depth.

    Args:
        model: the compiled scene, a ``mujoco.MjModel`` or a :class:`teleop.HandModel` (whose
            ``model`` is then used); it must outlive the camera.
        camera: name or id of the MJCF camera (``"kinect"`` in ``sim_assets/scene.xml``).
        intrinsics: the sensor's pinhole intrinsics; the camera's fovy must match them within
            :data:`~teleop.sim.mjcf_camera.FOVY_TOLERANCE_DEG`, with square pixels and a centred
            principal point.
        noise: parameters of the Kinect sensor model (:class:`him.depth.noise.KinectV1Params`), or
            ``None`` for an ideal sensor (depth rounded to millimetres, no hit → 0).
        rng: seed or ``numpy.random.Generator``; every random draw of the sensor model comes from it.
        mirror: deliver depth and colour mirrored left-right, as OpenNI does by default (see the module
            docstring); the attribute ``mirror`` tells which.

    Raises:
        InvalidInputError: for a ``model`` that is not a MuJoCo model, an unknown camera (the message
            lists the model's cameras), ``intrinsics`` that are not a ``CameraIntrinsics`` or that the
            camera's projection does not match, an offscreen buffer smaller than the image, a
            ``noise`` of another type, or an ``rng`` that is neither a seed nor a generator.

    Every method that takes ``data`` also takes a :class:`teleop.HandModel` (its ``data`` is used)
    and refuses the data of another model.

    The camera holds an OpenGL context: free it with :meth:`close` or use the camera as a context
    manager. Use it from the thread that created it.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        camera: str | int = "kinect",
        intrinsics: CameraIntrinsics = KINECT_V1,
        noise: KinectV1Params | None = KINECT_V1_PARAMS,
        rng: int | np.random.Generator | None = None,
        mirror: bool = True,
    ) -> None:
        if not isinstance(mirror, (bool, np.bool_)):
            raise InvalidInputError(f"mirror must be True or False, got {mirror!r}")
        self.mirror = bool(mirror)
        """Frames are delivered mirrored left-right (u → W − 1 − u)."""
        self.model = model = as_mj_model(model)
        self.camera_id = camera_id(model, camera)
        if not isinstance(intrinsics, CameraIntrinsics):
            raise InvalidInputError(
                f"intrinsics must be a him.depth.camera.CameraIntrinsics (e.g. KINECT_V1), "
                f"got {type(intrinsics).__name__}"
            )
        check_intrinsics(model, self.camera_id, intrinsics)
        self.intrinsics = intrinsics
        if noise is not None and not isinstance(noise, KinectV1Params):
            raise InvalidInputError(f"noise must be a KinectV1Params or None, got {type(noise).__name__}")
        self.noise = noise
        if isinstance(rng, (bool, np.bool_)) or not (
            rng is None or isinstance(rng, (int, np.integer, np.random.Generator))
        ):
            raise InvalidInputError(
                f"rng must be None, a non-negative int seed or a numpy.random.Generator, got {rng!r}"
            )
        if isinstance(rng, (int, np.integer)) and rng < 0:
            raise InvalidInputError(f"rng seed must be a non-negative int, got {rng}")
        self._simulator = KinectDepthSimulator(intrinsics, noise) if noise is not None else None
        self._crop_simulators: OrderedDict[tuple[int, int, int, int], KinectDepthSimulator] = OrderedDict()
        self._crop_cameras: OrderedDict[tuple[int, int, int, int], CameraIntrinsics] = OrderedDict()
        self._palm_site: int | None = None
        self.rng = np.random.default_rng(rng)
        self.far_m = float(model.vis.map.zfar * model.stat.extent)
        """The far clip plane in metres; MuJoCo's depth reads this where no surface is hit."""
        self.near_m = float(model.vis.map.znear * model.stat.extent)
        """The near clip plane in metres; closer surfaces are not rendered."""
        self._renderer: mujoco.Renderer | None = mujoco.Renderer(model, intrinsics.height, intrinsics.width)
        for flag in _SCENE_FLAGS_OFF:
            self._renderer.scene.flags[flag] = False
        self.scene_option = mujoco.MjvOption()
        """What the renderer draws: geom groups 0–2, no sites, no decorations."""
        self.scene_option.sitegroup[:] = 0
        self.scene_option.geomgroup[:] = [1, 1, 1, 0, 0, 0]
        for flag in range(mujoco.mjtVisFlag.mjNVISFLAG):
            self.scene_option.flags[flag] = False
        for flag in (mujoco.mjtVisFlag.mjVIS_STATIC, mujoco.mjtVisFlag.mjVIS_TEXTURE):
            self.scene_option.flags[flag] = True

    # ----------------------------------------------------------------------------------------- geometry
    def pose(self, data: mujoco.MjData | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The camera pose ``(position (3,), R (3, 3))`` in the world, R's columns the CV camera axes.

        ``data`` gives the pose after ``mj_forward``; without it the model's pose is used, which is
        valid only for a camera fixed to the world body (raises ``InvalidInputError`` otherwise).
        """
        cam = self.camera_id
        if data is not None:
            data = as_mj_data(data, self.model)
            pos = np.array(data.cam_xpos[cam])
            mat = np.array(data.cam_xmat[cam]).reshape(3, 3)
        elif (
            self.model.cam_bodyid[cam] == 0
            and self.model.cam_mode[cam] == mujoco.mjtCamLight.mjCAMLIGHT_FIXED
        ):
            pos = np.array(self.model.cam_pos[cam])
            mat = np.empty(9)
            mujoco.mju_quat2Mat(mat, self.model.cam_quat[cam])
            mat = mat.reshape(3, 3)
        else:
            raise InvalidInputError(
                f"camera {self.model.camera(cam).name!r} moves with a body; pass data for its pose"
            )
        return pos, mat * np.array([1.0, -1.0, -1.0])

    def to_camera_frame(self, points_world: npt.ArrayLike, data: mujoco.MjData | None = None) -> np.ndarray:
        """World points ``(..., 3)`` m → CV camera-frame points ``(..., 3)`` m; z is the depth."""
        p = as_float_array(points_world, "points_world")
        if p.shape[-1:] != (3,):
            raise InvalidInputError(f"points must have shape (..., 3), got {p.shape}")
        pos, rot = self.pose(data)
        return (p - pos) @ rot

    def project(self, points_world: npt.ArrayLike, data: mujoco.MjData | None = None) -> np.ndarray:
        """World points ``(..., 3)`` m → pixel coordinates ``(..., 2)`` as (u = column, v = row).

        In the camera's unmirrored image; ``mirror_uv(uv, W)`` gives them in delivered frames when
        :attr:`mirror` is True.

        Points behind the camera project to NaN. See :meth:`pose` for ``data``.
        """
        pc = self.to_camera_frame(points_world, data)
        uv = self.intrinsics.project(pc)
        uv[pc[..., 2] <= 0] = np.nan
        return uv

    # -------------------------------------------------------------------------------------------- render
    @property
    def renderer(self) -> mujoco.Renderer:
        """The underlying ``mujoco.Renderer`` (its scene flags set for a Kinect); raises once closed."""
        if self._renderer is None:
            raise HimError("the KinectCamera is closed; create a new one to render")
        return self._renderer

    def _render_ideal(
        self, data: mujoco.MjData, rgb: bool, rows: slice = slice(None), cols: slice = slice(None)
    ) -> tuple[np.ndarray | None, np.ndarray]:
        """Colour (or None) and metric depth; the depth is NaN where no surface is hit within ``rows``
        and ``cols`` (the part that will be used), the far plane elsewhere."""
        r = self.renderer
        data = as_mj_data(data, self.model)
        r.update_scene(data, self.camera_id, self.scene_option)
        r.enable_depth_rendering()
        depth = r.render()
        r.disable_depth_rendering()
        part = depth[rows, cols]
        np.copyto(part, np.float32(np.nan), where=part >= self.far_m * (1 - _NO_HIT_FRACTION))
        colour = r.render() if rgb else None
        return colour, depth

    def _cropped(self, origin: tuple[int, int], shape: tuple[int, int]) -> CameraIntrinsics:
        """``self.intrinsics.cropped(origin, shape)``, the last few kept (the hand moves little)."""
        key = (*origin, *shape)
        k = self._crop_cameras.pop(key, None) or self.intrinsics.cropped(origin, shape)
        self._crop_cameras[key] = k
        while len(self._crop_cameras) > 4 * _CROP_CACHE:
            self._crop_cameras.popitem(last=False)
        return k

    def _sense(self, depth_ideal: np.ndarray, intrinsics: CameraIntrinsics) -> np.ndarray:
        """The sensor model on an ideal depth image (NaN = no hit) of camera ``intrinsics``."""
        if self.noise is None:
            with np.errstate(invalid="ignore"):
                mm = np.rint(np.nan_to_num(depth_ideal, nan=0.0) * 1000.0)
            return np.clip(mm, 0, np.iinfo(np.uint16).max).astype(np.uint16)
        if intrinsics == self.intrinsics and self._simulator is not None:
            return self._simulator(depth_ideal, self.rng)
        # A crop: one simulator per crop position, the last few kept (the hand moves little).
        key = (
            intrinsics.width,
            intrinsics.height,
            round(self.intrinsics.cx - intrinsics.cx),
            round(self.intrinsics.cy - intrinsics.cy),
        )
        sim = self._crop_simulators.pop(key, None) or KinectDepthSimulator(intrinsics, self.noise)
        self._crop_simulators[key] = sim
        while len(self._crop_simulators) > _CROP_CACHE:
            self._crop_simulators.popitem(last=False)
        return sim(depth_ideal, self.rng)

    def render(self, data: mujoco.MjData, rgb: bool = True) -> KinectFrame:
        """Render one full frame of ``data`` (after ``mj_forward``); see :class:`KinectFrame`."""
        colour, depth = self._render_ideal(data, rgb)
        mm = self._sense(depth, self.intrinsics)
        if self.mirror:
            colour = None if colour is None else mirror_image(colour)
            depth, mm = mirror_image(depth), mirror_image(mm)
        return KinectFrame(colour, depth, mm)

    def render_crop(
        self,
        data: mujoco.MjData,
        center_world: npt.ArrayLike | None = None,
        size: int = 200,
        rgb: bool = True,
    ) -> KinectCrop:
        """The ``size`` × ``size`` sample centred on the projection of ``center_world``.

        Args:
            center_world: (3,) world point in metres; ``None`` takes the ``palm_center`` site of ``data``.
            size: crop side in pixels (the paper's 200).

        MuJoCo renders the whole frame; the sensor model runs on the crop only (with a margin of half
        its correlation window), with the crop's intrinsics. Its projector shadows then see only the
        crop: an occluder outside the crop, on the projector's side, casts no shadow into it (none in
        the desk scene, where the hand is nearest). With ``mirror`` the crop is cut from the mirrored
        frame around the mirrored centre (``origin`` and ``center_uv`` in that frame).

        Raises:
            InvalidInputError: if ``center_world`` is not 3 finite numbers or projects behind the
                camera, if ``center_world`` is ``None`` and the model has no ``palm_center`` site, or if
                ``size`` is not a positive integer.
        """
        data = as_mj_data(data, self.model)
        size = check_count(size, "crop size")
        if center_world is None:
            if self._palm_site is None:
                self._palm_site = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, "palm_center")
            site = self._palm_site
            if site < 0:
                raise InvalidInputError("the model has no site 'palm_center'; pass center_world")
            center = np.array(data.site_xpos[site])
        else:
            center = as_float_array(center_world, "center_world")
            if center.shape != (3,) or not np.all(np.isfinite(center)):
                raise InvalidInputError(
                    f"center_world must be 3 finite numbers (metres), got {center_world!r}"
                )
        u, v = self.project(center, data)
        if not (np.isfinite(u) and np.isfinite(v)):
            raise InvalidInputError(f"center_world {center.tolist()} is behind the camera")
        # The crop's rows and columns (as crop_around cuts them) and the sensor model's margin.
        h, w = self.intrinsics.shape
        m = self.noise.window_px // 2 if self.noise is not None else 0
        r0, c0 = math.floor(v + 0.5) - size // 2, math.floor(u + 0.5) - size // 2
        rows = slice(max(r0 - m, 0), max(min(r0 + size + m, h), 0))
        cols = slice(max(c0 - m, 0), max(min(c0 + size + m, w), 0))
        colour, depth = self._render_ideal(data, rgb, rows, cols)
        depth_crop, origin = crop_around(depth, (u, v), size, fill=np.nan)
        rgb_crop = crop_around(colour, (u, v), size)[0] if colour is not None else None
        # The sensor model sees the part of the crop inside the image, with a margin for its correlation
        # window so that the crop's edges read as in the full frame; outside the image it reads nothing.
        r0, c0 = origin
        rs, re, cs, ce = max(r0, 0), min(r0 + size, h), max(c0, 0), min(c0 + size, w)
        depth_mm = np.zeros((size, size), np.uint16)
        if re - rs >= 2 and ce - cs >= 2:
            ms, me, ns, ne = max(rs - m, 0), min(re + m, h), max(cs - m, 0), min(ce + m, w)
            inside = self._cropped((ms, ns), (me - ms, ne - ns))
            sensed = self._sense(depth[ms:me, ns:ne], inside)
            depth_mm[rs - r0 : re - r0, cs - c0 : ce - c0] = sensed[rs - ms : re - ms, cs - ns : ce - ns]
        if self.mirror:
            depth_crop, depth_mm = mirror_image(depth_crop), mirror_image(depth_mm)
            rgb_crop = None if rgb_crop is None else mirror_image(rgb_crop)
            origin, u = (r0, w - c0 - size), w - 1 - u
        k = self._cropped(origin, (size, size))
        return KinectCrop(rgb_crop, depth_crop, depth_mm, origin, (float(u), float(v)), k)

    def render_segmentation(self, data: mujoco.MjData) -> np.ndarray:
        """(H, W) int32 id of the geom seen at each pixel, −1 where no geom is hit (ground-truth masks).

        In the camera's unmirrored image, like :meth:`project`; ``mirror_image`` flips it like the
        delivered frames when :attr:`mirror` is True.
        """
        r = self.renderer
        data = as_mj_data(data, self.model)
        r.update_scene(data, self.camera_id, self.scene_option)
        r.enable_segmentation_rendering()
        try:
            seg = r.render()
        finally:
            r.disable_segmentation_rendering()
        ids = np.ascontiguousarray(seg[..., 0])
        ids[seg[..., 1] != mujoco.mjtObj.mjOBJ_GEOM] = -1
        return ids

    # ------------------------------------------------------------------------------------------ lifetime
    def close(self) -> None:
        """Free the renderer and its OpenGL context; further renders raise :class:`HimError`."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __enter__(self) -> KinectCamera:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
