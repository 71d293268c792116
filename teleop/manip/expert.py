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
   of its own, as the teleoperation loop does) towards those pad-centre targets (its unchecked form
   :meth:`~teleop.sim.ik.FingertipIK.step_unchecked` for finite targets).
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

The arithmetic of steps 1, 3 and 4 runs compiled (:mod:`teleop.manip._grip_kernels`), with the numpy
computation's results to the last bit.

The defaults were chosen by measurement on the ten motions with both built-in hands
(``benchmarks/bench_manip.py``): press 2 (1: 5 successes on the human-like hand; 2 and 3: 7; the
robot hand 3 with each), align 0.3 (0: 5 on the human-like hand, 0.15: 6, 0.6 and 1.0: fewer).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from him.errors import InvalidInputError
from teleop.manip._grip_kernels import kernels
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
        ok = dof >= 0
        self._act_ok, self._dof_ok, self._gain_ok = np.flatnonzero(ok), dof[ok], gain[ok]
        self._rot = palm_matrix()
        self._jac_stack = np.empty((len(task.pads), 3, im.nv))
        self._jacs = list(self._jac_stack)
        self._tau = np.empty(im.nv)
        self._offset = np.zeros((len(task.pads), 3))
        g = task.grip
        self._free = task.object_plan.kind == "free"
        self._last = len(task.expert_plain) - 1
        # per tick of the grip plan: the pressing pads and the others (index arrays), and their pushes
        on = g.force > 0
        self._on = [np.flatnonzero(row) for row in on]
        self._idle = [np.flatnonzero(~row) for row in on]
        self._dirs_on = [g.dirs[k, i] for k, i in enumerate(self._on)]
        self._pushes: list[tuple[list[int], np.ndarray]] = []
        self._pushes_press = math.nan
        compiled = kernels()
        self._align_into, self._pad_targets_into = compiled.align_into, compiled.pad_targets_into
        self._press_ctrl_into = compiled.press_ctrl_into
        self._targets = np.empty((len(task.pads), 3))
        # the actuator lengths of the IK's posture straight from its data when they need no collisions
        trn = m.actuator_trntype[task.hand.actuator_ids]
        plain = (int(mujoco.mjtTrn.mjTRN_JOINT), int(mujoco.mjtTrn.mjTRN_JOINTINPARENT))
        tendon = int(mujoco.mjtTrn.mjTRN_TENDON)
        self._direct_lengths = all(int(t) in plain or int(t) == tendon for t in trn)
        self._tendons = bool(im.ntendon) and any(int(t) == tendon for t in trn)
        self._length_ids = np.asarray(task.ik_hand.actuator_ids, dtype=np.int64)
        self._all_acts = np.arange(task.n_act, dtype=np.int64)
        self._pushes_now()
        self.reset()

    def reset(self) -> None:
        """Start the IK from the task's current hand posture (call after ``task.reset``)."""
        self._offset[:] = 0.0
        self.ik.reset(self.task.data.qpos[: self.task.ik_hand.rest_q.size])  # reset() copies it

    def _pushes_now(self) -> list[tuple[list[int], np.ndarray]]:
        """Per grip-plan tick, the pressing pads' IK site ids and forces (m, 3) N in the world frame."""
        if self._pushes_press != self.press:
            g, rot, press = self.task.grip, self._rot, self.press
            self._pushes = []
            for k, on in enumerate(self._on):
                forces = np.zeros((on.size, 3))
                for r, i in enumerate(on.tolist()):
                    forces[r] = rot @ (-press * g.force[k, i] * g.dirs[k, i])
                self._pushes.append(([int(self._pad_sites[i]) for i in on.tolist()], forces))
            self._pushes_press = press
        return self._pushes

    def _press_ctrl(self, k: int, q: np.ndarray) -> np.ndarray:
        """The actuator targets (n_act,) rad that hold the IK's posture ``q`` (its data's, after the
        tick) and make the pads press with the grip's forces at tick ``k``, clipped to the ranges.

        ``Δctrl = K⁻¹ Σ Jᵀ F`` over the pressing pads is added to the posture's actuator lengths.
        """
        task = self.task
        hand = task.ik_hand
        im, d = hand.model, self.ik.configuration.data
        sites, forces = self._pushes_now()[min(k, len(self._on) - 1)]
        for jac, site in zip(self._jacs, sites, strict=False):
            mujoco.mj_jacSite(im, d, jac, None, site)
        if self._direct_lengths:  # the lengths of joint and tendon transmissions need no collisions
            if self._tendons:
                mujoco.mj_tendon(im, d)
            mujoco.mj_transmission(im, d)
            lengths, ids = d.actuator_length, self._length_ids
        else:
            lengths, ids = hand.ctrl_from_q(q), self._all_acts
        out = np.empty(task.n_act)
        self._press_ctrl_into(
            self._jac_stack, forces, lengths, ids, self._act_ok, self._dof_ok, self._gain_ok, task.ctrl_low,
            task.ctrl_high, self._tau, out,
        )  # fmt: skip
        return out

    def _align(self, k: int, targets: np.ndarray) -> bool:
        """Update the integral correction (n_tips, 3) m of the pressing pads' measured offsets across
        their lines and add it to ``targets`` (n_tips, 3) m; returns whether the targets are finite."""
        k = min(k, len(self._on) - 1)
        on = self._on[k]
        align = self.align > 0 and on.size > 0 and self._free
        pads = self.task.pad_positions() if align else self._offset
        return self._align_into(
            targets, pads, on, self._dirs_on[k], self._idle[k], self._offset, self.align, ALIGN_MAX, align
        )

    def act(self) -> np.ndarray:
        """The actuator targets for the task's current time, (n_act,) rad within the control ranges."""
        task = self.task
        k = min(round(task.t / task.control_dt), self._last)
        # the pads' targets (GripSetup.pad_targets, anchored at the followed centre for a free object)
        g, targets = task.grip, self._targets
        self._pad_targets_into(
            self.ik.configuration.data.xmat, task._ik_palm, task._ik_tip_bodies, task._pad_offsets,
            task.expert_plain[k], task._demo_pose[k], task._pose, self.follow, self._free, g.rho[k],
            g.dirs[k], g.near[k], targets,
        )  # fmt: skip
        finite = self._align(k, targets)
        # a non-finite target (a diverged object) goes through the checked step, which names it
        q = self.ik.step_unchecked(targets) if finite else self.ik.step(targets).q
        return self._press_ctrl(k, q)
