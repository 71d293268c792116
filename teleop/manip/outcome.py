"""The outcome of a :class:`~teleop.manip.task.ManipulationTask`: failures now and the success so far.

:class:`Outcome` is the part of the task that reports on the object (:mod:`teleop.manip.success`):
its failure now (drop, ejection, penetration), judged with every new state by
:class:`~teleop.manip.tick.Tick`, and the object-centred criterion on the history the ticks record
since the last reset. It expects the task's demonstration and the history of :class:`Tick`.
"""

from __future__ import annotations

import numpy as np

from teleop.manip.success import SuccessReport, evaluate, evaluate_before_grip

__all__ = ["Outcome"]


class Outcome:
    """Failure checks and the object-centred success of a task (see the module docstring)."""

    def failed(self) -> str | None:
        """``"dropped"``, ``"ejected"`` or ``"penetration"`` now (:mod:`teleop.manip.success`), else None."""
        return self._now_failed

    def success(self) -> SuccessReport:
        """The object-centred criterion on the history since the last reset (:mod:`teleop.manip.success`).

        Before the grasp time (a primitive aborted early) the report follows from the first and last
        rows alone (:func:`~teleop.manip.success.evaluate_before_grip`, the same values).
        """
        n, t_grip = self._n_hist, self.demo.t_grip
        if n and self._history[n - 1, 0] < t_grip:  # no tick in the grip window yet (times increase)
            h = self._history
            value = (h[0, 4], h[n - 1, 4]) if self._jointed else None
            k = min(round(float(h[n - 1, 0]) / self.control_dt), len(self._demo_t) - 1)
            demo_value = None if self._demo_value is None else (self._demo_value[0], self._demo_value[k])
            return evaluate_before_grip(
                self.motion.name, value, demo_value, failure=self._failure,
                max_penetration=float(self._extremes[1]),
            )  # fmt: skip
        h = self._history[: self._n_hist]
        t = h[:, 0].copy()
        k = np.minimum(np.round(t / self.control_dt).astype(int), len(self._demo_t) - 1)
        value = h[:, 4].copy() if self._jointed else None
        demo_value = None if self._demo_value is None else self._demo_value[k]
        return evaluate(
            self.motion.name, t, h[:, 1:4].copy(), value, self._demo_pose[k, :3], demo_value,
            (self.demo.t_grip, self.demo.t_release), scale=self.demo.scale, failure=self._failure,
            max_penetration=float(self._extremes[1]),
        )  # fmt: skip
