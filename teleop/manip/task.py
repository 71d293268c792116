"""One motion performed on its physical object by one hand: :class:`ManipulationTask`.

The task's model is the hand (:class:`teleop.manip.scene.SceneHand`: the described hand, resized,
palm fixed palm-up in the world) plus the motion's object (:mod:`teleop.manip.objects`) with the
contact settings of :mod:`teleop.manip.contact`. Controls are the hand's position-actuator targets;
the physics runs ``substeps = physics_hz / control_hz`` checked steps per control tick
(:func:`teleop.sim.physics.step_checked`: a MuJoCo warning or a non-finite state raises
:class:`him.errors.SimulationError`). The demonstrated fingertip and object paths
(:class:`teleop.manip.demo.Demonstration`) are the reference of the expert and of the success
criteria (:mod:`teleop.manip.success`).

Randomisation in :meth:`ManipulationTask.reset` (``rng`` given; none without it):

- hand joints: rest posture + N(0, :data:`JOINT_NOISE`) rad, clipped to the joint ranges;
- free object: start position + U(±:data:`POS_NOISE`) m per axis, orientation turned by
  U(±:data:`ANGLE_NOISE`) rad about a random axis;
- jointed object: its joint + U(±:data:`ANGLE_NOISE`) rad (hinge, screw) or U(±:data:`POS_NOISE`) m
  (slide); a locked object's fixture lock (:mod:`teleop.manip.objects`) holds that start angle.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import numpy.typing as npt

from him._validation import check_positive
from him.errors import InvalidInputError
from him.motions import Motion, get_motion
from teleop.hands.description import HandDescription, resolve_hand
from teleop.hands.sim_hand import VIEW_CAMERA
from teleop.manip.actuation import tune_servos
from teleop.manip.contact import apply_options
from teleop.manip.demo import Demonstration
from teleop.manip.objects import (
    FIXTURE_LOCK,
    LOCKED_OBJECTS,
    OBJECT_BODY,
    OBJECT_HOLDER,
    WELD,
    ObjectPlan,
    add_object,
    joint_values,
    plan_object,
)
from teleop.manip.outcome import Outcome
from teleop.manip.pads import Pad, add_pad_sites, find_pads
from teleop.manip.reach import REACH_TOL, GripSetup
from teleop.manip.scene import SceneHand, check_scale
from teleop.manip.tick import Tick
from teleop.sim.physics import check_timestep, limited_joints
from teleop.sim.validation import as_float_array

__all__ = ["ANGLE_NOISE", "JOINT_NOISE", "POS_NOISE", "REACH_TOL", "ManipulationTask"]

JOINT_NOISE = 0.02
POS_NOISE = 0.001
ANGLE_NOISE = np.deg2rad(3.0)
_STATE = mujoco.mjtState.mjSTATE_INTEGRATION
_FLOAT64 = np.dtype(np.float64)


def _check_motion(motion: object) -> Motion:
    if isinstance(motion, Motion):
        return motion
    if isinstance(motion, (bool, float)) or not isinstance(motion, (int, np.integer, str)):
        raise InvalidInputError(f"motion must be a motion id 0-9 or a name, got {motion!r}")
    return get_motion(int(motion) if isinstance(motion, np.integer) else motion)


class ManipulationTask(GripSetup, Tick, Outcome):
    """One motion performed on its physical object by one hand, at a fixed physics and control rate.

    Args:
        hand: ``"human"``, ``"robot"``, the path of a hand ``.toml`` or a :class:`HandDescription`.
        motion: motion id 0–9 or name (:func:`him.motions.get_motion`).
        hand_scale: uniform size factor of the hand, 0.85–1.15: every length of its model (module
            :mod:`teleop.manip.scene`) and of its demonstration; the object keeps its real size.
        physics_hz: physics rate, Hz (time step within :data:`teleop.sim.physics.TIMESTEP_RANGE`).
        control_hz: control rate, Hz; ``physics_hz / control_hz`` must be an integer.
        settle_s: seconds simulated after the primitive ends.
        stiff_servos: tune the hand's servos in the scene (:func:`teleop.manip.actuation.tune_servos`:
            stiff, critically damped, force-limited, weight compensated); ``False`` keeps the servos of
            the hand's MJCF (the default: the grip expert succeeds on more motions with them, see
            ``benchmarks/bench_manip.py --stiff``).

    Raises:
        InvalidInputError: an unknown motion or hand (the message lists the valid ones), a bad rate,
            scale or ``settle_s``, or a hand whose fingertips cannot reach the object's grip (the
            message names the finger(s) and the distance).

    Attributes:
        model, data: the MuJoCo model (hand + object) and its data.
        motion, hand_name, n_joints, n_act, ctrl_low, ctrl_high, tip_names, control_dt, substeps,
        duration, episode_s, camera: as named (all fixed at construction).
        hand: the :class:`SceneHand` of ``model``; ``ik_hand`` the same hand without the object (for IK).
        demo: the :class:`Demonstration`; ``object_plan`` the object's :class:`ObjectPlan`.
        expert_targets: (n_ticks + 1, n_tips, 3) the grip strategy's fingertip targets at the ticks
            ``k · control_dt`` (:mod:`teleop.manip.grip`); ``expert_weights`` (n_ticks + 1, n_tips)
            how much of each target is the grip (and follows the object).
    """

    def __init__(
        self,
        hand: str | Path | HandDescription = "human",
        motion: int | str | Motion = 0,
        *,
        hand_scale: float = 1.0,
        physics_hz: float = 500.0,
        control_hz: float = 100.0,
        settle_s: float = 0.5,
        stiff_servos: bool = False,
    ) -> None:
        self.motion = _check_motion(motion)
        desc = resolve_hand(hand)
        scale = check_scale(hand_scale)
        physics_hz = check_positive(physics_hz, "physics_hz")
        control_hz = check_positive(control_hz, "control_hz")
        ts = check_timestep(1.0 / physics_hz, "1 / physics_hz")
        ratio = physics_hz / control_hz
        if ratio < 1 or abs(ratio - round(ratio)) > 1e-9:
            raise InvalidInputError(
                f"physics_hz / control_hz must be a whole number >= 1, got {physics_hz:g} / {control_hz:g}"
            )
        settle = (
            float(settle_s) if isinstance(settle_s, (int, float)) and not isinstance(settle_s, bool) else -1.0
        )
        if not (np.isfinite(settle) and settle >= 0):
            raise InvalidInputError(f"settle_s must be a number of seconds >= 0, got {settle_s!r}")
        if not isinstance(stiff_servos, (bool, np.bool_)):
            raise InvalidInputError(f"stiff_servos must be True or False, got {stiff_servos!r}")
        self.stiff_servos = bool(stiff_servos)
        self.substeps = round(ratio)
        self.control_dt = 1.0 / control_hz
        self.pads: tuple[Pad, ...] = find_pads(SceneHand(desc, scale=scale))
        self.ik_hand = SceneHand(desc, scale=scale, extras=lambda spec: add_pad_sites(spec, self.pads))
        self.hand_name = desc.name
        self.demo = Demonstration(self.ik_hand, self.motion)
        self.object_plan: ObjectPlan = plan_object(self.demo)
        self.duration = self.demo.duration
        self.episode_s = self.duration + settle

        idle = self._idle_bodies()

        def extras(spec: mujoco.MjSpec) -> None:
            apply_options(spec, ts)
            if stiff_servos:
                tune_servos(spec, self.ik_hand.tip_sites, self.ik_hand.rest_q)
            add_object(spec, self.object_plan)
            for body in idle:
                spec.add_exclude(bodyname1=OBJECT_BODY, bodyname2=body)

        self.hand = SceneHand(desc, scale=scale, extras=extras, video=True, timestep=ts)
        self.model: mujoco.MjModel = self.hand.model
        self.data: mujoco.MjData = self.hand.data
        self._check_reach()
        self._initial_state: np.ndarray | None = None
        self._layout()
        self.reset()

    # -- construction ------------------------------------------------------------------------------
    def _layout(self) -> None:
        m, h = self.model, self.hand
        self.n_joints = len(self.ik_hand.joint_names)
        self._nq, self._nv = self.ik_hand.model.nq, self.ik_hand.model.nv
        self._qadr = h.qpos_adr[: self.n_joints]
        self._dadr = np.array([m.jnt_dofadr[m.joint(n).id] for n in self.ik_hand.joint_names], dtype=int)
        self._act = h.actuator_ids
        self.n_act = len(self._act)
        self.ctrl_low = h.ctrl_range[:, 0].astype(np.float64).copy()
        self.ctrl_high = h.ctrl_range[:, 1].astype(np.float64).copy()
        self.tip_names = tuple(h.tip_sites)
        self.camera = VIEW_CAMERA
        self._body = m.body(OBJECT_BODY).id
        self._palm = m.body(h.palm_body).id
        self._pad_bodies = np.array([m.body(p.body).id for p in self.pads])
        self._pad_centres = np.array([p.centre for p in self.pads])
        self._obj_geoms = np.flatnonzero(m.geom_bodyid == self._body)
        self._weld = m.equality(WELD).id if self.object_plan.kind == "free" else -1
        self._lock = m.equality(FIXTURE_LOCK).id if self.object_plan.name in LOCKED_OBJECTS else -1
        self._holds = np.array([e for e in (self._weld, self._lock) if e >= 0], dtype=int)
        self._mocap = int(m.body_mocapid[m.body(OBJECT_HOLDER).id]) if self._weld >= 0 else -1
        j = int(m.body_jntadr[self._body])
        self._obj_qadr = int(m.jnt_qposadr[j])
        self._obj_dadr = int(m.jnt_dofadr[j])
        self._limited = limited_joints(m)
        self._rest_ctrl = h.ctrl_from_q(h.rest_q)
        t = np.arange(int(np.ceil(self.episode_s / self.control_dt - 1e-9)) + 1) * self.control_dt
        self._demo_t = t
        self._demo_pose = self.demo.object(t)
        self._demo_value = joint_values(self.object_plan, self._demo_pose, self.demo)
        self._views()

    # -- episode -----------------------------------------------------------------------------------
    def reset(
        self,
        rng: np.random.Generator | None = None,
        hand_state: tuple[npt.ArrayLike, npt.ArrayLike, npt.ArrayLike] | None = None,
    ) -> None:
        """t = 0, hand at rest, object at its start pose (module docstring for the randomisation).

        Args:
            rng: the randomisation's generator, or None for the nominal start.
            hand_state: ``(qpos, qvel, ctrl)`` of :meth:`hand_state` (a task on the same hand) to put
                the hand in instead of the rest: the state of ``reset(rng)`` then
                ``set_hand_state(*hand_state)``, the same draws from ``rng``, with one forward pass.

        Raises:
            InvalidInputError: ``rng`` is neither ``None`` nor a ``numpy.random.Generator``, or a
                ``hand_state`` of wrong shapes or with non-finite values.
        """
        if rng is not None and not isinstance(rng, np.random.Generator):
            raise InvalidInputError(f"rng must be a numpy.random.Generator or None, got {type(rng).__name__}")
        carried = None if hand_state is None else self._check_hand_state(*hand_state)
        m, d, h = self.model, self.data, self.hand
        self._reset_data()
        q = h.rest_q.copy()
        if rng is not None:
            q[self._qadr] += rng.normal(0.0, JOINT_NOISE, self.n_joints)
        if carried is None:
            q[self._qadr] = np.clip(
                q[self._qadr], h.joint_range[: self.n_joints, 0], h.joint_range[: self.n_joints, 1]
            )
            d.qpos[: self._nq] = q[: self._nq]
            d.ctrl[self._act] = np.clip(h.ctrl_from_q(q), self.ctrl_low, self.ctrl_high)
        else:  # the hand's part of the rest state would be overwritten: only its draws are made
            d.qpos[: self._nq], d.qvel[: self._nv] = carried[0], carried[1]
            # np.clip(ctrl, low, high) without its wrappers: the same choices at ties (±0 included)
            d.ctrl[self._act] = np.minimum(np.maximum(carried[2], self.ctrl_low), self.ctrl_high)
        plan = self.object_plan
        if plan.kind == "free":
            pos, quat = m.body_pos[self._body].copy(), m.body_quat[self._body].copy()
            if rng is not None:
                pos += rng.uniform(-POS_NOISE, POS_NOISE, 3)
                axis = rng.normal(size=3)
                dq = np.empty(4)
                norm = math.sqrt(axis.dot(axis))  # np.linalg.norm's arithmetic, without its checks
                mujoco.mju_axisAngle2Quat(dq, axis / norm, rng.uniform(-ANGLE_NOISE, ANGLE_NOISE))
                mujoco.mju_mulQuat(quat, dq, quat.copy())
            d.qpos[self._obj_qadr : self._obj_qadr + 3] = pos
            d.qpos[self._obj_qadr + 3 : self._obj_qadr + 7] = quat
            d.mocap_pos[self._mocap], d.mocap_quat[self._mocap] = pos, quat
            d.eq_active[self._weld] = 1
        elif rng is not None:
            noise = POS_NOISE if plan.kind == "slide" else ANGLE_NOISE
            d.qpos[self._obj_qadr] = rng.uniform(-noise, noise)
            if plan.kind == "screw":
                d.qpos[self._obj_qadr + 1] = d.qpos[self._obj_qadr] * m.eq_data[0, 1]
        if self._lock >= 0:
            m.eq_data[self._lock, 0] = d.qpos[self._obj_qadr]
        mujoco.mj_forward(m, d)
        self._n_hist, self._failure = 0, None
        self._extremes[:] = 0.0
        self._refresh(record=True)

    @property
    def t(self) -> float:
        """Seconds since the last reset."""
        return float(self.data.time)

    # -- observations ------------------------------------------------------------------------------
    def joint_pos(self) -> np.ndarray:
        """The hand's 1-dof joint positions, (n_joints,) rad (m for slides)."""
        return self.data.qpos[self._qpos_at].copy()

    def joint_vel(self) -> np.ndarray:
        """The hand's 1-dof joint velocities, (n_joints,) rad/s."""
        return self.data.qvel[self._qvel_at].copy()

    def tips_palm(self) -> np.ndarray:
        """Fingertip positions, (n_tips, 3) palm frame, m (order :attr:`tip_names`)."""
        return self.hand.tip_positions_palm()

    def pad_positions(self) -> np.ndarray:
        """The pads' centres of curvature (:mod:`teleop.manip.pads`), (n_tips, 3) palm frame, m."""
        d = self.data
        p, r = self._palm_frame()
        rot = d.xmat[self._pad_bodies].reshape(-1, 3, 3)
        world = d.xpos[self._pad_bodies] + np.einsum("nij,nj->ni", rot, self._pad_centres)
        return (world - p) @ r

    def _palm_frame(self) -> tuple[np.ndarray, np.ndarray]:
        d = self.data
        return d.xpos[self._palm], d.xmat[self._palm].reshape(3, 3)

    def object_pose(self) -> np.ndarray:
        """The object's body pose, (7,) palm frame: position m + quaternion (w, x, y, z)."""
        return self._pose.copy()

    def object_velocity(self) -> np.ndarray:
        """The object's velocity at its centre of mass, (6,) palm frame: linear m/s, angular rad/s."""
        return self._object_vel.copy()

    def target_tips(self, t: npt.ArrayLike) -> np.ndarray:
        """The demonstrated (retargeted) fingertip path at times ``t`` (n,) s: (n, n_tips, 3) m."""
        return self.demo.tips(t)

    def target_object(self, t: npt.ArrayLike) -> np.ndarray:
        """The demonstrated object path at times ``t`` (n,) s: (n, 7) palm frame."""
        return self.demo.object(t)

    def demo_object_pose(self, k: int) -> np.ndarray:
        """The demonstrated object pose at control tick ``k`` (clipped to the episode), (7,) palm frame."""
        return self._demo_pose[min(max(int(k), 0), len(self._demo_pose) - 1)].copy()

    def phase(self) -> float:
        """``t / duration`` clipped to [0, 1]."""
        return min(max(float(self.data.time) / self.duration, 0.0), 1.0)

    # -- hand state --------------------------------------------------------------------------------
    def hand_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The hand's (qpos (nq_hand,), qvel (nv_hand,), ctrl (n_act,)) copies."""
        d = self.data
        return d.qpos[: self._nq].copy(), d.qvel[: self._nv].copy(), d.ctrl[self._act].copy()

    def set_hand_state(self, qpos: npt.ArrayLike, qvel: npt.ArrayLike, ctrl: npt.ArrayLike) -> None:
        """Set the hand's state from :meth:`hand_state` of a task on the same hand.

        Raises:
            InvalidInputError: wrong shapes or non-finite values.
        """
        parts = self._check_hand_state(qpos, qvel, ctrl)
        d = self.data
        d.qpos[: self._nq], d.qvel[: self._nv] = parts[0], parts[1]
        d.ctrl[self._act] = np.clip(parts[2], self.ctrl_low, self.ctrl_high)
        mujoco.mj_forward(self.model, d)
        self._refresh()

    def _check_hand_state(
        self, qpos: npt.ArrayLike, qvel: npt.ArrayLike, ctrl: npt.ArrayLike
    ) -> list[np.ndarray]:
        """The arrays of a hand state of :meth:`hand_state`'s shapes, checked finite."""
        parts = []
        for name, v, n in (("qpos", qpos, self._nq), ("qvel", qvel, self._nv), ("ctrl", ctrl, self.n_act)):
            a = v if type(v) is np.ndarray and v.dtype is _FLOAT64 else as_float_array(v, name)
            if a.shape != (n,) or not np.isfinite(a).all():
                raise InvalidInputError(
                    f"{name} must be ({n},) finite numbers (this hand's), got shape {a.shape}"
                )
            parts.append(a)
        return parts

    def _reset_data(self) -> None:
        """The data's state as ``mj_resetData`` leaves it (its warnings cleared), from a copy of the
        integration state taken at construction: the derived quantities are left to the forward pass."""
        if self._initial_state is None:
            scratch = mujoco.MjData(self.model)
            mujoco.mj_resetData(self.model, scratch)
            self._initial_state = np.empty(mujoco.mj_stateSize(self.model, _STATE))
            mujoco.mj_getState(self.model, scratch, self._initial_state, _STATE)
        mujoco.mj_setState(self.model, self.data, self._initial_state, _STATE)
        self._warnings[:] = 0
        self._warning_info[:] = 0
