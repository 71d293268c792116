"""The reference policy of a :class:`~teleop.manip.task.ManipulationTask`: :class:`GripExpert`.

Per control tick: the grip strategy's fingertip targets at the task's time
(:attr:`ManipulationTask.expert_targets`, :mod:`teleop.manip.grip`: the demonstrated path bent onto the
object's surface, touching pads aimed :data:`~teleop.manip.grip.PRESS` inside it) → one
:meth:`teleop.sim.ik.FingertipIK.step` on the hand alone (a kinematic configuration of its own, as
the teleoperation loop does) → the actuator targets that hold that posture
(:meth:`teleop.hands.SimHand.ctrl_from_q`), within the control ranges. The hand's position actuators
are force-limited (``forcerange`` in their MJCF), so a pad aimed inside the object squeezes it with a
bounded force instead of pushing through it.
"""

from __future__ import annotations

import numpy as np

from him.errors import InvalidInputError
from teleop.manip.task import ManipulationTask

__all__ = ["FOLLOW", "GripExpert"]

FOLLOW = 0.7
"""Fraction of a free object's offset from its demonstrated position by which the grip follows it."""


class GripExpert:
    """The reference policy: IK on the demonstrated fingertip path with the documented grip strategy.

    Args:
        task: the task to act in.

    Raises:
        InvalidInputError: ``task`` is not a :class:`ManipulationTask`.
    """

    def __init__(self, task: ManipulationTask, *, follow: float = FOLLOW) -> None:
        if not isinstance(task, ManipulationTask):
            raise InvalidInputError(f"task must be a ManipulationTask, got {type(task).__name__}")
        self.task = task
        self.follow = float(follow)
        self.ik = task.make_pad_ik()
        self.reset()

    def reset(self) -> None:
        """Start the IK from the task's current hand posture (call after ``task.reset``)."""
        q = self.task.ik_hand.rest_q.copy()
        nq = q.size
        q[:] = self.task.hand_state()[0][:nq]
        self.ik.reset(q)

    def act(self) -> np.ndarray:
        """The actuator targets for the task's current time, (n_act,) rad within the control ranges."""
        task = self.task
        k = min(round(task.t / task.control_dt), len(task.expert_targets) - 1)
        follow = None
        if task.object_plan.kind == "free" and self.follow > 0:
            follow = self.follow * (task.object_pose()[:3] - task.demo_object_pose(k)[:3])
        res = self.ik.step(task.pad_targets(self.ik, k, follow))
        ctrl = task.ik_hand.ctrl_from_q(res.q)
        return np.clip(ctrl, task.ctrl_low, task.ctrl_high)
