"""The physical objects of the ten motions, moved only through contact.

Sizes are those of ``sim_assets/objects.xml`` (density 1000 kg/m³). Each object's body frame at the
start is the demonstrated start pose (:meth:`teleop.manip.demo.Demonstration.object`, palm frame), so
that :meth:`ManipulationTask.object_pose` and the demonstrated path compare directly. Axes below are
read off the demonstrated path (the rotation axis of its quaternions, the direction of its travel).

========== ======== =====================================================================================
motion      object   how it is held in the scene
========== ======== =====================================================================================
pinch       bead     free sphere (r 6 mm), held by a soft weld at its start pose until the grasp closes
dyn. tripod pen      free capsule (r 4.5 mm, 131 mm + caps), weld until the grasp, then carried
squeeze     bulb     free ellipsoid (17.5 × 17.5 × 22.5 mm), weld until the grasp
twiddle     nut      hex prism (14 mm across flats, 8 mm) on a screw along its axis: a hinge and a slide
                     coupled by a joint equality (pitch 1.25 mm, M8), flats facing the thumb and index
rock        lid      disc (r 25 mm, 12 mm) on a damped hinge about the demonstrated axis, which passes
                     through the middle of the 29 mm chord the fingers hold (the lid lies beyond it,
                     away from the palm)
radial_roll thread   capsule (r 0.5 mm, 59 mm) on a hinge about its own axis, fixed in the world: the
                     thumb sliding along the index rolls it
index_roll  bead     free sphere, weld until the grasp, then rolled along the index
full_roll   ball     free sphere (r 15 mm), weld until the grasp, then rolled across the fingers
rotary_step dial     disc (r 17.5 mm, 15 mm) on a damped hinge with friction about its axis
linear_step pencil   capsule (r 3.5 mm, 163 mm + caps) on a damped slide with friction along the
                     demonstrated travel (free, it would leave between the pads at the first re-grip);
                     it lies along its travel, its palm-side end 10 mm past the grip
========== ======== =====================================================================================

The lid and the dial (:data:`LOCKED_OBJECTS`) are held until the grasp too, by a fixture lock: a joint
equality (:data:`FIXTURE_LOCK`) keeps the hinge at its start angle, released as the weld below. The
fingers reach these objects along the retargeted path, which for the robot hand sweeps across them:
unlocked, its index pushed the lid 55° and its thumb turned the dial −45° before the grip closed (robot
hand: rock failed with shape 0.17, rotary_step with the dial at −7°; locked, rock succeeds with shape
0.54 and the dial ends at 34°, shape 0.36, the rest being the lone press of :mod:`teleop.manip.grip`;
the human-like hand keeps its rotary_step). The thread and the nut are not locked: the thread rolls from
the first touch (locked, its shape fell from 0.94 to 0.61 on the robot hand) and a locked nut gained no
success.

Free objects need the weld because nothing holds them before the fingers close; it is switched off
from the grasp time (:data:`teleop.manip.demo.GRIP_TAU`) once the hand's grip is established
(:func:`teleop.manip.contact.grip_established`: two hand bodies pressing with balanced forces) or at
the latest :data:`~teleop.manip.contact.GRIP_DEADLINE` later, from when only contacts hold the
object. (Released at the grasp time itself, a bulb whose fingers had arrived before the thumb was
pushed out by their unbalanced press: robot hand, progress 0.15 against 0.86 now.) The scene
lies in a box (floor at :data:`FLOOR_Z`, 0.1 m under the palm, 340 mm square, clear walls and lid
:data:`BOX_TOP_Z`, 20 mm thick against tunnelling; strong rolling friction): a dropped or flung object
stays in the scene. The box collides with the object only (:data:`BOX_BIT`), and it is wide and high
enough that no object starts in a wall or the lid (the 140 mm pen held by the robot hand reaches 0.3 m
high). Jointed
objects' weight is carried by their fixture (``gravcomp``: MuJoCo's friction loss is a soft
constraint under which gravity would make them creep); their damping and friction loss keep them
where the fingers leave them. Larger friction losses (0.02–0.08 N·m on the dial, lid and nut, a
detent-like hold against the returning fingers) were measured with the grip expert on both built-in
hands: no motion gained a success and the human-like hand's twiddle lost its own, so the small
values stay.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from teleop.manip.contact import contact_settings
from teleop.manip.demo import Demonstration
from teleop.manip.scene import palm_to_world

__all__ = [
    "BOX_TOP_Z",
    "FIXTURE_LOCK",
    "FLOOR_Z",
    "FREE_OBJECTS",
    "LOCKED_OBJECTS",
    "OBJECT_BODY",
    "OBJECT_HOLDER",
    "ObjectPlan",
    "add_object",
    "joint_values",
    "plan_object",
]

OBJECT_BODY = "manip_object"
"""Name of the object's body in the task's model."""
OBJECT_HOLDER = "manip_holder"
"""Name of the mocap body the start weld ties a free object to."""
WELD = "manip_start_weld"
FIXTURE_LOCK = "manip_fixture_lock"
"""Name of the joint equality that holds a locked object's hinge at its start angle until the grasp."""
LOCKED_OBJECTS = ("lid", "dial")
"""Jointed objects held by :data:`FIXTURE_LOCK` until the grip (module docstring)."""
FLOOR_Z = 0.1
"""World height of the tray's floor, metres (the palm is at :data:`teleop.manip.scene.PALM_POS`)."""
TRAY_CENTRE_X, TRAY_HALF = 0.10, 0.17
"""The box around the hand: centre x and half width (m)."""
BOX_TOP_Z = 0.45
"""World height of the box's clear lid, metres."""
BOX_BIT = 1 << 4
"""Collision bit of the box: its geoms collide with the object only (the object has bits 1 and this),
never with the hand, whose fingers may reach past a wall or the lid at rest."""
FREE_OBJECTS = ("bead", "pen", "bulb", "ball")
_G = mujoco.mjtGeom
_RGBA = {
    "bead": (0.12, 0.30, 0.85, 1),
    "pen": (0.10, 0.20, 0.60, 1),
    "bulb": (0.15, 0.65, 0.25, 1),
    "nut": (0.30, 0.45, 0.70, 1),
    "lid": (0.10, 0.60, 0.60, 1),
    "thread": (0.15, 0.65, 0.25, 1),
    "ball": (0.15, 0.55, 0.90, 1),
    "dial": (0.10, 0.20, 0.60, 1),
    "pencil": (0.15, 0.65, 0.25, 1),
}
_HEX = [
    (0.00808, 0, -0.004), (0.00404, 0.007, -0.004), (-0.00404, 0.007, -0.004),
    (-0.00808, 0, -0.004), (-0.00404, -0.007, -0.004), (0.00404, -0.007, -0.004),
    (0.00808, 0, 0.004), (0.00404, 0.007, 0.004), (-0.00404, 0.007, 0.004),
    (-0.00808, 0, 0.004), (-0.00404, -0.007, 0.004), (0.00404, -0.007, 0.004),
]  # fmt: skip
SCREW_PITCH = 0.00125
"""Lead of the nut's screw, metres per turn."""
LID_RADIUS, LID_CHORD_HALF = 0.025, 0.0146
PENCIL_HALF, PENCIL_LEAD = 0.0815, 0.010
_NEQDATA = mujoco.mjNEQDATA


@dataclass
class GeomPlan:
    """One geom in the object's body frame."""

    type: int
    size: tuple[float, ...]
    pos: np.ndarray = field(default_factory=lambda: np.zeros(3))
    quat: np.ndarray = field(default_factory=lambda: np.array([1.0, 0, 0, 0]))
    mesh: bool = False
    collide: bool = True
    rgba: tuple[float, ...] | None = None


@dataclass
class ObjectPlan:
    """A motion's object: body pose (palm frame), joints and geoms (body frame).

    Attributes:
        name: the object (``"bead"`` …).
        kind: ``"free"``, ``"hinge"``, ``"screw"`` or ``"slide"``.
        pos, quat: (3,) m and (4,) the start pose in the palm frame.
        axis: (3,) unit, the joint axis in the body frame (hinge, screw, slide), else zeros.
        radius: m, the object's radius about its axis or its sphere (for the success criteria).
        geoms: the geoms.
        damping, frictionloss, armature: of the object's joint(s).
    """

    name: str
    kind: str
    pos: np.ndarray
    quat: np.ndarray
    axis: np.ndarray
    radius: float
    geoms: list[GeomPlan]
    damping: float = 0.0
    frictionloss: float = 0.0
    armature: float = 0.0


def _quat_z_to(z: np.ndarray, x: np.ndarray | None = None) -> np.ndarray:
    """Quaternion of a frame whose z axis is ``z`` (and x axis ``x`` made orthogonal, if given)."""
    z = z / np.linalg.norm(z)
    if x is None:
        x = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0.0, 1, 0])
    x = x - (x @ z) * z
    x /= np.linalg.norm(x)
    mat = np.column_stack([x, np.cross(z, x), z])
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, mat.ravel())
    return q


def _rotation_axis(quats: np.ndarray) -> np.ndarray:
    """Palm-frame axis of the largest rotation of ``quats`` (n, 4) from the first."""
    inv = np.empty(4)
    mujoco.mju_negQuat(inv, quats[0])
    best, axis = 0.0, np.array([0.0, 0, 1])
    for q in quats:
        rel = np.empty(4)
        mujoco.mju_mulQuat(rel, q, inv)
        v = rel[1:] * np.sign(rel[0] or 1.0)
        if np.linalg.norm(v) > best:
            best, axis = float(np.linalg.norm(v)), v / np.linalg.norm(v)
    return axis


def _to_body(q0: np.ndarray, v: np.ndarray) -> np.ndarray:
    inv, out = np.empty(4), np.empty(3)
    mujoco.mju_negQuat(inv, q0)
    mujoco.mju_rotVecQuat(out, v, inv)
    return out


def plan_object(demo: Demonstration) -> ObjectPlan:
    """The object of ``demo``'s motion, placed and shaped (module docstring)."""
    name = demo.motion.object
    t = np.linspace(0.0, demo.duration, 201)
    path = demo.object(t)
    p0, q0 = path[0, :3].copy(), path[0, 3:].copy()
    tips = demo.tips(demo.t_grip)[0]
    thumb = tips[0] - demo.object(demo.t_grip)[0, :3]
    rgba = _RGBA[name]
    z = np.zeros(3)
    if name in ("bead", "ball"):
        r = 0.006 if name == "bead" else 0.015
        return ObjectPlan(name, "free", p0, q0, z, r, [GeomPlan(int(_G.mjGEOM_SPHERE), (r,), rgba=rgba)])
    if name == "pen":
        return ObjectPlan(
            name, "free", p0, q0, z, 0.0045, [GeomPlan(int(_G.mjGEOM_CAPSULE), (0.0045, 0.0655))]
        )
    if name == "bulb":
        return ObjectPlan(
            name, "free", p0, q0, z, 0.0175, [GeomPlan(int(_G.mjGEOM_ELLIPSOID), (0.0175, 0.0175, 0.0225))]
        )
    axis_palm = _rotation_axis(path[:, 3:])
    axis = _to_body(q0, axis_palm)
    if name == "nut":
        u = _to_body(q0, thumb)
        u -= (u @ axis) * axis
        gq = _quat_z_to(axis, np.cross(u, axis))  # y (across flats) along the thumb direction
        g = GeomPlan(int(_G.mjGEOM_MESH), (), quat=gq, mesh=True)
        return ObjectPlan(name, "screw", p0, q0, axis, 0.007, [g], 2e-4, 1e-4, 1e-6)
    if name == "thread":
        g = GeomPlan(int(_G.mjGEOM_CAPSULE), (0.0005, 0.0295), quat=_quat_z_to(axis))
        return ObjectPlan(name, "hinge", p0, q0, axis, 0.0005, [g], 1e-6, 0.0, 1e-8)
    if name == "dial":
        gq = _quat_z_to(axis)
        marker = GeomPlan(
            int(_G.mjGEOM_BOX), (0.005, 0.0015, 0.0005), collide=False, rgba=(0.35, 0.9, 0.2, 1)
        )
        rz = np.empty(9)
        mujoco.mju_quat2Mat(rz, gq)
        marker.pos, marker.quat = rz.reshape(3, 3) @ np.array([0.011, 0, 0.0078]), gq
        g = GeomPlan(int(_G.mjGEOM_CYLINDER), (0.0175, 0.0075), quat=gq)
        return ObjectPlan(name, "hinge", p0, q0, axis, 0.0175, [g, marker], 2e-3, 1e-3, 1e-6)
    if name == "lid":
        u = _to_body(q0, thumb)
        u -= (u @ axis) * axis
        e = np.cross(axis, u / np.linalg.norm(u))
        palm_side = _to_body(q0, np.array([0.05, 0.0, 0.0]) - p0)
        e = -e if e @ palm_side > 0 else e
        off = np.sqrt(LID_RADIUS**2 - LID_CHORD_HALF**2)
        g = GeomPlan(int(_G.mjGEOM_CYLINDER), (LID_RADIUS, 0.006), pos=off * e, quat=_quat_z_to(axis))
        return ObjectPlan(name, "hinge", p0, q0, axis, LID_CHORD_HALF, [g], 2e-3, 1e-3, 1e-6)
    # pencil: slide along the travel
    travel = path[:, :3] - p0
    v_palm = travel[np.argmax(np.linalg.norm(travel, axis=1))]
    v = _to_body(q0, v_palm / np.linalg.norm(v_palm))
    g = GeomPlan(
        int(_G.mjGEOM_CAPSULE),
        (0.0035, PENCIL_HALF),
        pos=-(PENCIL_HALF - PENCIL_LEAD) * v,
        quat=_quat_z_to(v),
    )
    return ObjectPlan(name, "slide", p0, q0, v, 0.0035, [g], 2.0, 0.1, 0.0)


def _add_box(spec: mujoco.MjSpec) -> None:
    """The floor and the clear walls and lid of the box the scene lies in (module docstring)."""
    cx, half, top, t = TRAY_CENTRE_X, TRAY_HALF, BOX_TOP_Z, 0.02
    kw = {
        "contype": BOX_BIT,
        "conaffinity": BOX_BIT,
        "priority": 2,
        "condim": 6,
        "friction": [1.0, 0.05, 0.02],
        "group": 1,
        "type": mujoco.mjtGeom.mjGEOM_BOX,
    }
    mid, h = 0.5 * (FLOOR_Z + top), 0.5 * (top - FLOOR_Z)
    wide = [half + 2 * t, half + 2 * t, t]
    spec.worldbody.add_geom(name="manip_floor", pos=[cx, 0, FLOOR_Z - t], size=wide,
                            rgba=[0.35, 0.37, 0.4, 1], **kw)  # fmt: skip
    clear = [0.8, 0.9, 1.0, 0.0]
    spec.worldbody.add_geom(name="manip_lid", pos=[cx, 0, top + t], size=wide,
                            rgba=clear, **kw)  # fmt: skip
    for k, (x, y, sx, sy) in enumerate(
        [
            (cx + half + t, 0, t, half),
            (cx - half - t, 0, t, half),
            (cx, half + t, half, t),
            (cx, -half - t, half, t),
        ]
    ):
        spec.worldbody.add_geom(name=f"manip_wall_{k}", pos=[x, y, mid], size=[sx, sy, h], rgba=clear, **kw)


def add_object(spec: mujoco.MjSpec, plan: ObjectPlan) -> None:
    """Add ``plan``'s body, joints, geoms (and, for a free object, the holder and its weld; for a locked
    one, its fixture lock) to ``spec``."""
    pos, quat = palm_to_world(plan.pos, plan.quat)
    body = spec.worldbody.add_body(name=OBJECT_BODY, pos=pos, quat=quat)
    if plan.kind == "free":
        body.add_freejoint(name=OBJECT_BODY + "_free")
    else:
        # the fixture holds it: the box's walls (the 170 mm pencil reaches one) must not block it
        spec.add_exclude(bodyname1="world", bodyname2=OBJECT_BODY)
        body.gravcomp = 1.0  # the fixture carries the weight: MuJoCo's friction loss would let it creep
        kw = {"damping": plan.damping, "frictionloss": plan.frictionloss, "armature": plan.armature}
        slide, hinge = mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_HINGE
        if plan.kind in ("hinge", "screw"):
            body.add_joint(name=OBJECT_BODY + "_hinge", type=hinge, axis=plan.axis, **kw)
        if plan.kind in ("slide", "screw"):
            body.add_joint(name=OBJECT_BODY + "_slide", type=slide, axis=plan.axis, **kw)
        if plan.kind == "screw":
            data = np.zeros(_NEQDATA)
            data[1] = SCREW_PITCH / (2 * np.pi)
            spec.add_equality(
                type=mujoco.mjtEq.mjEQ_JOINT,
                name1=OBJECT_BODY + "_slide",
                name2=OBJECT_BODY + "_hinge",
                data=data,
            )
        if plan.name in LOCKED_OBJECTS:  # q_hinge = data[0], set to the start angle at reset
            spec.add_equality(
                name=FIXTURE_LOCK, type=mujoco.mjtEq.mjEQ_JOINT, name1=OBJECT_BODY + "_hinge",
                data=np.zeros(_NEQDATA), solref=[0.004, 1.0],
            )  # fmt: skip
    if plan.name == "nut":
        spec.add_mesh(name="manip_hex_nut", uservert=np.array(_HEX).ravel())
    for k, g in enumerate(plan.geoms):
        kw = (
            {**contact_settings(plan.name), "contype": 1 | BOX_BIT, "conaffinity": 1 | BOX_BIT}
            if g.collide
            else {"contype": 0, "conaffinity": 0}
        )
        geom = body.add_geom(
            name=f"{OBJECT_BODY}_{k}", type=g.type, pos=g.pos, quat=g.quat,
            density=1000.0 if g.collide else 0.0,
            rgba=list(g.rgba or _RGBA[plan.name]), group=2, **kw,
        )  # fmt: skip
        if g.size:
            geom.size = list(g.size) + [0.0] * (3 - len(g.size))
        if g.mesh:
            geom.meshname = "manip_hex_nut"
    _add_box(spec)
    if plan.kind == "free":
        spec.worldbody.add_body(name=OBJECT_HOLDER, mocap=True, pos=pos, quat=quat)
        spec.add_equality(
            name=WELD, type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY, name1=OBJECT_HOLDER,
            name2=OBJECT_BODY, solref=[0.004, 1.0], data=_weld_data(),
        )  # fmt: skip


def _weld_data() -> np.ndarray:
    """Weld data: anchor 0, relative pose identity (the bodies coincide), torque scale 1."""
    data = np.zeros(_NEQDATA)
    data[6], data[10] = 1.0, 1.0
    return data


def joint_values(plan: ObjectPlan, poses: np.ndarray, demo: Demonstration) -> np.ndarray | None:
    """The demonstrated joint value (hinge rad / slide m) of object poses (n, 7) palm frame, None if free.

    The thread is rolled without slipping: its angle is the demonstrated one × the demonstrated radius
    (1 % of the human hand size, × scale) over the thread's radius.
    """
    if plan.kind == "free":
        return None
    q0 = poses[0, 3:]
    axis = np.empty(3)
    mujoco.mju_rotVecQuat(axis, plan.axis, q0)
    if plan.kind == "slide":
        return (poses[:, :3] - poses[0, :3]) @ axis
    inv = np.empty(4)
    mujoco.mju_negQuat(inv, q0)
    out = np.empty(len(poses))
    for k, q in enumerate(poses[:, 3:]):
        rel = np.empty(4)
        mujoco.mju_mulQuat(rel, q, inv)
        out[k] = 2.0 * np.arctan2(rel[1:] @ axis, rel[0])
    if plan.name == "thread":  # rolled without slipping: demonstrated arc over the thread's radius
        out *= 0.01 * demo.human_size * demo.scale / plan.radius
    return out
