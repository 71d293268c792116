"""Per-frame ground truth of the desk scene: part labels, 21 hand keypoints, palm centre, ideal depth.

Everything comes from MuJoCo itself: the part label of a pixel from its segmentation render (the geom
seen at the pixel, mapped to a part by the body that owns the geom), the keypoints from forward
kinematics (``data.xpos`` of the finger bodies, after ``mj_kinematics`` / ``mj_forward``), and their
visibility from the ideal depth buffer rendered with the same camera.

**Parts** (:data:`PART_NAMES`, the value of a label pixel): 0 background (desk, wall, floor, nothing
hit), 1 body (the demonstrator's arm, torso and head, geoms whose name starts with ``person_``, and the
hand model's forearm), 2 palm (``hand_root``: palm, thenar, hypothenar, wrist), 3 thumb (its
metacarpal included), 4 index, 5 middle, 6 ring, 7 little, 8 object (every geom of a motion object).

**Keypoints** (:data:`KEYPOINT_NAMES`, the order of the field's 21-point hand data sets): the wrist
(origin of ``hand_root``, the wrist crease), then per finger from the thumb to the little finger four
points from proximal to distal. For the thumb they are CMC, MCP, IP (the origins of the thumb's
metacarpal, proximal and distal bodies, which sit on the joint axes) and the tip; for the fingers MCP,
PIP, DIP and the tip. A tip is the distal end of the axis of the distal phalanx capsule, inside the
finger one radius short of its surface.

**Visibility** (occlusion from the depth buffer and the labels): a keypoint is visible when it
projects inside the image, the pixel shows the keypoint's own part (its finger; the palm too for an
MCP or the thumb's CMC; palm or arm for the wrist), and the surface seen there is no more than
:data:`OWN_PART_SLACK_M` in front of it. Keypoints lie on the bone axis, one radius behind the skin the
camera sees, and a flexed finger shows its own next phalanx in front of a joint: both count as seen,
as a pose annotator would mark them, while another finger, the object or the palm in front of a
fingertip hides it.

Frames: camera coordinates are the computer-vision frame of :class:`teleop.sim.KinectCamera` (x right,
y down, z along the optical axis, metres); pixels are (u = column, v = row). The ground truth is
computed in the camera's unmirrored image and, for a camera that delivers mirrored frames
(``KinectCamera.mirror``), flipped like its frames by :func:`mirror_truth` (u → W − 1 − u).
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

from him.depth.camera import CameraIntrinsics, crop_around
from him.errors import InvalidInputError
from teleop.sim.kinect import KinectCamera
from teleop.sim.kinect_frames import KinectCrop
from teleop.sim.mirror import mirror_image, mirror_uv
from teleop.sim.scene import OBJECT_NAMES
from teleop.sim.validation import as_mj_data, as_mj_model

__all__ = [
    "FINGERS",
    "KEYPOINT_NAMES",
    "OWN_PART_SLACK_M",
    "PART_IDS",
    "PART_NAMES",
    "FrameTruth",
    "HandTruthModel",
    "mirror_truth",
]

PART_NAMES: tuple[str, ...] = (
    "background",
    "body",
    "palm",
    "thumb",
    "index",
    "middle",
    "ring",
    "little",
    "object",
)
"""The parts of a label image; a label pixel holds the index of its part in this tuple."""
PART_IDS: dict[str, int] = {name: i for i, name in enumerate(PART_NAMES)}
"""Part name → label value."""
FINGERS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "little")
"""The fingers in keypoint order."""
_SEGMENTS: dict[str, tuple[str, str, str]] = {
    "thumb": ("thumb_metacarpal", "thumb_proximal", "thumb_distal"),
    **{f: (f"{f}_proximal", f"{f}_middle", f"{f}_distal") for f in FINGERS[1:]},
}
_JOINT_NAMES: dict[str, tuple[str, str, str, str]] = {
    "thumb": ("cmc", "mcp", "ip", "tip"),
    **{f: ("mcp", "pip", "dip", "tip") for f in FINGERS[1:]},
}
KEYPOINT_NAMES: tuple[str, ...] = ("wrist", *(f"{f}_{j}" for f in FINGERS for j in _JOINT_NAMES[f]))
"""The 21 keypoints: wrist, then thumb CMC, MCP, IP, tip, then MCP, PIP, DIP, tip of each finger."""
OWN_PART_SLACK_M = 0.03
"""Depth tolerance of the visibility test where the pixel shows the keypoint's own part, metres."""
_ROOT = "hand_root"


class FrameTruth(NamedTuple):
    """The ground truth of one frame (or crop) of the Kinect.

    Attributes:
        labels: (H, W) uint8 part of each pixel, :data:`PART_NAMES`.
        depth_ideal: (H, W) float32 noise-free depth along the optical axis, metres, NaN where nothing
            is hit (or outside the image, for a crop).
        keypoints_cam: (21, 3) float64 keypoints in camera coordinates, metres (:data:`KEYPOINT_NAMES`).
        keypoints_uv: (21, 2) float64 keypoints in pixels (u, v) of this image (crop pixels for a crop).
        visible: (21,) bool, the keypoint is inside this image and not occluded.
        palm_center_cam: (3,) float64 the ``palm_center`` site in camera coordinates, metres.
        palm_center_uv: (2,) float64 its pixel (u, v) in this image.
        intrinsics: the intrinsics of this image (a crop's own, :meth:`CameraIntrinsics.cropped`).
        origin: (row0, col0) of this image's top-left pixel in the full frame ((0, 0) for a full frame).
        camera_pos: (3,) float64 camera position in the world, metres.
        camera_rot: (3, 3) float64 rotation whose columns are the camera axes in the world.
    """

    labels: np.ndarray
    depth_ideal: np.ndarray
    keypoints_cam: np.ndarray
    keypoints_uv: np.ndarray
    visible: np.ndarray
    palm_center_cam: np.ndarray
    palm_center_uv: np.ndarray
    intrinsics: CameraIntrinsics
    origin: tuple[int, int]
    camera_pos: np.ndarray
    camera_rot: np.ndarray


def _part_of_body(model: mujoco.MjModel, body: int, objects: set[int]) -> int:
    """The part of the geoms of ``body``: its own name, or the first named ancestor that decides."""
    b = body
    while b > 0:
        name = model.body(b).name
        if b in objects:
            return PART_IDS["object"]
        if name == _ROOT:
            return PART_IDS["palm"]
        for finger, segs in _SEGMENTS.items():
            if name in segs:
                return PART_IDS[finger]
        b = int(model.body_parentid[b])
    return PART_IDS["background"]


class HandTruthModel:
    """What ground truth needs of a compiled desk scene: the geom → part table and keypoint bodies.

    Args:
        model: the compiled scene (``mujoco.MjModel`` or :class:`teleop.HandModel`) with the hand
            model's bodies (``hand_root``, ``thumb_metacarpal``, …, ``little_distal``).

    Raises:
        InvalidInputError: a model that lacks a body of the hand or the ``palm_center`` site.
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = m = as_mj_model(model)
        names = (_ROOT, *(s for segs in _SEGMENTS.values() for s in segs))
        missing = [n for n in names if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) < 0]
        if missing:
            raise InvalidInputError(f"the model lacks the hand body(ies): {', '.join(missing)}")
        self.palm_site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "palm_center")
        if self.palm_site < 0:
            raise InvalidInputError("the model has no site 'palm_center'")
        objects = {b for n in OBJECT_NAMES if (b := mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)) >= 0}
        # Geom → part, with one extra slot at the end for -1 (nothing hit).
        lut = np.zeros(m.ngeom + 1, np.uint8)
        for g in range(m.ngeom):
            name = m.geom(g).name
            if name.startswith("person_") or name == "forearm":
                lut[g] = PART_IDS["body"]
            else:
                lut[g] = _part_of_body(m, int(m.geom_bodyid[g]), objects)
        self.part_lut = lut
        # Keypoints: a body origin, or the distal end of a body's capsule axis (the tips).
        self._kp_body = np.empty(21, np.intp)
        self._kp_offset = np.zeros((21, 3))
        self.kp_radius = np.empty(21)
        # Own parts of each keypoint, as a (21, n_parts) table.
        self.kp_own = np.zeros((21, len(PART_NAMES)), bool)
        self.kp_own[0, [PART_IDS["palm"], PART_IDS["body"]]] = True
        root = m.body(_ROOT).id
        self._kp_body[0] = root
        self.kp_radius[0] = float(m.geom_size[m.geom("wrist").id, 0]) if _has_geom(m, "wrist") else 0.02
        k = 1
        for finger in FINGERS:
            segs = [m.body(s).id for s in _SEGMENTS[finger]]
            for j, b in enumerate(segs):
                self._kp_body[k] = b
                self.kp_radius[k] = _capsule(m, b)[1]
                self.kp_own[k, PART_IDS[finger]] = True
                self.kp_own[k, PART_IDS["palm"]] = j == 0
                k += 1
            tip_end, radius = _capsule(m, segs[-1])
            self._kp_body[k] = segs[-1]
            self._kp_offset[k] = tip_end
            self.kp_radius[k] = radius
            self.kp_own[k, PART_IDS[finger]] = True
            k += 1

    def labels_from_segmentation(self, geom_ids: np.ndarray) -> np.ndarray:
        """(H, W) int geom ids (−1 = nothing, :meth:`KinectCamera.render_segmentation`) → uint8 parts."""
        return self.part_lut[geom_ids]

    def keypoints_world(self, data: mujoco.MjData) -> np.ndarray:
        """(21, 3) keypoints in the world, metres, from ``data`` after forward kinematics."""
        data = as_mj_data(data, self.model)
        pos = data.xpos[self._kp_body]
        rot = data.xmat[self._kp_body].reshape(-1, 3, 3)
        return pos + np.einsum("kij,kj->ki", rot, self._kp_offset)

    def frame_truth(
        self, camera: KinectCamera, data: mujoco.MjData, crop: KinectCrop | None = None
    ) -> FrameTruth:
        """The ground truth of the full frame, or of ``crop`` (a :meth:`KinectCamera.render_crop` of the
        same ``data``, whose ideal depth it reuses).

        Renders MuJoCo's segmentation (one extra pass) and, without ``crop``, the ideal depth. For a
        camera with ``mirror`` the result is in its delivered (mirrored) frames, like ``crop``.
        """
        data = as_mj_data(data, self.model)
        mirrored = bool(getattr(camera, "mirror", False))
        full_w = camera.intrinsics.width
        labels = self.labels_from_segmentation(_segmentation(camera, data))
        if crop is None:
            depth = camera.render(data, rgb=False).depth_ideal
            depth = mirror_image(depth) if mirrored else depth
            origin = (0, 0)
            k = camera.intrinsics
        else:
            size = crop.depth_ideal.shape[0]
            depth, origin, center = crop.depth_ideal, crop.origin, crop.center_uv
            if mirrored:  # back to the unmirrored image
                depth = mirror_image(depth)
                origin = (origin[0], full_w - origin[1] - size)
                center = (full_w - 1 - center[0], center[1])
            labels = crop_around(labels, center, size, fill=PART_IDS["background"])[0]
            k = camera.intrinsics.cropped(origin, (size, size))
        pos, rot = camera.pose(data)
        kp_cam = camera.to_camera_frame(self.keypoints_world(data), data)
        palm_cam = camera.to_camera_frame(np.array(data.site_xpos[self.palm_site]), data)
        kp_uv = k.project(kp_cam)
        palm_uv = k.project(palm_cam)
        visible = _visibility(kp_cam, kp_uv, depth, labels, self.kp_own)
        truth = FrameTruth(labels, depth, kp_cam, kp_uv, visible, palm_cam, palm_uv, k, origin, pos, rot)
        return mirror_truth(truth, full_w) if mirrored else truth


_GEOM = int(mujoco.mjtObj.mjOBJ_GEOM)


def _segmentation(camera: KinectCamera, data: mujoco.MjData) -> np.ndarray:
    """(H, W) geom id seen at each pixel, −1 for none; :meth:`KinectCamera.render_segmentation`, but
    comparing the object types as integers (numpy compares an enum object element by element)."""
    r = camera.renderer
    r.update_scene(data, camera.camera_id, camera.scene_option)
    r.enable_segmentation_rendering()
    try:
        seg = r.render()
    finally:
        r.disable_segmentation_rendering()
    ids = np.ascontiguousarray(seg[..., 0])
    ids[seg[..., 1] != _GEOM] = -1
    return ids


def _has_geom(m: mujoco.MjModel, name: str) -> bool:
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name) >= 0


def _capsule(m: mujoco.MjModel, body: int) -> tuple[np.ndarray, float]:
    """The distal end of the axis of ``body``'s first capsule (body frame, m) and its radius (m)."""
    for g in range(m.body_geomadr[body], m.body_geomadr[body] + m.body_geomnum[body]):
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE:
            rot = np.empty(9)
            mujoco.mju_quat2Mat(rot, m.geom_quat[g])
            axis = rot.reshape(3, 3)[:, 2] * m.geom_size[g, 1]
            ends = (m.geom_pos[g] + axis, m.geom_pos[g] - axis)
            end = max(ends, key=lambda e: float(np.linalg.norm(e)))
            return np.array(end), float(m.geom_size[g, 0])
    raise InvalidInputError(f"body {m.body(body).name!r} has no capsule geom")


def _visibility(
    kp_cam: np.ndarray,
    kp_uv: np.ndarray,
    depth: np.ndarray,
    labels: np.ndarray,
    own: np.ndarray,
) -> np.ndarray:
    h, w = depth.shape
    with np.errstate(invalid="ignore"):
        col = np.floor(kp_uv[:, 0] + 0.5)
        row = np.floor(kp_uv[:, 1] + 0.5)
        inside = (kp_cam[:, 2] > 0) & (col >= 0) & (col < w) & (row >= 0) & (row < h)
    vis = np.zeros(len(kp_cam), bool)
    idx = np.flatnonzero(inside)
    r, c = row[idx].astype(int), col[idx].astype(int)
    z_seen, part = depth[r, c], labels[r, c]
    with np.errstate(invalid="ignore"):
        vis[idx] = np.isfinite(z_seen) & own[idx, part] & (kp_cam[idx, 2] <= z_seen + OWN_PART_SLACK_M)
    return vis


def mirror_truth(truth: FrameTruth, full_width: int) -> FrameTruth:
    """The ground truth of the left-right mirrored sensor image (u → W − 1 − u of the full frame).

    Images are flipped left-right; a crop's origin column moves to ``W − col0 − width`` of the full
    frame; pixel u becomes ``width − 1 − u``; camera x and the camera's x axis change sign, so that
    the mirrored 3-D points still project onto the mirrored pixels with the (centred) intrinsics.

    Args:
        truth: ground truth of the unmirrored image.
        full_width: width W of the full sensor frame, pixels.
    """
    k = truth.intrinsics
    r0, c0 = truth.origin
    c0m = full_width - c0 - k.width
    km = CameraIntrinsics(k.width, k.height, k.fx, k.fy, k.width - 1 - k.cx, k.cy)
    flip = np.array([-1.0, 1.0, 1.0])
    kp_uv = mirror_uv(truth.keypoints_uv, k.width)
    palm_uv = mirror_uv(truth.palm_center_uv, k.width)
    return truth._replace(
        labels=mirror_image(truth.labels),
        depth_ideal=mirror_image(truth.depth_ideal),
        keypoints_cam=truth.keypoints_cam * flip,
        keypoints_uv=kp_uv,
        palm_center_cam=truth.palm_center_cam * flip,
        palm_center_uv=palm_uv,
        intrinsics=km,
        origin=(r0, c0m),
        camera_rot=truth.camera_rot * flip,
    )
