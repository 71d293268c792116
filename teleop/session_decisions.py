"""Decisions of the online recogniser → commands of the primitive scheduler, on the control clock.

:class:`DecisionRouter` applies each :class:`~him.stream.online.Decision` to the
:class:`~teleop.primitives.PrimitiveScheduler` under a switch policy (:data:`SWITCH_MODES`), and keeps
the record the session's summary lists. The recogniser re-votes at every window of a segment and may
change its mind (a new ``"motion"`` decision); the policy says which decision the hand executes:

* ``"commit"``: the first motion decision of a segment is commanded; later ones are recorded
  (``ignored: "committed"``) until the offset ends the segment.
* ``"settle"``: the first motion decision opens a wait of ``settle_s``; at its end the recogniser's
  decision in effect then (its latest motion decision) is commanded and committed, as a record of
  its own (``settled: true``, stamped with the time it was made). The first windows of a segment
  straddle the onset, where the muscles are still ramping up and the hand has barely moved; later
  ones look like the training windows, so the hand waits for them at the cost of ``settle_s`` of
  delay. A segment that ends before the wait does executes nothing.
* ``"follow"``: every motion decision is commanded; the scheduler blends into the new primitive.

``"offset"`` returns the scheduler to rest and ends the segment; ``"rejected"`` is recorded (the current
motion is held). A motion label becomes a motion id through the model's classes, or any motion name or
id. Whether a command *started* a primitive (the scheduler ignores the label it already holds, and every
command while the stream is stalled) is read from the scheduler's held label. Every scheduler call
happens at ``max(t, control time)``: the control clock never goes backwards.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from him.errors import InvalidInputError
from him.motions import REST_LABEL, get_motion
from him.stream.online import Decision
from teleop.choices import SWITCH_MODES
from teleop.metrics import TransferMetrics
from teleop.primitives import PrimitiveScheduler
from teleop.session_truth import TruthTracker

__all__ = ["SWITCH_MODES", "DecisionRouter"]


class DecisionRouter:
    """Applies decisions to a scheduler (see the module docstring).

    Args:
        scheduler: the primitive scheduler.
        labels: the model's classes → motion ids.
        switch: one of :data:`SWITCH_MODES`.
        settle_s: the wait of ``"settle"``, s ≥ 0.
        metrics: receives every motion decision.
        truth: gives each decision's true trial.

    Attributes:
        t_ctrl: the control clock: the stream time of the latest scheduler call or tick, s.
        records: one dict per decision, in order (see :class:`teleop.session_summary.SessionSummary`).
        executed: the motion the hand was last commanded (-1: rest); ``confidence``: its decision's.
    """

    def __init__(
        self,
        scheduler: PrimitiveScheduler,
        labels: dict[Any, int],
        switch: str,
        settle_s: float,
        metrics: TransferMetrics,
        truth: TruthTracker,
    ) -> None:
        self.scheduler, self.labels, self.switch, self.settle_s = scheduler, labels, switch, settle_s
        self.metrics, self.truth = metrics, truth
        self.t_ctrl = -np.inf
        self.records: list[dict[str, Any]] = []
        self.executed, self.confidence = REST_LABEL, None
        self._committed = False
        self._settle: tuple[float, Decision, float] | None = None  # (due time, latest decision, wall)

    def call(self, t: float, what: str, label: int | None = None) -> float:
        """Call the scheduler's ``data``, ``offset`` or ``command`` at ``max(t, t_ctrl)``; return the time."""
        t = max(t, self.t_ctrl)
        s = self.scheduler
        if what == "data":
            s.data(t)
        elif what == "offset":
            s.offset(t)
        else:
            s.command(label, t)
        self.t_ctrl = t
        return t

    def motion_of(self, label: Any) -> int | None:
        """The motion id of a decision's label, or None when it names no motion."""
        if label in self.labels:
            return self.labels[label]
        try:
            return get_motion(label).id
        except InvalidInputError:
            return None

    def _record(self, d: Decision, compute_s: float, wall: float) -> dict[str, Any]:
        rec: dict[str, Any] = {
            "number": len(self.records),
            "kind": d.kind,
            "label": d.label,
            "name": d.name,
            "confidence": float(d.confidence),
            "index": int(d.index),
            "t": float(d.t),
            "votes": list(d.votes),
            "compute_s": compute_s,
            "applied_t": None,
            "started": False,
            "start_t": None,
            "to_actuator_s": None,
            "stream_to_actuator_s": None,
            "_wall": wall,
        }
        trial = self.truth.trial_at(float(d.t))
        rec["true_motion"] = None if trial is None else trial.motion
        rec["onset_delay_s"] = None if trial is None else float(d.t) - trial.onset_t
        self.records.append(rec)
        return rec

    def _command(self, rec: dict[str, Any], mid: int, t: float, confidence: float) -> bool:
        before = self.scheduler.held_label
        rec["applied_t"] = self.call(t, "command", mid)
        started = self.scheduler.held_label == mid and before != mid
        rec["started"] = started
        if started:
            self.executed, self.confidence = mid, confidence
        return started

    def apply(self, d: Decision, compute_s: float, wall: float) -> dict[str, Any]:
        """Apply one decision; return its record.

        Args:
            d: the decision.
            compute_s: the compute time of the recogniser's update that made it, s.
            wall: the wall-clock time its chunk arrived, s (for the latency to the actuators).
        """
        self.due(float(d.t))
        rec = self._record(d, compute_s, wall)
        if d.kind == "offset":
            rec["applied_t"] = self.call(d.t, "offset")
            self.executed, self.confidence = REST_LABEL, None
            self._committed, self._settle = False, None
            return rec
        if d.kind != "motion":
            return rec
        mid = self.motion_of(d.label)
        if mid is None:
            rec["ignored"] = "not a motion"
            return rec
        rec["motion"] = mid
        started = False
        if self._committed:
            rec["ignored"] = "committed"  # a primitive of this segment was already started
        elif self.switch == "settle":
            rec["ignored"] = "settling"
            due = float(d.t) + self.settle_s if self._settle is None else self._settle[0]
            self._settle = (due, d, wall)
        else:
            started = self._command(rec, mid, float(d.t), float(d.confidence))
            self._committed = started and self.switch == "commit"
        self.metrics.motion_decision(rec["number"], float(d.t), mid, started)
        if self._settle is not None:
            self.due(float(d.t))
        return rec

    def due(self, t: float, wall: float | None = None) -> None:
        """Execute a settled decision whose wait has ended by stream time ``t`` (``"settle"``).

        Args:
            t: the stream time, s.
            wall: the wall-clock time now, s, from which its latency to the actuators counts (default:
                the arrival of the chunk of the latest decision of the wait).
        """
        if self._settle is None or t < self._settle[0] - 1e-12:
            return
        t_due, d, arrived = self._settle
        wall = arrived if wall is None else wall
        self._settle = None
        mid = self.motion_of(d.label)
        rec = self._record(d._replace(t=t_due), 0.0, wall)
        rec["settled"], rec["motion"] = True, mid
        started = self._command(rec, mid, t_due, float(d.confidence))
        self._committed = started
        self.metrics.motion_decision(rec["number"], t_due, mid, started)
