"""The primitive scheduler: motion labels and stream events → smooth fingertip targets over time.

:class:`PrimitiveScheduler` sits between the online recogniser and the IK of the teleoperation loop.
It receives events, each stamped with a time ``t`` in seconds on the stream clock, and is asked for
targets once per control tick:

* ``command(label, t)``: a motion id, or -1 (rest, the same as ``offset``);
* ``offset(t)``: the motion ended, return to rest;
* ``data(t)``: stream data arrived, the stream is alive;
* ``targets(t)`` → :class:`SchedulerOutput`: (5, 3) palm-frame fingertip targets in metres, thumb
  first, the fingers to track, the motion, its phase and the scheduler's state.

Times must be finite and non-decreasing across all four calls. The constructor's arguments are checked
by :mod:`teleop.primitives.scheduler_args`.

Behaviour:

* **Start.** A command starts its primitive at ``t`` from the current target pose: the targets
  cross-fade from the continuation of what they were doing (rest, the running primitive, a return)
  into the primitive's trajectory with the minimum-jerk weight ``w = minjerk((t − t_cmd) / blend_s)``,
  ``targets = (1 − w) · old(t) + w · new(t)``. ``w`` has zero first and second derivatives at both
  ends, so position, velocity and acceleration stay continuous, also when a new label arrives in the
  middle of a primitive or of another cross-fade (the old cross-fade is then the continuation).
  Cross-fades nest at most :data:`MAX_BLEND_DEPTH` deep; beyond that the oldest part is frozen at its
  current pose (the rate limiter keeps the output within its bounds).
* **Held label.** The last accepted motion label is *held* until an offset, a rest command or a
  stall. A command equal to the held label is ignored: a recogniser that repeats its decision at every
  window does not restart the motion. With ``repeat=False`` (default) a held label runs once and the
  hand rests; with ``repeat=True`` the primitive starts again each time it ends (primitives start and
  end at rest with zero velocity, so the repetitions join smoothly).
* **End and offset.** A primitive ends at its own rest pose; if that differs from the scheduler's
  ``rest`` (by more than 1 nm) the targets cross-fade to ``rest`` over ``blend_s`` (state
  ``"return"``). An offset cross-fades from wherever the targets are to ``rest`` over ``blend_s``.
* **Stall.** When more than ``stall_s`` has passed since the last ``data`` event (checked at every
  call), the stream is stalled: the targets hold the pose they had at that call (state ``"hold"``),
  the held label is cleared and commands are ignored (a hand at rest just stays at rest);
  ``stall_hold_s`` after the stall began (``last data + stall_s``) they return to rest. The next
  ``data`` event ends the stall: a hand still holding returns to rest and new commands are accepted.
  The watchdog starts at the first call of any kind, as if data had arrived then; ``stall_s=None``
  disables it (for use without a stream).
* **Rate limit.** Every fingertip target then passes a second-order rate limiter: its speed is at most
  ``max_speed`` and the change of its velocity per tick at most ``max_accel · dt`` (Euclidean norms per
  fingertip, ``dt`` the time since the previous tick). The limiter tracks the reference exactly while
  the reference stays within the bounds, and otherwise catches up without overshoot: it closes a lag
  ``e`` at most at ``max(a·dt, √(2·a·e) − a·dt/2)``, the largest speed from which ticks of ``dt`` that
  slow down by ``a·dt`` each can still stop within ``e``.
* **Finiteness.** Targets are never NaN or inf: a tick whose primitive output is not finite keeps the
  previous reference (logged at the first tick of each such stretch, counted in
  :attr:`PrimitiveScheduler.rejected`).

Bounds. The defaults :data:`MAX_SPEED` = 0.6 m/s and :data:`MAX_ACCEL` = 15 m/s² lie above what the
ten primitives need. Measured on the human-like hand (second differences at 0.2 ms): at nominal speed
and amplitude the peaks are 0.22 m/s (pinch) and 1.6 m/s² (rotary_step); over the full parameter
ranges (speed 2, amplitude 1.5, hand length 0.21 m) 0.49 m/s and 10.9 m/s², so a primitive runs
undistorted with 20 % (speed) and 35 % (acceleration) to spare. Only the cross-fades between distant
poses, stalls and sparse ticks reach the bounds. A primitive that exceeds them is reported by a logged
warning when the scheduler is built (see :func:`peak_rates`).
"""

from __future__ import annotations

import logging
import numbers
import operator
from collections.abc import Iterable, Mapping
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from him._validation import check_positive, format_choices
from him.errors import InvalidInputError
from him.motions import REST_LABEL
from teleop.primitives.base import Primitive
from teleop.primitives.limiter import RateLimiter, peak_rates
from teleop.primitives.nodes import BlendNode, Node, PoseNode, RunNode
from teleop.primitives.scheduler_args import check_nonneg_seconds, check_primitives, check_repeat, check_rest

__all__ = ["MAX_ACCEL", "MAX_BLEND_DEPTH", "MAX_SPEED", "PrimitiveScheduler", "SchedulerOutput", "peak_rates"]

logger = logging.getLogger(__name__)

MAX_SPEED = 0.6
"""Default bound on each fingertip target's speed, m/s (see the module docstring)."""
MAX_ACCEL = 15.0
"""Default bound on each fingertip target's acceleration, m/s² (see the module docstring)."""
MAX_BLEND_DEPTH = 8
"""Most cross-fades nested inside one another before the oldest is frozen."""


class SchedulerOutput(NamedTuple):
    """Targets of one control tick.

    Attributes:
        targets: (5, 3) float64, palm-frame fingertip targets in metres, thumb first.
        active: (5,) bool, the fingers to track: the primitive's ``finger_mask`` while it runs, the union
            of the masks of both sides during a cross-fade, all five at rest, holding or returning.
        motion: the id of the motion being blended into or run, else -1.
        phase: normalised time 0–1 of that motion, NaN otherwise.
        state: ``"rest"``, ``"blend"`` (into a motion), ``"run"``, ``"return"`` (to rest) or ``"hold"``.
    """

    targets: np.ndarray
    active: np.ndarray
    motion: int
    phase: float
    state: str


class PrimitiveScheduler:
    """Turns motion labels and stream events into rate-limited fingertip targets (see the module doc).

    Args:
        primitives: the primitives of one hand, a mapping motion id → :class:`Primitive` (e.g.
            ``{p.motion.id: p for p in make_primitives(hand)}``) or an iterable of primitives.
        rest: (5, 3) palm-frame rest pose of the fingertips, metres, thumb first.
        blend_s: duration of every cross-fade (start, switch, return), seconds > 0.
        stall_s: longest gap between ``data`` events before the stream counts as stalled, seconds > 0;
            ``None`` disables the watchdog.
        stall_hold_s: how long a stall holds the targets before they return to rest, seconds ≥ 0.
        max_speed: bound on each fingertip target's speed, m/s > 0.
        max_accel: bound on each fingertip target's acceleration, m/s² > 0.
        repeat: a held label repeats its primitive (True) or runs it once (False).

    Raises:
        InvalidInputError: no primitives, an entry that is not a :class:`Primitive` or is keyed by
            another id than its motion's, a ``rest`` that is not (5, 3) finite metres, or a duration or
            bound that is not a finite positive number.

    Attributes:
        labels: the accepted motion ids, sorted.
        rejected: number of ticks whose primitive output was not finite (the previous reference was kept).
    """

    def __init__(
        self,
        primitives: Mapping[int, Primitive] | Iterable[Primitive],
        rest: npt.ArrayLike,
        *,
        blend_s: float = 0.25,
        stall_s: float | None = 0.2,
        stall_hold_s: float = 0.5,
        max_speed: float = MAX_SPEED,
        max_accel: float = MAX_ACCEL,
        repeat: bool = False,
    ) -> None:
        self.primitives = check_primitives(primitives)
        self.labels: tuple[int, ...] = tuple(self.primitives)
        self.rest = check_rest(rest)
        self.blend_s = check_positive(blend_s, "blend_s")
        self.stall_s = None if stall_s is None else check_positive(stall_s, "stall_s")
        self.stall_hold_s = check_nonneg_seconds(stall_hold_s, "stall_hold_s")
        self.max_speed = check_positive(max_speed, "max_speed")
        self.max_accel = check_positive(max_accel, "max_accel")
        self.repeat = check_repeat(repeat)
        rates = {p.name: peak_rates(p, 1e-3) for p in self.primitives.values()}
        beyond = [
            f"{n} ({v:.3g} m/s, {a:.3g} m/s²)"
            for n, (v, a) in rates.items()
            if v > self.max_speed or a > self.max_accel
        ]
        if beyond:
            logger.warning(
                "primitive(s) beyond the bounds %.3g m/s and %.3g m/s², which the rate limiter will slow "
                "down: %s",
                self.max_speed,
                self.max_accel,
                ", ".join(beyond),
            )
        self._limiter = RateLimiter(self.rest, self.max_speed, self.max_accel)
        self.reset()

    # -- state -------------------------------------------------------------------------------------
    def reset(self) -> None:
        """Back to rest, no held label, no stall, clock forgotten (the next call may start at any t)."""
        self._node: Node = PoseNode(self.rest)
        self._held: int | None = None
        self._t: float | None = None
        self._last_data: float | None = None
        self._stall_start: float | None = None
        self._ref = self.rest.copy()
        self._was_finite = True
        self._limiter.reset(self.rest)
        self.rejected = 0

    @property
    def stalled(self) -> bool:
        """True while the stream counts as stalled (from the stall until the next ``data`` event)."""
        return self._stall_start is not None

    @property
    def held_label(self) -> int:
        """The held motion label, or -1 when none is held."""
        return REST_LABEL if self._held is None else self._held

    def _check_t(self, t: object) -> float:
        if isinstance(t, (bool, np.bool_)) or not isinstance(t, (numbers.Real, np.number)):
            raise InvalidInputError(f"t must be a real number of seconds, got {t!r} ({type(t).__name__})")
        v = float(t)
        if not np.isfinite(v):
            raise InvalidInputError(f"t must be finite (seconds on the stream clock), got {v}")
        if self._t is not None and v < self._t:
            raise InvalidInputError(
                f"t = {v:.6g} s is before the latest time {self._t:.6g} s; times of events and ticks must be "
                "non-decreasing on the stream clock"
            )
        return v

    def _finite(self, x: np.ndarray) -> np.ndarray:
        return x if np.all(np.isfinite(x)) else self._ref.copy()

    def _advance(self, t: float) -> None:
        """Move the clock to ``t``: end finished cross-fades and runs, then check the watchdog."""
        self._t = t
        if self._last_data is None:
            self._last_data = t
        self._transitions(t)
        if self.stall_s is not None and self._stall_start is None and t - self._last_data > self.stall_s:
            self._stall_start = self._last_data + self.stall_s
            self._held = None
            logger.info("stream stalled: no data since t = %.3f s; holding the targets", self._last_data)
            node = self._node
            if not (isinstance(node, PoseNode) and node.kind == "rest"):  # at rest there is nothing to hold
                self._node = PoseNode(self._finite(node.value(t)), "hold")
                self._transitions(t)

    def _transitions(self, t: float) -> None:
        while True:
            node = self._node
            if isinstance(node, BlendNode):
                if t >= node.end:
                    self._node = node.dst
                    continue
                node.src = self._prune(node.src, t)
            elif isinstance(node, RunNode) and t >= node.end:
                if self.repeat and self._held == node.label:
                    self._node = RunNode(node.primitive, node.label, node.end)
                    continue
                end = self._finite(node.value(node.end))
                if np.abs(end - self.rest).max() <= 1e-9:
                    self._node = PoseNode(self.rest)
                else:
                    self._node = BlendNode(PoseNode(end), PoseNode(self.rest), node.end, self.blend_s)
                continue
            elif isinstance(node, PoseNode) and node.kind == "hold" and self._stall_start is not None:
                t_ret = self._stall_start + self.stall_hold_s
                if t >= t_ret:
                    self._node = BlendNode(node, PoseNode(self.rest), t_ret, self.blend_s)
                    continue
            return

    def _prune(self, node: Node, t: float) -> Node:
        """A continuation with its finished cross-fades replaced by their destinations."""
        while isinstance(node, BlendNode) and t >= node.end:
            node = node.dst
        if isinstance(node, BlendNode):
            node.src = self._prune(node.src, t)
        return node

    def _blend_to(self, dst: PoseNode | RunNode, t: float) -> None:
        src = self._node
        if isinstance(src, BlendNode) and src.depth >= MAX_BLEND_DEPTH:
            src = PoseNode(self._finite(src.value(t)))
        self._node = BlendNode(src, dst, t, self.blend_s)

    # -- events ------------------------------------------------------------------------------------
    def command(self, label: int, t: float) -> None:
        """A recognised motion ``label`` (motion id, or -1 = rest) at ``t`` seconds.

        Ignored while the stream is stalled and when ``label`` is the held label.

        Raises:
            InvalidInputError: a label that is not -1 or one of :attr:`labels` (the message lists
                them), or a ``t`` that is not finite or is before the latest time seen.
        """
        if isinstance(label, (bool, np.bool_)) or not isinstance(label, (numbers.Integral, np.integer)):
            raise InvalidInputError(
                f"label must be an integer motion id, got {label!r} ({type(label).__name__}); expected "
                f"-1 (rest) or one of: {format_choices(self.labels)}"
            )
        lab = operator.index(label)
        if lab != REST_LABEL and lab not in self.primitives:
            raise InvalidInputError(
                f"unknown label {lab}; expected -1 (rest) or one of: {format_choices(self.labels)}"
            )
        tt = self._check_t(t)
        if lab == REST_LABEL:
            self.offset(tt)
            return
        self._advance(tt)
        if self.stalled:
            logger.info("command %d at t = %.3f s ignored: the stream is stalled", lab, tt)
            return
        if lab == self._held:
            return
        self._held = lab
        self._blend_to(RunNode(self.primitives[lab], lab, tt), tt)

    def offset(self, t: float) -> None:
        """The motion ended at ``t`` seconds: return to rest from wherever the targets are.

        Raises:
            InvalidInputError: ``t`` not finite or before the latest time seen.
        """
        tt = self._check_t(t)
        self._advance(tt)
        self._held = None
        node = self._node
        resting = isinstance(node, PoseNode) and node.kind == "rest"
        returning = isinstance(node, BlendNode) and isinstance(node.dst, PoseNode)
        if not (resting or returning):
            self._blend_to(PoseNode(self.rest), tt)

    def data(self, t: float) -> None:
        """Stream data arrived at ``t`` seconds: the stream is alive; a stall ends.

        Raises:
            InvalidInputError: ``t`` not finite or before the latest time seen.
        """
        tt = self._check_t(t)
        self._advance(tt)
        self._last_data = tt
        if self._stall_start is not None:
            self._stall_start = None
            logger.info("stream resumed at t = %.3f s", tt)
            if isinstance(self._node, PoseNode) and self._node.kind == "hold":
                self._blend_to(PoseNode(self.rest), tt)

    # -- output ------------------------------------------------------------------------------------
    def targets(self, t: float) -> SchedulerOutput:
        """The targets of the control tick at ``t`` seconds (call once per tick, non-decreasing ``t``).

        Raises:
            InvalidInputError: ``t`` not finite or before the latest time seen.
        """
        tt = self._check_t(t)
        self._advance(tt)
        node = self._node
        ref = node.value(tt)
        finite = bool(np.all(np.isfinite(ref)))
        if not finite:
            self.rejected += 1
            if self._was_finite:
                logger.warning("non-finite fingertip targets at t = %.3f s; keeping the previous ones", tt)
            ref = self._ref
        self._was_finite = finite
        self._ref = ref.copy()
        out = self._limiter.step(ref, tt)
        motion, phase = REST_LABEL, float("nan")
        if isinstance(node, BlendNode):
            state = "blend" if isinstance(node.dst, RunNode) else "return"
        else:
            state = node.kind if isinstance(node, PoseNode) else "run"
        run = node.dst if isinstance(node, BlendNode) else node
        if isinstance(run, RunNode):
            motion, phase = run.label, run.phase(tt)
        return SchedulerOutput(out, node.mask.copy(), motion, phase, state)
