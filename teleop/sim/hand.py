"""The human-like hand in MuJoCo: loading through ``mujoco.MjSpec``, per-subject size, named access.

:class:`HandModel` compiles the desk scene (or the hand alone) with the hand rescaled to a subject's
hand length and skin tone, maps the 20 canonical joints (:data:`him.joints.CANONICAL_JOINTS`) to
MuJoCo's ``qpos``/``ctrl`` layout, and steps the physics with a check for instability.

Time steps are bounded by :data:`TIMESTEP_RANGE`, measured on this hand with implicit-fast
integration (``sim_assets/hands/human/README.md``), and :meth:`HandModel.step` reports a joint more
than :data:`LIMIT_TOLERANCE` outside its range as unstable.

The step check, the joints it watches and the refusal of control ranges wider than their joints' live
in :mod:`teleop.sim.physics`, shared with :class:`teleop.hands.SimHand`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np
import numpy.typing as npt

import sim_assets
from him._validation import check_positive, format_choices
from him.errors import DataFormatError, InvalidInputError
from him.joints import CANONICAL_JOINTS, PALM_SITE, TIP_SITES
from teleop.sim.physics import (
    check_ctrl_ranges,
    check_timestep,
    limited_joints,
    step_checked,
)
from teleop.sim.validation import as_float_array

__all__ = [
    "HAND_LENGTH_RANGE",
    "REFERENCE_HAND_LENGTH",
    "HandModel",
]

REFERENCE_HAND_LENGTH = 0.19
"""Hand length (wrist crease to middle fingertip, metres) at which ``right_hand.xml`` is written."""
HAND_LENGTH_RANGE = (0.17, 0.21)
"""Supported hand lengths in metres (adult 5th–95th percentile, roughly)."""
ROOT_BODY = "hand_root"


def _scene_path(scene: object) -> Path:
    """The MJCF file of the ``scene`` argument of :class:`HandModel`."""
    if scene is True:
        return sim_assets.SCENE_XML
    if scene is False:
        return sim_assets.HAND_XML
    if not isinstance(scene, (str, Path)):
        raise InvalidInputError(
            f"scene must be True (desk scene), False (hand alone) or the path of an MJCF file, "
            f"got {scene!r} ({type(scene).__name__})"
        )
    path = Path(scene)
    if not path.is_file():
        raise DataFormatError(f"{path}: no such MJCF file")
    return path


def _scale_hand(spec: mujoco.MjSpec, s: float) -> None:
    """Scale every position and size below the hand root body by ``s`` (about the wrist)."""
    root = spec.body(ROOT_BODY)
    if root is None:
        raise InvalidInputError(f"the model has no body {ROOT_BODY!r}; it is not a hand of this package")

    def scale_elements(body: mujoco.MjsBody) -> None:
        for g in body.geoms:
            g.size = np.asarray(g.size) * s
            g.pos = np.asarray(g.pos) * s
            if np.all(np.isfinite(g.fromto)):
                g.fromto = np.asarray(g.fromto) * s
        for site in body.sites:
            site.pos = np.asarray(site.pos) * s
        for j in body.joints:
            j.pos = np.asarray(j.pos) * s

    scale_elements(root)
    for child in root.find_all(mujoco.mjtObj.mjOBJ_BODY):
        child.pos = np.asarray(child.pos) * s
        scale_elements(child)


def _points(points: npt.ArrayLike, name: str) -> np.ndarray:
    a = as_float_array(points, name)
    if a.shape[-1:] != (3,):
        raise InvalidInputError(f"{name} must have shape (..., 3), got {a.shape}")
    return a


class HandModel:
    """The human-like right hand, alone or in the desk scene, sized for one subject.

    Args:
        hand_length: wrist crease to middle fingertip in metres, within :data:`HAND_LENGTH_RANGE`.
            Segment lengths are anthropometric fractions of it (Buchholz et al. 1992).
        skin_rgb: skin colour, three floats in [0, 1]; ``None`` keeps the model's.
        scene: ``True`` for the desk scene with objects and Kinect camera, ``False`` for the hand
            alone, or the path of another MJCF file that contains the hand.
        timestep: physics time step in seconds within :data:`TIMESTEP_RANGE` (``None`` keeps the
            model's, 2 ms in the files of :mod:`sim_assets`, which must then lie in that range too).

    Raises:
        InvalidInputError: a hand length, skin colour or time step outside its range, a ``scene`` that
            is neither a bool nor a path, a model without the canonical joints, actuators and sites,
            or an actuator whose control range reaches beyond its joint's range.
        DataFormatError: the MJCF file of ``scene`` is missing or MuJoCo cannot load or compile it.

    Attributes:
        model, data: the compiled ``mujoco.MjModel`` and its ``mujoco.MjData``.
        joint_names: the canonical joint names; every ``q`` of this class is in this order.
        joint_range, ctrl_range: (20, 2) radians, the joints' ranges and the position actuators'
            control ranges (equal in the files of :mod:`sim_assets`; an actuator without
            ``ctrllimited`` takes its joint's range).
    """

    def __init__(
        self,
        hand_length: float = REFERENCE_HAND_LENGTH,
        *,
        skin_rgb: Sequence[float] | None = None,
        scene: bool | str | Path = True,
        timestep: float | None = None,
    ) -> None:
        lo, hi = HAND_LENGTH_RANGE
        length = check_positive(hand_length, "hand_length")
        if not lo <= length <= hi:
            raise InvalidInputError(
                f"hand_length {hand_length!r} m is outside the supported range {lo}–{hi} m"
            )
        rgb = None if skin_rgb is None else as_float_array(skin_rgb, "skin_rgb")
        if rgb is not None and (rgb.shape != (3,) or not np.all((rgb >= 0) & (rgb <= 1))):
            raise InvalidInputError(f"skin_rgb must be three values in [0, 1], got {skin_rgb!r}")
        ts = None if timestep is None else check_timestep(timestep, "timestep")
        path = _scene_path(scene)
        self.hand_length = length
        try:
            self.spec = mujoco.MjSpec.from_file(str(path))
        except ValueError as e:
            raise DataFormatError(f"{path}: MuJoCo cannot load this MJCF file: {e}") from None
        _scale_hand(self.spec, length / REFERENCE_HAND_LENGTH)
        if rgb is not None:
            skin = self.spec.material("skin")
            if skin is None:
                raise InvalidInputError(f"skin_rgb was given, but {path} has no material 'skin'")
            skin.rgba = [*rgb, 1.0]
            person = self.spec.material("person_skin")  # the demonstrator's body in the desk scene
            if person is not None:
                person.rgba = [*rgb, 1.0]
        if ts is not None:
            self.spec.option.timestep = ts
        else:
            check_timestep(self.spec.option.timestep, f"the time step of {path.name}")
        try:
            self.model: mujoco.MjModel = self.spec.compile()
        except ValueError as e:
            raise DataFormatError(f"{path}: MuJoCo cannot compile this model: {e}") from None
        self.data = mujoco.MjData(self.model)
        self.joint_names: tuple[str, ...] = CANONICAL_JOINTS
        self._index_maps()
        self.reset()

    def _index_maps(self) -> None:
        m = self.model
        missing = [n for n in CANONICAL_JOINTS if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) < 0]
        if missing:
            raise InvalidInputError(f"the model lacks canonical joint(s): {', '.join(missing)}")
        for kind, obj, names in (
            ("actuator", mujoco.mjtObj.mjOBJ_ACTUATOR, CANONICAL_JOINTS),
            ("site", mujoco.mjtObj.mjOBJ_SITE, (*TIP_SITES, PALM_SITE)),
        ):
            missing = [n for n in names if mujoco.mj_name2id(m, obj, n) < 0]
            if missing:
                raise InvalidInputError(f"the model lacks canonical {kind}(s): {', '.join(missing)}")
        jids = [m.joint(n).id for n in CANONICAL_JOINTS]
        self.qpos_adr = np.array([m.jnt_qposadr[j] for j in jids])
        self.dof_adr = np.array([m.jnt_dofadr[j] for j in jids])
        self.actuator_ids = np.array([m.actuator(n).id for n in CANONICAL_JOINTS])
        self.joint_range = m.jnt_range[jids].copy()
        limited = m.actuator_ctrllimited[self.actuator_ids].astype(bool)[:, None]
        self.ctrl_range = np.where(limited, m.actuator_ctrlrange[self.actuator_ids], self.joint_range)
        check_ctrl_ranges(
            CANONICAL_JOINTS,
            self.joint_range,
            self.ctrl_range,
            hint='write inheritrange="1" on the position actuator (a ctrlrange is not converted from '
            "degrees by MuJoCo)",
        )
        self.tip_site_ids = np.array([m.site(n).id for n in TIP_SITES])
        self.palm_site_id = m.site(PALM_SITE).id
        self.root_body_id = m.body(ROOT_BODY).id
        # Every limited hinge and slide joint of the model, for the range check of step().
        self._limited_joints = limited_joints(m)
        self._root_pos0 = m.body_pos[self.root_body_id].copy()
        self._root_quat0 = m.body_quat[self.root_body_id].copy()
        key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "rest")
        self._rest_key = key if key >= 0 else None

    # -- state -------------------------------------------------------------------------------------
    def rest_q(self) -> np.ndarray:
        """The relaxed rest posture, (20,) radians in canonical order."""
        if self._rest_key is None:
            return np.clip(np.zeros(20), self.joint_range[:, 0], self.joint_range[:, 1])
        return self.model.key_qpos[self._rest_key][self.qpos_adr].copy()

    def reset(self) -> None:
        """Reset the simulation to the rest posture, at rest, with the actuators holding it."""
        if self._rest_key is None:
            mujoco.mj_resetData(self.model, self.data)
        else:
            mujoco.mj_resetDataKeyframe(self.model, self.data, self._rest_key)
        q = self.rest_q()
        self.data.qpos[self.qpos_adr] = q
        self.data.ctrl[self.actuator_ids] = q
        mujoco.mj_forward(self.model, self.data)

    def q(self) -> np.ndarray:
        """Current joint angles, (20,) radians in canonical order."""
        return self.data.qpos[self.qpos_adr].copy()

    def _check_q(self, q: npt.ArrayLike, what: str) -> np.ndarray:
        a = as_float_array(q, what)
        if a.shape != (len(CANONICAL_JOINTS),):
            raise InvalidInputError(f"{what} must have shape (20,) in canonical joint order, got {a.shape}")
        bad = ~np.isfinite(a)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise InvalidInputError(
                f"{what} has {a[i]} for joint {CANONICAL_JOINTS[i]!r}; values must be finite"
            )
        return a

    def set_q(self, q: npt.ArrayLike, *, forward: bool = True) -> None:
        """Set the joint angles kinematically (zero velocity) and recompute positions.

        Args:
            q: (20,) radians in canonical order, clipped to ``joint_range``.
            forward: recompute positions (``mujoco.mj_forward``).

        Raises:
            InvalidInputError: ``q`` is not 20 finite numbers (the message names the joint).
        """
        a = self._check_q(q, "q")
        self.data.qpos[self.qpos_adr] = np.clip(a, self.joint_range[:, 0], self.joint_range[:, 1])
        self.data.qvel[self.dof_adr] = 0.0
        if forward:
            mujoco.mj_forward(self.model, self.data)

    def set_ctrl(self, q_target: npt.ArrayLike) -> None:
        """Position-actuator targets, (20,) radians in canonical order, clipped to ``ctrl_range``.

        Raises:
            InvalidInputError: ``q_target`` is not 20 finite numbers (the message names the joint).
        """
        a = self._check_q(q_target, "q_target")
        self.data.ctrl[self.actuator_ids] = np.clip(a, self.ctrl_range[:, 0], self.ctrl_range[:, 1])

    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` time steps (``n`` a positive integer).

        After the ``n`` steps the state is checked: MuJoCo's warnings of the steps, a finite state, and
        every limited joint within :data:`LIMIT_TOLERANCE` of its range. The state is left as it is
        when the check fails (call :meth:`reset` to start again).

        Raises:
            InvalidInputError: ``n`` is not a positive integer.
            SimulationError: MuJoCo reported a bad acceleration, velocity or position (the message
                names the time and the warning), the state became non-finite, or a joint lies more
                than :data:`LIMIT_TOLERANCE` outside its range (the message names the joint).
        """
        step_checked(self.model, self.data, n, joints=self._limited_joints)

    def set_root_pose(self, pos: npt.ArrayLike | None = None, quat: npt.ArrayLike | None = None) -> None:
        """Place the palm frame (body ``hand_root``) in its parent's frame: how the wrist is held.

        Args:
            pos: (3,) metres; ``None`` restores the model's pose.
            quat: (4,) unit quaternion (w, x, y, z); ``None`` restores the model's orientation.
        """
        b = self.root_body_id
        p = self._root_pos0 if pos is None else as_float_array(pos, "root position")
        q = self._root_quat0 if quat is None else as_float_array(quat, "root quaternion")
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise InvalidInputError(f"root position must be 3 finite numbers (metres), got {pos!r}")
        n = float(np.linalg.norm(q)) if q.shape == (4,) else 0.0
        if q.shape != (4,) or not np.isfinite(n) or n < 1e-9:
            raise InvalidInputError(
                f"root quaternion must be 4 finite numbers of non-zero norm, got {quat!r}"
            )
        self.model.body_pos[b] = p
        self.model.body_quat[b] = q / n
        mujoco.mj_kinematics(self.model, self.data)

    @property
    def root_pose0(self) -> tuple[np.ndarray, np.ndarray]:
        """The palm frame's pose in the model file: position (3,) and quaternion (4,)."""
        return self._root_pos0.copy(), self._root_quat0.copy()

    # -- kinematics --------------------------------------------------------------------------------
    def site_pos(self, name: str) -> np.ndarray:
        """World position of a site, (3,) metres.

        Raises:
            InvalidInputError: the model has no site ``name`` (the message lists its sites).
        """
        sid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, name) if isinstance(name, str) else -1
        if sid < 0:
            sites = [self.model.site(i).name for i in range(self.model.nsite)]
            raise InvalidInputError(f"unknown site {name!r}; the model has sites: {format_choices(sites)}")
        return self.data.site_xpos[sid].copy()

    def tip_positions(self) -> np.ndarray:
        """World positions of the five fingertip-pad sites, (5, 3) metres, thumb first."""
        return self.data.site_xpos[self.tip_site_ids].copy()

    def palm_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """World pose of the palm frame (body ``hand_root``): position (3,) and rotation (3, 3)."""
        b = self.root_body_id
        return self.data.xpos[b].copy(), self.data.xmat[b].reshape(3, 3).copy()

    def to_palm(self, points_world: npt.ArrayLike) -> np.ndarray:
        """World points ``(..., 3)`` → palm-frame points ``(..., 3)``, metres."""
        p, r = self.palm_pose()
        return (_points(points_world, "points_world") - p) @ r

    def from_palm(self, points_palm: npt.ArrayLike) -> np.ndarray:
        """Palm-frame points ``(..., 3)`` → world points ``(..., 3)``, metres."""
        p, r = self.palm_pose()
        return _points(points_palm, "points_palm") @ r.T + p

    def tip_positions_palm(self, q: npt.ArrayLike | None = None) -> np.ndarray:
        """Fingertip positions in the palm frame, (5, 3) metres, at ``q`` (default: the current state).

        With ``q`` the state is restored afterwards.
        """
        if q is None:
            return self.to_palm(self.tip_positions())
        saved = self.data.qpos.copy()
        self.set_q(q)
        tips = self.to_palm(self.tip_positions())
        self.data.qpos[:] = saved
        mujoco.mj_forward(self.model, self.data)
        return tips
