"""Checked stepping of any MuJoCo hand: the supported time steps, the step that reports instability,
the joints it watches and the refusal of control ranges wider than their joints'.

Shared by :class:`teleop.HandModel` (the human-like hand) and :class:`teleop.hands.SimHand` (any hand
described by a TOML file).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
import numpy.typing as npt

from him._validation import check_positive
from him.errors import InvalidInputError, SimulationError
from teleop.sim.validation import check_count

__all__ = [
    "LIMIT_TOLERANCE",
    "TIMESTEP_RANGE",
    "check_ctrl_ranges",
    "check_step",
    "check_timestep",
    "limited_joints",
    "step_checked",
]

TIMESTEP_RANGE = (1e-4, 5e-3)
"""Supported physics time steps in seconds (implicit-fast integration); the model's own is 2 ms.

Measured on the hand alone (rest posture held, each joint and all joints driven to both ends of
their ranges, full-range control jumps every 50 ms): fingers pressed together stay within 0.005 rad of
their ranges, control jumps overshoot a range by up to 0.08 rad at 2 ms and 0.19 rad at 5 ms, by
0.3–0.5 rad at 10 ms, and from 30 ms the hand blows up. Below 0.1 ms a second costs 10 000 steps.
"""
LIMIT_TOLERANCE = 0.25
"""How far (radians; metres for a slide joint) a limited joint may lie outside its range before
:func:`step_checked` (:meth:`HandModel.step`) raises :class:`SimulationError`. Joint limits are soft
constraints: contacts and fast control changes push a joint slightly past its range (at most 0.19 rad
measured within :data:`TIMESTEP_RANGE`); further out is a blow-up, not a posture.
"""

_BAD_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADCTRL,
)
_BAD_IDS = np.array([int(w) for w in _BAD_WARNINGS])
_ONE_DOF = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))


def limited_joints(model: mujoco.MjModel) -> np.ndarray:
    """Ids of the limited hinge and slide joints of ``model``, the joints :func:`step_checked` checks."""
    lim = [j for j in range(model.njnt) if model.jnt_limited[j] and int(model.jnt_type[j]) in _ONE_DOF]
    return np.array(lim, dtype=int)


def check_ctrl_ranges(
    names: Sequence[str], joint_range: np.ndarray, ctrl_range: np.ndarray, *, hint: str
) -> None:
    """Refuse a position actuator whose control range reaches beyond its joint's range.

    A control range wider than the joint's (by more than 1e-6) is the mark of a range written in
    degrees, or of targets the joint limit would fight.

    Args:
        names: (k,) actuator names, for the message.
        joint_range, ctrl_range: (k, 2) radians (metres for a slide joint), row i of actuator i.
        hint: how to mend it, appended to the message.

    Raises:
        InvalidInputError: naming the first such actuator and both ranges.
    """
    if len(names) == 0:
        return
    (jlo, jhi), (clo, chi) = np.asarray(joint_range).T, np.asarray(ctrl_range).T
    wide = np.maximum(jlo - clo, chi - jhi)
    if wide.max() > 1e-6:
        i = int(np.argmax(wide))
        raise InvalidInputError(
            f"actuator {names[i]!r} has the control range {np.asarray(ctrl_range)[i].tolist()} rad, "
            f"beyond its joint's range {np.asarray(joint_range)[i].tolist()} rad; {hint}"
        )


def step_checked(
    model: mujoco.MjModel, data: mujoco.MjData, n: int, *, joints: np.ndarray | None = None
) -> None:
    """Advance the physics by ``n`` time steps, then check that the state is sound.

    The check covers MuJoCo's warnings of the steps (bad acceleration, velocity, position or
    control), a finite ``qpos`` and ``qvel``, and every joint of ``joints`` within
    :data:`LIMIT_TOLERANCE` of its range. The state is left as it is when the check fails.

    Args:
        model, data: the MuJoCo model and its data.
        n: a positive integer.
        joints: ids of the limited 1-dof joints to check (default :func:`limited_joints`).

    Raises:
        InvalidInputError: ``n`` is not a positive integer.
        SimulationError: MuJoCo reported a bad acceleration, velocity or position (the message
            names the time and the warning), the state became non-finite, or a joint lies more
            than :data:`LIMIT_TOLERANCE` outside its range (the message names the joint).
    """
    count = check_count(n, "n (the number of steps)")
    joints = limited_joints(model) if joints is None else joints
    before = data.warning.number.copy()
    mujoco.mj_step(model, data, count)
    check_step(model, data, before, joints)


def check_step(
    model: mujoco.MjModel, data: mujoco.MjData, warnings_before: npt.ArrayLike, joints: np.ndarray
) -> None:
    """The check :func:`step_checked` makes after its steps, for a caller that steps by itself.

    Args:
        model, data: the MuJoCo model and its data, after the steps.
        warnings_before: (n_warnings,) ``data.warning.number`` before the steps (a copy).
        joints: ids of the limited 1-dof joints to check (:func:`limited_joints`).

    Raises:
        SimulationError: as :func:`step_checked`.
    """
    m, d = model, data
    before = np.asarray(warnings_before)[_BAD_IDS]
    after = d.warning.number[_BAD_IDS]
    hint = f"lower the time step (now {m.opt.timestep:g} s) or the actuator gains"
    for what, x, joint_of in (("qpos", d.qpos, m.jnt_qposadr), ("qvel", d.qvel, m.jnt_dofadr)):
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            j = int(np.searchsorted(joint_of, bad[0], side="right")) - 1
            name = m.joint(j).name or f"#{j}"
            raise SimulationError(
                f"simulation unstable at t = {d.time:.4f} s: {what} of joint {name!r} is {x[bad[0]]}; {hint}"
            )
    reset = not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_AUTORESET
    for w, b, a in zip(_BAD_WARNINGS, before, after, strict=True):
        if a > b:
            raise SimulationError(
                f"simulation unstable at t = {d.time:.4f} s: MuJoCo warning {w.name}"
                f"{' (the state was reset by MuJoCo)' if reset else ''}; {hint}"
            )
    q = d.qpos[m.jnt_qposadr[joints]]
    lo, hi = m.jnt_range[joints].T
    excess = np.maximum(lo - q, q - hi)
    if excess.size and excess.max() > LIMIT_TOLERANCE:
        i = int(np.argmax(excess))
        j = int(joints[i])
        name = m.joint(j).name or f"#{j}"
        u = "m" if int(m.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_SLIDE) else "rad"
        raise SimulationError(
            f"simulation unstable at t = {d.time:.4f} s: joint {name!r} is at {q[i]:.4g} {u}, "
            f"{excess[i]:.3g} {u} outside its range [{lo[i]:.4g}, {hi[i]:.4g}] {u} (allowed "
            f"{LIMIT_TOLERANCE} {u}); {hint}"
        )


def check_timestep(value: object, name: str) -> float:
    """``value`` in seconds within :data:`TIMESTEP_RANGE`, else :class:`InvalidInputError`."""
    ts = check_positive(value, name)  # type: ignore[arg-type]
    lo, hi = TIMESTEP_RANGE
    if not lo <= ts <= hi:
        raise InvalidInputError(
            f"{name} {value!r} s is outside the supported range {lo:g}–{hi:g} s "
            "(the hand's physics is stable and within its joint ranges there)"
        )
    return ts
