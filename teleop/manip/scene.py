"""The hand of the manipulation scene: any described hand, resized, with its palm fixed palm-up.

:class:`SceneHand` is a :class:`teleop.hands.SimHand` whose MjSpec is edited before compilation:

- **Size.** ``scale`` multiplies every position and size below the hand's top body (the child of the
  world that carries the palm): body and joint positions, geom positions, sizes and ``fromto``, site
  positions, mesh scales, and explicit masses (× scale³) and inertias (× scale⁵). Joint ranges and
  actuator gains are unchanged. :attr:`SceneHand.length_m` is the description's length × ``scale``.
- **Pose.** The top body is placed so that the palm frame (x distal, y radial, z dorsal) lies at
  :data:`PALM_POS` in the world with the palm facing up: x along world +x, z (dorsal) along world −z.
  With the palm up, gravity presses a held object towards the palm, and an object the fingers let go
  of falls into the palm instead of out of the hand, as in the usual in-hand manipulation benchmarks.
  The palm must be fixed: a hand with a joint between the world and its palm is refused.
- **Extras.** A callback adds the motion's object (:mod:`teleop.manip.objects`) to the same spec.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np

from him._validation import check_positive
from him.errors import InvalidInputError
from teleop.hands.description import HandDescription
from teleop.hands.sim_hand import SimHand

__all__ = ["PALM_POS", "PALM_QUAT", "SCALE_RANGE", "SceneHand", "check_scale", "palm_matrix", "palm_to_world"]

PALM_POS = np.array([0.0, 0.0, 0.2])
"""World position of the palm frame's origin (the wrist end of the palm), metres."""
PALM_QUAT = np.array([0.0, 1.0, 0.0, 0.0])
"""World orientation of the palm frame (w, x, y, z): a half turn about x, palm (−z) facing up."""
SCALE_RANGE = (0.85, 1.15)
"""Accepted ``hand_scale``: uniform size factor of the hand."""


def palm_to_world(pos: np.ndarray, quat: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A palm-frame pose → the world pose: position (3,) m and quaternion (4,) (w, x, y, z)."""
    r = np.empty(9)
    mujoco.mju_quat2Mat(r, PALM_QUAT)
    p = PALM_POS + r.reshape(3, 3) @ np.asarray(pos, dtype=float)
    q = np.empty(4)
    mujoco.mju_mulQuat(q, PALM_QUAT, np.array([1.0, 0, 0, 0]) if quat is None else np.asarray(quat, float))
    return p, q


def palm_matrix() -> np.ndarray:
    """(3, 3) rotation of the palm frame in the world (columns: the palm axes in world coordinates)."""
    r = np.empty(9)
    mujoco.mju_quat2Mat(r, PALM_QUAT)
    return r.reshape(3, 3)


def check_scale(value: object) -> float:
    """``hand_scale`` within :data:`SCALE_RANGE`, else :class:`InvalidInputError`."""
    s = check_positive(value, "hand_scale")  # type: ignore[arg-type]
    lo, hi = SCALE_RANGE
    if not lo <= s <= hi:
        raise InvalidInputError(
            f"hand_scale must be within {lo}–{hi} (1.0 = the hand as described), got {value!r}"
        )
    return s


def _chain(spec: mujoco.MjSpec, name: str) -> list[mujoco.MjsBody]:
    """The palm body and its ancestors up to the child of the world, palm first."""
    out, b = [], spec.body(name)
    while b is not None and b.name != "world":
        out.append(b)
        b = b.parent
    return out


def _scale_below(top: mujoco.MjsBody, s: float) -> None:
    def elements(body: mujoco.MjsBody) -> None:
        for g in body.geoms:
            g.size = np.asarray(g.size) * s
            g.pos = np.asarray(g.pos) * s
            if np.all(np.isfinite(g.fromto)):
                g.fromto = np.asarray(g.fromto) * s
            if g.mass > 0:
                g.mass = g.mass * s**3
        for site in body.sites:
            site.pos = np.asarray(site.pos) * s
        for j in body.joints:
            j.pos = np.asarray(j.pos) * s
        if body.explicitinertial:
            body.mass = body.mass * s**3
            body.inertia = np.asarray(body.inertia) * s**5
            body.ipos = np.asarray(body.ipos) * s

    elements(top)
    for child in top.find_all(mujoco.mjtObj.mjOBJ_BODY):
        child.pos = np.asarray(child.pos) * s
        elements(child)


class SceneHand(SimHand):
    """A :class:`SimHand` resized and posed palm-up for the manipulation scene (module docstring).

    Args:
        hand: a :class:`HandDescription`, ``"human"``, ``"robot"`` or a ``.toml`` path.
        scale: uniform size factor (:data:`SCALE_RANGE`).
        extras: called with the spec after the hand is placed, to add the object.
        video: add the view camera, light and backdrop of :class:`SimHand`.
        timestep: physics time step, s.

    Raises:
        InvalidInputError: as :class:`SimHand`, or a hand whose palm moves (a joint above it).
    """

    def __init__(
        self,
        hand: HandDescription | str | Path,
        *,
        scale: float = 1.0,
        extras: Callable[[mujoco.MjSpec], None] | None = None,
        video: bool = False,
        timestep: float | None = None,
    ) -> None:
        self.scale = float(scale)
        self._extras = extras
        super().__init__(hand, video=video, timestep=timestep)

    @property
    def length_m(self) -> float:
        """The hand length in metres: the description's × :attr:`scale`."""
        return self.description.length_m * self.scale

    def _add_frames(self, spec: mujoco.MjSpec) -> tuple[str, tuple[str, ...]]:
        palm, tips = super()._add_frames(spec)
        chain = _chain(spec, palm)
        moving = [b.name for b in chain if len(b.joints) > 0 or b.mocap]
        if moving:
            raise InvalidInputError(
                f"hand {self.description.name!r}: the manipulation scene fixes the palm in the world, but "
                f"body {moving[0]!r} above the palm has a joint or is a mocap body"
            )
        top = chain[-1]
        if self.scale != 1.0:
            _scale_below(top, self.scale)
            for mesh in spec.meshes:
                mesh.scale = np.asarray(mesh.scale) * self.scale
        m = spec.compile()
        d = mujoco.MjData(m)
        mujoco.mj_kinematics(m, d)
        pid, tid = m.body(palm).id, m.body(top.name).id
        # world <- top' = world <- palm' . (world <- palm)^-1 . world <- top
        inv = np.empty(4)
        mujoco.mju_negQuat(inv, d.xquat[pid])
        rel_q = np.empty(4)
        mujoco.mju_mulQuat(rel_q, inv, d.xquat[tid])
        rel_p = np.empty(3)
        mujoco.mju_rotVecQuat(rel_p, d.xpos[tid] - d.xpos[pid], inv)
        new_q = np.empty(4)
        mujoco.mju_mulQuat(new_q, PALM_QUAT, rel_q)
        new_p = np.empty(3)
        mujoco.mju_rotVecQuat(new_p, rel_p, PALM_QUAT)
        top.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT
        top.quat = new_q
        top.pos = PALM_POS + new_p
        if self._extras is not None:
            self._extras(spec)
        return palm, tips
