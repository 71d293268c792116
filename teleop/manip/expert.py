"""The reference policy of a :class:`~teleop.manip.task.ManipulationTask`: :class:`GripExpert`.

Per control tick:

1. **Anchor.** The grip's targets (:mod:`teleop.manip.grip`: pad centres at ``centre + ρ·u``) are
   anchored to the object. For a free object the centre is ``c = p_demo + f (p − p_demo)`` between
   the demonstrated position ``p_demo`` and the measured one ``p`` (``f`` = :data:`FOLLOW`, by default
   0: the demonstrated path). Following the object (``f`` = 0.9) let a slip feed itself: the pads
   moved with the bead, the bead kept moving away at ~0.06 m/s and both pads' forces fell to 0.1 N;
   anchored on the demonstrated path, the pads' press carries a slipped object back (on the
   human-like hand, 3 free motions of 5 succeed against 1). A jointed object's grip is anchored to
   the demonstrated centre (its fixture holds it there).
2. **IK.** One :meth:`teleop.sim.ik.FingertipIK.step` on the hand alone (a kinematic configuration
   of its own, as the teleoperation loop does) towards those pad-centre targets.
3. **Press.** The actuator targets that hold that posture (:meth:`teleop.hands.SimHand.ctrl_from_q`)
   plus, for each pressing pad, the joint-torque offset ``Δctrl = K⁻¹ Jᵀ F`` of its force ``F`` (N,
   along ``−u``): ``J`` the pad centre's position Jacobian at the IK posture, ``K`` the servos'
   stiffness (gain × gear², :mod:`teleop.manip.actuation`). In contact, the servo then pushes with
   ``F`` while the pad stands on the surface, ``F`` the grip's force × :data:`PRESS`. Clipped to the
   control ranges.
4. **Align** (free objects). An integral term (gain :data:`ALIGN` per tick, at most :data:`ALIGN_MAX`)
   moves each pressing pad's target across its line through the object's centre by the pad's measured
   offset from that line, so that two rounded pads squeezing a small bead keep their contact normals
   through it instead of letting it squirt out sideways. On jointed objects it turned the nut wrongly
   and is not used.

The defaults were chosen by measurement on the ten motions with both built-in hands
(``benchmarks/bench_manip.py``): press 2 (1: 5 successes on the human-like hand; 2 and 3: 7; the
robot hand 3 with each), align 0.3 (0: 5 on the human-like hand, 0.15: 6, 0.6 and 1.0: fewer).
"""

from __future__ import annotations

import mujoco
import numpy as np

from him.errors import InvalidInputError
from teleop.manip.scene import palm_matrix
from teleop.manip.task import ManipulationTask

__all__ = ["ALIGN", "FOLLOW", "PRESS", "PULL_BACK", "GripExpert"]

PULL_BACK = 1.0
"""Fraction of a free object's offset from its demonstrated position the grip's anchor corrects."""
FOLLOW = 1.0 - PULL_BACK
"""Fraction of a free object's offset from its demonstrated position by which the grip follows it."""
PRESS = 2.0
"""Scale of the pads' press forces over :data:`teleop.manip.grip.GRIP_FORCE`."""

ALIGN = 0.3
"""Integral gain (per tick) of the pads' alignment on their lines through the object's centre."""
ALIGN_MAX = 0.005
"""Largest alignment correction of a pad's target, m."""


class GripExpert:
    """The reference policy: IK on the demonstrated fingertip path with the documented grip strategy.

    Args:
        task: the task to act in.
        follow: fraction of a free object's offset from its demonstrated position by which the grip's
            anchor follows the object (1 − the pull-back β, module docstring).
        press: scale of the pads' press forces (1 = :data:`teleop.manip.grip.GRIP_FORCE`).
        align: integral gain of the pads' alignment on free objects (module docstring, step 4).

    Raises:
        InvalidInputError: ``task`` is not a :class:`ManipulationTask`.
    """

    def __init__(
        self, task: ManipulationTask, *, follow: float = FOLLOW, press: float = PRESS, align: float = ALIGN
    ) -> None:
        if not isinstance(task, ManipulationTask):
            raise InvalidInputError(f"task must be a ManipulationTask, got {type(task).__name__}")
        self.task = task
        self.follow = float(follow)
        self.press = float(press)
        self.align = float(align)
        self.ik = task.make_pad_ik()
        m, im = task.model, task.ik_hand.model
        self._pad_sites = np.array([im.site(p.site).id for p in task.pads])
        dof, gain = np.full(task.n_act, -1), np.ones(task.n_act)
        for k, a in enumerate(task.hand.actuator_ids):
            if int(m.actuator_trntype[a]) != int(mujoco.mjtTrn.mjTRN_JOINT):
                continue
            j = im.joint(m.joint(int(m.actuator_trnid[a, 0])).name).id
            gear = float(m.actuator_gear[a, 0]) or 1.0
            dof[k], gain[k] = int(im.jnt_dofadr[j]), m.actuator_gainprm[a, 0] * gear
        self._dof, self._gain = dof, gain
        self._rot = palm_matrix()
        self._jac = np.empty((3, im.nv))
        self._offset = np.zeros((len(task.pads), 3))
        self.reset()

    def reset(self) -> None:
        """Start the IK from the task's current hand posture (call after ``task.reset``)."""
        self._offset[:] = 0.0
        q = self.task.ik_hand.rest_q.copy()
        nq = q.size
        q[:] = self.task.hand_state()[0][:nq]
        self.ik.reset(q)

    def _press(self, k: int) -> np.ndarray:
        """The actuator offsets (n_act,) that make the pads press with the grip's forces at tick ``k``."""
        task, g = self.task, self.task.grip
        k = min(k, len(g.force) - 1)
        tau = np.zeros(task.ik_hand.model.nv)
        im, d = task.ik_hand.model, self.ik.configuration.data
        for i in np.flatnonzero(g.force[k] > 0):
            mujoco.mj_jacSite(im, d, self._jac, None, int(self._pad_sites[i]))
            tau += self._jac.T @ (self._rot @ (-self.press * g.force[k, i] * g.dirs[k, i]))
        out = np.zeros(task.n_act)
        ok = self._dof >= 0
        out[ok] = tau[self._dof[ok]] / self._gain[ok]
        return out

    def _align(self, k: int, targets: np.ndarray) -> np.ndarray:
        """The integral correction (n_tips, 3) m of the pressing pads' measured offsets across their lines."""
        g = self.task.grip
        k = min(k, len(g.force) - 1)
        on = g.force[k] > 0
        self._offset[~on] *= 0.8
        if self.align > 0 and on.any() and self.task.object_plan.kind == "free":
            err = targets[on] - self.task.pad_positions()[on]
            u = g.dirs[k, on]
            err -= np.sum(err * u, axis=1, keepdims=True) * u
            off = self._offset[on] + self.align * err
            n = np.linalg.norm(off, axis=1, keepdims=True)
            self._offset[on] = off * np.minimum(1.0, ALIGN_MAX / np.maximum(n, 1e-12))
        return self._offset

    def act(self) -> np.ndarray:
        """The actuator targets for the task's current time, (n_act,) rad within the control ranges."""
        task = self.task
        k = min(round(task.t / task.control_dt), len(task.expert_plain) - 1)
        centre = None
        if task.object_plan.kind == "free":
            demo = task.demo_object_pose(k)[:3]
            p = task.object_pose()[:3]
            centre = demo + self.follow * (p - demo)
        targets = task.pad_targets(self.ik, k, centre)
        targets += self._align(k, targets)
        res = self.ik.step(targets)
        ctrl = task.ik_hand.ctrl_from_q(res.q) + self._press(k)
        return np.clip(ctrl, task.ctrl_low, task.ctrl_high)
