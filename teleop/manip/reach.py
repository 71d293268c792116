"""The grip of a task prepared at construction: pad IK, the grip plan and the reach check.

:class:`GripSetup` is the part of :class:`teleop.manip.task.ManipulationTask` that turns the
demonstration into the grip (:mod:`teleop.manip.grip`) for the task's hand and checks, with the IK on
the hand alone, that the performing fingertips reach their grip at the grasp time (else
:class:`him.errors.InvalidInputError` naming the fingers and the distances).

A free object held by the thumb against other fingers is gripped along an opposition axis
(:func:`teleop.manip.grip.oppose`), which can put the thumb's grip point beyond a hand's reach where
the demonstrated one is not (the robot hand's thumb on the 30 mm ball, scaled up). The opposition is
then relaxed in the steps :data:`OPPOSITION_STEPS` down to the demonstrated directions; only a hand
that reaches none of them is refused. ``grip_opposition`` records the opposition used.
"""

from __future__ import annotations

import numpy as np

from him._validation import format_choices
from him.errors import InvalidInputError
from teleop.manip import _grip_kernels
from teleop.manip.grip import GripPlan, grip_plan
from teleop.manip.objects import OBJECT_BODY
from teleop.manip.scene import palm_matrix
from teleop.manip.success import KINDS
from teleop.sim.ik import FingertipIK

__all__ = ["OPPOSITION_STEPS", "REACH_TOL", "GripSetup"]

REACH_TOL = 0.02
"""Largest fingertip error (m) of the IK at the grasp for the object's grip to count as reachable."""
OPPOSITION_STEPS = (1.0, 0.5, 0.0)
"""The opposition of a free object's grip (:func:`teleop.manip.grip.oppose`) tried in turn: the first
whose grip every performing fingertip reaches is used."""


class GripSetup:
    """Grip preparation shared by :class:`~teleop.manip.task.ManipulationTask` (see the module docstring).

    Expects the task's ``ik_hand``, ``pads``, ``demo``, ``object_plan``, ``model``, ``motion``,
    ``hand_name``, ``episode_s`` and ``control_dt``.
    """

    def _idle_bodies(self) -> list[str]:
        """The hand's bodies outside the palm and the chains of the fingers that perform the motion."""
        m = self.ik_hand.model
        palm = m.body(self.ik_hand.palm_body).id
        keep = {0, palm}
        b = palm
        while b > 0:
            b = int(m.body_parentid[b])
            keep.add(b)
        for i in np.flatnonzero(self.demo.active):
            b = int(m.site_bodyid[m.site(self.ik_hand.tip_sites[i]).id])
            while b not in keep:
                keep.add(b)
                b = int(m.body_parentid[b])
        # a palm frame added as a child body of the palm body belongs to the palm
        return [
            m.body(b).name
            for b in range(1, m.nbody)
            if b not in keep and m.body(b).name != self.ik_hand.palm_body
        ]

    def make_pad_ik(self) -> FingertipIK:
        """A :class:`FingertipIK` on :attr:`ik_hand` placing the pad centres (:mod:`teleop.manip.pads`)."""
        h = self.ik_hand
        return FingertipIK(
            h.model, tip_sites=tuple(p.site for p in self.pads), root=h.palm_body, dt=self.control_dt,
            rest_q=h.rest_q,
        )  # fmt: skip

    def pad_targets(self, ik: FingertipIK, k: int, centre: np.ndarray | None = None) -> np.ndarray:
        """The pad-centre targets of tick ``k`` at ``ik``'s posture: (n_tips, 3) palm frame, m.

        The plain retargeted site targets are moved to the pad centres at the current posture and
        blended (:attr:`GripPlan.near <teleop.manip.grip.GripPlan>`) with the grip's targets
        ``centre + ρ·u`` (:attr:`grip`); ``centre`` (3,) m is the object's centre the grip is
        anchored to (default: the demonstrated one).
        """
        k = min(max(int(k), 0), len(self.expert_plain) - 1)
        g = self.grip
        c = self._demo_pose[k, :3] if centre is None else np.asarray(centre, dtype=float)
        out = np.empty((len(self._pad_offsets), 3))
        _grip_kernels.kernels().pad_targets_into(
            ik.configuration.data.xmat, self._ik_palm, self._ik_tip_bodies, self._pad_offsets,
            self.expert_plain[k], c, c, 0.0, False, g.rho[k], g.dirs[k], g.near[k], out,
        )  # fmt: skip
        return out

    def _check_reach(self) -> None:
        h, demo = self.ik_hand, self.demo
        m = h.model
        self._ik_palm = m.body(h.palm_body).id
        self._ik_tip_bodies = np.array([m.body(p.body).id for p in self.pads])
        self._pad_offsets = np.array([p.offset for p in self.pads])
        n = int(np.ceil(self.episode_s / self.control_dt - 1e-9))
        t = np.arange(n + 1) * self.control_dt
        self.expert_plain = demo.tips(t)
        self._demo_pose = demo.object(t)
        ik = self.make_pad_ik()
        k = round(demo.t_grip / self.control_dt)
        weight = np.zeros(3)
        if self.object_plan.kind == "free":  # the object's weight in the palm frame, carried by the pads
            mass = float(self.model.body_subtreemass[self.model.body(OBJECT_BODY).id])
            weight = mass * (self.model.opt.gravity @ palm_matrix())
        radii = np.array([p.radius for p in self.pads])
        lift = KINDS[self.motion.name] == "step"
        for opposition in OPPOSITION_STEPS:
            free = self.object_plan.kind == "free"
            self.grip: GripPlan = grip_plan(
                demo, self.object_plan, radii, t, load=weight, lift_off=lift, opposition=opposition,
                hold=free, lone_press=not (lift and self.object_plan.kind == "hinge"),
            )  # fmt: skip
            ik.reset(h.rest_q)
            for _ in range(300):
                ik.step(self.pad_targets(ik, k))
            err = np.linalg.norm(ik.tip_positions() - self.pad_targets(ik, k), axis=1)
            if not (demo.active & (err > REACH_TOL)).any() or not free:
                break
        self.grip_opposition = opposition
        self.expert_targets = self._demo_pose[:, None, :3] + self.grip.rho[..., None] * self.grip.dirs
        self.expert_weights = self.grip.near
        far = demo.active & (err > REACH_TOL)
        if far.any():
            fingers = [h.fingers[i] for i in np.flatnonzero(far)]
            dist = ", ".join(f"{f} {1e3 * e:.1f} mm" for f, e in zip(fingers, err[far], strict=True))
            raise InvalidInputError(
                f"hand {self.hand_name!r} cannot reach the {self.motion.object}'s grip in motion "
                f"{self.motion.name!r}: fingertip(s) {format_choices(fingers)} stay away from their grip "
                f"points ({dist}; allowed {1e3 * REACH_TOL:g} mm); check the hand's size, fingertips and "
                "palm frame in its description"
            )
