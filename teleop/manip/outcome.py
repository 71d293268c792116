"""The outcome of a :class:`~teleop.manip.task.ManipulationTask`: failures now and the success so far.

:class:`Outcome` is the part of the task that judges the object (:mod:`teleop.manip.success`): the
failure checks of every control tick (drop, ejection, penetration) and the object-centred criterion on
the history the task records since its last reset. It expects the task's model, data, demonstration,
object plan and recorded history.
"""

from __future__ import annotations

import numpy as np

from teleop.manip.scene import PALM_POS
from teleop.manip.success import (
    DROP_DIST,
    EJECT_DIST,
    EJECT_SPEED,
    PENETRATION_MAX,
    SuccessReport,
    evaluate,
)

__all__ = ["Outcome"]


class Outcome:
    """Failure checks and the object-centred success of a task (see the module docstring)."""

    def _penetration(self) -> float:
        d = self.data
        if d.ncon == 0:
            return 0.0
        geom = d.contact.geom
        mine = np.isin(geom, self._obj_geoms).any(axis=1)
        return float(max(0.0, -d.contact.dist[mine].min(initial=0.0)))

    def failed(self) -> str | None:
        """``"dropped"``, ``"ejected"`` or ``"penetration"`` now (:mod:`teleop.manip.success`), else None."""
        return self._cached("failed", self._failed)  # type: ignore[attr-defined]

    def _failed(self) -> str | None:
        pose = self.object_pose()
        speed = float(np.linalg.norm(self.object_velocity()[:3]))
        if speed > EJECT_SPEED or np.linalg.norm(pose[:3]) > EJECT_DIST * self.ik_hand.length_m:
            return "ejected"
        if self.object_plan.kind == "free":
            below = self.data.xpos[self._body][2] < PALM_POS[2] - DROP_DIST
            t, demo = self.t, self.demo
            k = min(round(t / self.control_dt), len(self._demo_t) - 1)
            lost = np.linalg.norm(pose[:3] - self._demo_pose[k, :3]) > DROP_DIST * demo.scale
            if demo.t_grip <= t <= demo.t_release and (below or lost):
                return "dropped"
        if self.demo.t_grip <= self.t <= self.demo.t_release and self._penetration() > PENETRATION_MAX:
            return "penetration"
        return None

    def success(self) -> SuccessReport:
        """The object-centred criterion on the history since the last reset (:mod:`teleop.manip.success`)."""
        t = np.array(self._hist_t)
        k = np.minimum(np.round(t / self.control_dt).astype(int), len(self._demo_t) - 1)
        value = np.array(self._hist_val) if self._hist_val else None
        demo_value = None if self._demo_value is None else self._demo_value[k]
        return evaluate(
            self.motion.name, t, np.array(self._hist_pos), value, self._demo_pose[k, :3], demo_value,
            (self.demo.t_grip, self.demo.t_release), scale=self.demo.scale, failure=self._failure,
            max_penetration=self._max_pen,
        )  # fmt: skip
