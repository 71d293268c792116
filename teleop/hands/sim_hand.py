"""A simulated hand built from a :class:`~teleop.hands.HandDescription`: ours or any user's MJCF.

:class:`SimHand` loads the description's MJCF through ``mujoco.MjSpec`` (the file is only read),
checks the names the description gives and those it will add (:mod:`teleop.hands.mjcf_names`), adds
in memory what the description asks for, and compiles:

- a site ``teleop_<finger>_tip`` at ``body + offset`` for each fingertip named as a body;
- a body ``teleop_palm`` fixed to ``palm_body`` at ``palm_pos`` / ``palm_quat`` when the model's palm
  axes differ from ours (x distal, y radial, z dorsal); it is then the :attr:`SimHand.palm_body` (the
  compiler's ``fusestatic`` is turned off so that it survives compilation);
- with ``video=True``, a camera ``teleop_view`` on the palmar side looking at the palm (fingers up,
  thumb to the right of the picture for a right hand), a light beside it and a visual-only grey
  backdrop behind the back of the hand (no floor), all fixed to the palm frame.

Conventions of a hand of any shape:

- ``q`` is the model's whole ``qpos`` (nq,), as :class:`teleop.sim.ik.FingertipIK` uses it;
  :attr:`SimHand.joint_names` are its hinge and slide joints in ``qpos`` order.
- The hand is driven by :attr:`SimHand.actuators`: the description's list, else every position
  actuator of the model (fixed gain, affine bias ``-kp · length``, on a joint or a tendon). Their
  targets for a posture ``q`` are the actuator lengths at ``q`` (:meth:`SimHand.ctrl_from_q`: the
  joint angle times the gear, or a tendon's length).
- A position actuator on a joint whose control range reaches beyond the joint's range (in joint
  units, after the gear) is refused by default, as :class:`teleop.HandModel` refuses it;
  ``wide_ctrl="clip"`` instead narrows the control range, in the compiled model in memory, to the
  joint's range (the user's MJCF stays as it is).
- The rest posture :attr:`SimHand.rest_q` is the description's ``rest_key`` keyframe, else the
  keyframe ``"rest"`` if the model has one, else every limited 1-dof joint at the midpoint of its
  range (other joints at ``qpos0``); it is clipped to the joint ranges.
- :meth:`SimHand.step` checks the state as :meth:`teleop.HandModel.step` does (the same
  :func:`teleop.sim.hand.step_checked`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal

import mujoco
import numpy as np
import numpy.typing as npt

from him._validation import check_positive, format_choices
from him.errors import DataFormatError, InvalidInputError
from teleop.hands.description import HandDescription, resolve_hand
from teleop.hands.mjcf_names import PALM_FRAME, PREFIX, VIEW_CAMERA, check_mjcf_names
from teleop.sim.ik import FingertipIK
from teleop.sim.physics import check_ctrl_ranges, limited_joints, step_checked
from teleop.sim.validation import as_float_array

__all__ = ["PREFIX", "VIEW_CAMERA", "SimHand"]

_T = mujoco.mjtTrn
_JOINT_TRN = (int(_T.mjTRN_JOINT), int(_T.mjTRN_JOINTINPARENT))
_ONE_DOF = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))


def _is_position(m: mujoco.MjModel, a: int) -> bool:
    """A position servo: fixed gain kp, affine bias (0, -kp, 0), on a joint or a tendon."""
    kp = m.actuator_gainprm[a, 0]
    return (
        int(m.actuator_gaintype[a]) == int(mujoco.mjtGain.mjGAIN_FIXED)
        and int(m.actuator_biastype[a]) == int(mujoco.mjtBias.mjBIAS_AFFINE)
        and kp > 0
        and abs(m.actuator_biasprm[a, 1] + kp) <= 1e-9 * kp
        and m.actuator_biasprm[a, 0] == 0
        and int(m.actuator_dyntype[a])
        in (int(mujoco.mjtDyn.mjDYN_NONE), int(mujoco.mjtDyn.mjDYN_FILTEREXACT))
        and int(m.actuator_trntype[a]) in (*_JOINT_TRN, int(_T.mjTRN_TENDON))
    )


class SimHand:
    """A MuJoCo hand described by a hand TOML file, ready for fingertip IK and simulation.

    Args:
        hand: a :class:`HandDescription`, a built-in name (``"human"``, ``"robot"``) or the path of a
            ``.toml`` description (:func:`teleop.hands.resolve_hand`).
        video: add a camera :data:`~teleop.hands.mjcf_names.VIEW_CAMERA`, a light and a backdrop for
            rendering.
        timestep: physics time step in seconds; ``None`` keeps the model's.
        wide_ctrl: ``"refuse"`` (default) or ``"clip"``: what to do with a position actuator whose
            control range reaches beyond its joint's range (module docstring).

    Raises:
        InvalidInputError: an unknown hand name, a bad ``timestep`` or ``wide_ctrl``, a model that
            already has a name this class would add, or (with ``"refuse"``) a control range wider than its
            joint's.
        DataFormatError: a bad description file, an MJCF that MuJoCo cannot load or compile, or a
            description naming a body, site, keyframe or actuator the MJCF lacks (the message lists
            what the model has).

    Attributes:
        description: the :class:`HandDescription`.
        spec, model, data: the ``mujoco.MjSpec``, the compiled ``mujoco.MjModel`` and its ``MjData``.
        fingers: the human fingers with a fingertip of their own, thumb first.
        tip_sites: the fingertip site names, one per finger of :attr:`fingers`.
        palm_body: the body of the palm frame (the IK root).
        joint_names: the hinge and slide joints, ``qpos`` order; ``qpos_adr`` their ``qpos`` indices.
        joint_range: (n_joints, 2) their ranges, radians (metres for slide joints); ±inf if unlimited.
        actuators: the actuator names the hand is driven by; ``actuator_ids`` their ids.
        ctrl_range: (n_actuators, 2) their control ranges (the joint's range, after the gear, when not
            ``ctrllimited``; ±inf for an unlimited tendon).
        actuator_joint: actuator name → the joint it drives, for the actuators on a joint.
        rest_q: (nq,) the rest posture.
        camera: :data:`~teleop.hands.mjcf_names.VIEW_CAMERA`, or ``None`` without ``video``.
    """

    def __init__(
        self,
        hand: HandDescription | str | Path,
        *,
        video: bool = False,
        timestep: float | None = None,
        wide_ctrl: Literal["refuse", "clip"] = "refuse",
    ) -> None:
        if wide_ctrl not in ("refuse", "clip"):
            raise InvalidInputError(f"wide_ctrl must be 'refuse' or 'clip', got {wide_ctrl!r}")
        if not isinstance(video, bool):
            raise InvalidInputError(f"video must be True or False, got {video!r}")
        ts = None if timestep is None else check_positive(timestep, "timestep")
        self.description = desc = resolve_hand(hand)
        try:
            self.spec = spec = mujoco.MjSpec.from_file(str(desc.mjcf))
        except ValueError as e:
            raise DataFormatError(f"{desc.mjcf}: MuJoCo cannot load this MJCF file: {e}") from None
        check_mjcf_names(desc, spec, video)
        self.palm_body, self.tip_sites = self._add_frames(spec)
        self.camera = self._add_view(spec) if video else None
        if ts is not None:
            spec.option.timestep = ts
        try:
            self.model: mujoco.MjModel = spec.compile()
        except ValueError as e:
            raise DataFormatError(f"{desc.mjcf}: MuJoCo cannot compile this model: {e}") from None
        self.data = mujoco.MjData(self.model)
        self._scratch = mujoco.MjData(self.model)
        self.fingers = desc.fingers
        self._joints()
        self._actuators(wide_ctrl)
        self.rest_q = self._rest()
        self._palm_id = self.model.body(self.palm_body).id
        self._tip_ids = np.array([self.model.site(s).id for s in self.tip_sites])
        self.reset()

    # -- building ----------------------------------------------------------------------------------
    def _add_frames(self, spec: mujoco.MjSpec) -> tuple[str, tuple[str, ...]]:
        desc = self.description
        tips = []
        for t in desc.fingertips:
            if t.site is not None:
                tips.append(t.site)
            else:
                name = f"{PREFIX}{t.finger}_tip"
                spec.body(t.body).add_site(name=name, pos=list(t.offset), size=[0.003, 0, 0], group=4)
                tips.append(name)
        palm = desc.palm_body
        if desc.palm_pos is not None or desc.palm_quat is not None:
            spec.compiler.fusestatic = False
            spec.body(palm).add_body(
                name=PALM_FRAME,
                pos=list(desc.palm_pos or (0.0, 0.0, 0.0)),
                quat=list(desc.palm_quat or (1.0, 0.0, 0.0, 0.0)),
            )
            palm = PALM_FRAME
        return palm, tuple(tips)

    def _add_view(self, spec: mujoco.MjSpec) -> str:
        """Camera, light and backdrop in the palm frame, sized by the hand length."""
        length = self.description.length_m
        body = spec.body(self.palm_body)
        mid = 0.5 * length
        # Camera axes in the palm frame: image x radial (thumb right), image y distal, looking dorsally
        # (a half turn about (1, 1, 0)). The light beside it; the backdrop behind the back of the hand.
        h = float(np.sqrt(0.5))
        body.add_camera(name=VIEW_CAMERA, pos=[mid, 0, -1.8 * length], quat=[0, h, h, 0], fovy=45.0)
        grey = [0.8, 0.8, 0.8]
        body.add_light(
            name=PREFIX + "light", pos=[mid, 0.6 * length, -1.8 * length], dir=[0, -0.3, 1], diffuse=grey
        )
        body.add_geom(name=PREFIX + "backdrop", type=mujoco.mjtGeom.mjGEOM_BOX, pos=[mid, 0, 0.5 * length],
                      size=[1.5 * length, 1.5 * length, 0.001], rgba=[0.55, 0.57, 0.6, 1], contype=0,
                      conaffinity=0, density=0, group=1)  # fmt: skip
        g = spec.visual.global_
        g.offwidth, g.offheight = max(g.offwidth, 640), max(g.offheight, 480)
        return VIEW_CAMERA

    def _joints(self) -> None:
        m = self.model
        ids = [j for j in range(m.njnt) if int(m.jnt_type[j]) in _ONE_DOF]
        self.joint_names: tuple[str, ...] = tuple(m.joint(j).name or f"#{j}" for j in ids)
        self.qpos_adr = m.jnt_qposadr[ids].copy()
        limited = m.jnt_limited[ids].astype(bool)[:, None]
        self.joint_range = np.where(limited, m.jnt_range[ids], [-np.inf, np.inf])
        self._limited = limited_joints(m)

    def _actuators(self, wide_ctrl: str) -> None:
        m, desc = self.model, self.description
        if desc.actuators is not None:
            ids = [m.actuator(a).id for a in desc.actuators]
        else:
            ids = [a for a in range(m.nu) if _is_position(m, a)]
        self.actuator_ids = np.array(ids, dtype=int)
        self.actuators: tuple[str, ...] = tuple(m.actuator(a).name or f"#{a}" for a in ids)
        ctrl = np.tile([-np.inf, np.inf], (len(ids), 1))
        joint_of: dict[str, str] = {}
        rows, jrange = [], []
        for k, a in enumerate(ids):
            gear = m.actuator_gear[a, 0]
            if int(m.actuator_trntype[a]) in _JOINT_TRN:
                j = int(m.actuator_trnid[a, 0])
                joint_of[self.actuators[k]] = m.joint(j).name or f"#{j}"
                lim = np.sort(m.jnt_range[j] * gear) if m.jnt_limited[j] else np.array([-np.inf, np.inf])
                if m.jnt_limited[j] and _is_position(m, a):
                    rows.append(k)
                    jrange.append(lim)
            else:
                t = int(m.actuator_trnid[a, 0])
                lim = (
                    np.sort(m.tendon_range[t] * gear) if m.tendon_limited[t] else np.array([-np.inf, np.inf])
                )
            ctrl[k] = m.actuator_ctrlrange[a] if m.actuator_ctrllimited[a] else lim
        if rows and wide_ctrl == "refuse":
            check_ctrl_ranges(
                [self.actuators[k] for k in rows],
                np.array(jrange),
                ctrl[rows],
                hint=f'mend the MJCF (e.g. inheritrange="1"), or pass wide_ctrl="clip" to narrow it in '
                f"memory (hand {desc.name!r}, {desc.mjcf.name})",
            )
        for k, lim in zip(rows, jrange, strict=True):
            ctrl[k] = np.clip(ctrl[k], *lim)
            if m.actuator_ctrllimited[ids[k]]:
                m.actuator_ctrlrange[ids[k]] = ctrl[k]
        self.ctrl_range = ctrl
        self.actuator_joint: Mapping[str, str] = MappingProxyType(joint_of)

    def _rest(self) -> np.ndarray:
        m = self.model
        name = self.description.rest_key or "rest"
        key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, name)
        self._rest_key = key if key >= 0 else None
        if key >= 0:
            q = m.key_qpos[key].copy()
        else:
            q = m.qpos0.copy()
            finite = np.all(np.isfinite(self.joint_range), axis=1)
            q[self.qpos_adr[finite]] = self.joint_range[finite].mean(axis=1)
        q[self.qpos_adr] = np.clip(q[self.qpos_adr], self.joint_range[:, 0], self.joint_range[:, 1])
        return q

    # -- state -------------------------------------------------------------------------------------
    @property
    def length_m(self) -> float:
        """The hand length in metres (from the description)."""
        return self.description.length_m

    def _check_q(self, q: npt.ArrayLike, what: str) -> np.ndarray:
        a = as_float_array(q, what)
        if a.shape != (self.model.nq,):
            raise InvalidInputError(
                f"{what} must have shape ({self.model.nq},) (the model's qpos), got {a.shape}"
            )
        if not np.all(np.isfinite(a)):
            i = int(np.flatnonzero(~np.isfinite(a))[0])
            raise InvalidInputError(f"{what} has {a[i]} at qpos index {i}; values must be finite")
        return a

    def q(self) -> np.ndarray:
        """The current ``qpos``, (nq,) copy."""
        return self.data.qpos.copy()

    def ctrl_from_q(self, q: npt.ArrayLike) -> np.ndarray:
        """Actuator targets that hold posture ``q`` ((nq,)): (n_actuators,) actuator lengths at ``q``."""
        d = self._scratch
        d.qpos[:] = self._check_q(q, "q")
        mujoco.mj_fwdPosition(self.model, d)
        return d.actuator_length[self.actuator_ids].copy()

    def reset(self) -> None:
        """Reset the simulation to the rest posture, at rest, with the actuators holding it."""
        if self._rest_key is None:
            mujoco.mj_resetData(self.model, self.data)
        else:
            mujoco.mj_resetDataKeyframe(self.model, self.data, self._rest_key)
        self.data.qpos[:] = self.rest_q
        self.data.qvel[:] = 0.0
        if self.actuators:
            self.data.ctrl[self.actuator_ids] = np.clip(self.ctrl_from_q(self.rest_q), *self.ctrl_range.T)
        mujoco.mj_forward(self.model, self.data)

    def set_q(self, q: npt.ArrayLike) -> None:
        """Set ``qpos`` (nq,) kinematically, hinge and slide joints clipped to their ranges, at rest."""
        a = self._check_q(q, "q").copy()
        a[self.qpos_adr] = np.clip(a[self.qpos_adr], self.joint_range[:, 0], self.joint_range[:, 1])
        self.data.qpos[:] = a
        self.data.qvel[:] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def set_ctrl(self, ctrl: npt.ArrayLike) -> None:
        """Actuator targets, (n_actuators,) in :attr:`actuators` order, clipped to :attr:`ctrl_range`.

        Raises:
            InvalidInputError: the hand has no actuators, or ``ctrl`` is not one finite number per
                actuator (the message names the actuator).
        """
        if not self.actuators:
            raise InvalidInputError(
                f"hand {self.description.name!r} has no position actuators; name them in [hand] actuators"
            )
        a = as_float_array(ctrl, "ctrl")
        if a.shape != (len(self.actuators),):
            raise InvalidInputError(
                f"ctrl must have shape ({len(self.actuators)},), one target per actuator of "
                f"{format_choices(self.actuators)}; got {a.shape}"
            )
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise InvalidInputError(
                f"ctrl has {a[bad[0]]} for actuator {self.actuators[bad[0]]!r}; must be finite"
            )
        self.data.ctrl[self.actuator_ids] = np.clip(a, self.ctrl_range[:, 0], self.ctrl_range[:, 1])

    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` steps and check the state (:func:`teleop.sim.hand.step_checked`).

        Raises:
            InvalidInputError: ``n`` is not a positive integer.
            SimulationError: a MuJoCo warning, a non-finite state, or a joint more than
                :data:`teleop.sim.hand.LIMIT_TOLERANCE` outside its range (the message names it).
        """
        step_checked(self.model, self.data, n, joints=self._limited)

    # -- kinematics --------------------------------------------------------------------------------
    def palm_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """World pose of the palm frame: position (3,) metres and rotation (3, 3)."""
        return self.data.xpos[self._palm_id].copy(), self.data.xmat[self._palm_id].reshape(3, 3).copy()

    def tip_positions_palm(self, q: npt.ArrayLike | None = None) -> np.ndarray:
        """Fingertip positions in the palm frame, (n_tips, 3) metres, at ``q`` (default: the current one)."""
        d = self.data
        if q is not None:
            d = self._scratch
            d.qpos[:] = self._check_q(q, "q")
            mujoco.mj_kinematics(self.model, d)
        r = d.xmat[self._palm_id].reshape(3, 3)
        return (d.site_xpos[self._tip_ids] - d.xpos[self._palm_id]) @ r

    def make_ik(self, **kwargs: Any) -> FingertipIK:
        """A :class:`teleop.sim.ik.FingertipIK` on this hand's tips, palm and rest posture.

        Args:
            **kwargs: further arguments of :class:`~teleop.sim.ik.FingertipIK` (``dt``, costs, …).
        """
        kwargs.setdefault("rest_q", self.rest_q)
        return FingertipIK(self.model, tip_sites=self.tip_sites, root=self.palm_body, **kwargs)
