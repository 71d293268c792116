"""The scheduler's timeline: what the targets follow at each moment (a pose, a running primitive or a
cross-fade between them), each answering ``value(t)`` with (5, 3) palm-frame fingertip targets.

:class:`PrimitiveScheduler <teleop.primitives.scheduler.PrimitiveScheduler>` keeps one of these as its
current node; the module docstring of :mod:`teleop.primitives.scheduler` describes the behaviour.
"""

from __future__ import annotations

import numpy as np

from teleop.primitives.base import Primitive, minjerk

__all__ = ["ALL_FINGERS", "RUN_LOOKAHEAD", "BlendNode", "Node", "PoseNode", "RunNode"]

RUN_LOOKAHEAD = 32
"""Ticks a running primitive is evaluated ahead in one batch (see :class:`RunNode`)."""
ALL_FINGERS = np.ones(5, dtype=bool)
"""The finger mask of a pose: every finger tracks it."""


class PoseNode:
    """A constant pose; ``kind`` "rest" or "hold" names the state it stands for at the top."""

    def __init__(self, pose: np.ndarray, kind: str = "rest") -> None:
        self.pose, self.kind, self.mask = pose, kind, ALL_FINGERS

    def value(self, t: float) -> np.ndarray:
        return self.pose


class RunNode:
    """One execution of a primitive started at ``t0``.

    Control ticks come at a steady rate, and a primitive costs about as much to evaluate at
    :data:`RUN_LOOKAHEAD` times as at one, so :meth:`value` evaluates it ahead on the grid the calls follow
    (the step between the last two) and answers later calls that fall on that grid (to within 1e-9 of
    a step) from the batch; a call off the grid starts a new batch there. Every value is thus the
    primitive's own, at the requested time or within a nanosecond-scale fraction of a tick of it.
    """

    def __init__(self, primitive: Primitive, label: int, t0: float) -> None:
        self.primitive, self.label, self.t0 = primitive, label, t0
        self.end = t0 + primitive.duration
        self.mask = primitive.finger_mask
        self._prev: float | None = None
        self._base, self._step, self._batch = 0.0, 0.0, np.empty((0, 5, 3))

    def value(self, t: float) -> np.ndarray:
        r = t - self.t0
        h, n = self._step, len(self._batch)
        if n and h > 0.0:
            j = round((r - self._base) / h)
            if 0 <= j < n and abs(self._base + j * h - r) <= 1e-9 * h:
                self._prev = r
                return self._batch[j]
        h = r - self._prev if self._prev is not None else 0.0
        self._prev = r
        if h <= 0.0:
            self._batch = np.empty((0, 5, 3))
            return self.primitive.targets(np.array([r]))[0]
        self._base, self._step = r, h
        self._batch = self.primitive.targets(r + h * np.arange(RUN_LOOKAHEAD))
        return self._batch[0]

    def phase(self, t: float) -> float:
        return float(np.clip((t - self.t0) / self.primitive.duration, 0.0, 1.0))


class BlendNode:
    """Minimum-jerk cross-fade from ``src`` (a continuation) to ``dst`` over [t0, t0 + duration]."""

    def __init__(self, src: Node, dst: PoseNode | RunNode, t0: float, duration: float) -> None:
        self.src, self.dst, self.t0, self.end = src, dst, t0, t0 + duration
        self.mask = src.mask | dst.mask
        self.depth = 1 + (src.depth if isinstance(src, BlendNode) else 0)

    def value(self, t: float) -> np.ndarray:
        w = float(minjerk((t - self.t0) / (self.end - self.t0)))
        return (1.0 - w) * self.src.value(t) + w * self.dst.value(t)


Node = PoseNode | RunNode | BlendNode
