"""Execution of motion commands on one hand and the physical objects of the ten motions.

:class:`PrimitiveExecutor` is the hand side of ``him/HIMTeleop-v0``. It keeps one
:class:`teleop.manip.ManipulationTask` per motion (built at first use and cached: the hand with that
motion's object), the *scene* the hand is in (the task of the motion last started, or of the episode's
first motion before any start), and at most one *running* primitive:

* :meth:`PrimitiveExecutor.command` of a motion aborts the running primitive and starts the motion's:
  its task is reset (object at its start pose, with the task's perturbation from the episode's
  generator), the hand state (joint positions, velocities, actuator targets) is carried over from the
  previous scene, and its :class:`teleop.manip.GripExpert` drives the hand from then on.
* :meth:`PrimitiveExecutor.advance` runs the control ticks of one step: the expert's actuator targets
  while a primitive runs, the hand's rest targets otherwise (the rest the task's ``reset`` puts the
  hand in). Targets cross-fade from the last commanded ones with a minimum-jerk weight over
  ``blend_s`` at every start and every return to rest, so that no position actuator sees a jump.
* A primitive whose task time reaches its ``episode_s`` (the primitive's duration plus the task's
  ``settle_s``) is scored with :meth:`ManipulationTask.success` and the hand returns to rest. One
  aborted after its duration (during the settle) is scored then; one aborted earlier is reported
  unscored (``aborted``, never a success).

Reports are dicts: ``motion`` (id), ``name``, ``start_s`` (the caller's time of the command),
``success``, ``progress``, ``failure``, ``metrics`` (of the :class:`teleop.manip.SuccessReport`) and
``aborted``.

Carrying the hand between tasks keeps its posture and motion, not the previous object, which leaves
the scene with its task: the new object appears at its start pose next to a hand that may still be
closing. Commands are meant to come from a hand at or near rest (a motion's primitive starts from rest).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from him.errors import InvalidInputError
from him.motions import MOTIONS, get_motion
from teleop.envs.rendering import TaskRenderer
from teleop.hands.description import resolve_hand
from teleop.manip import GripExpert, ManipulationTask
from teleop.primitives.base import minjerk_weight

__all__ = ["REST_ACTION", "PrimitiveExecutor"]

REST_ACTION = len(MOTIONS)
"""The action and executed label of rest (10)."""


class PrimitiveExecutor:
    """The hand executing motion commands on the motions' objects (see the module docstring).

    Args:
        hand: ``"robot"``, ``"human"``, the path of a hand ``.toml`` or a ``HandDescription``.
        step_s: duration of one :meth:`advance`, s; a whole number of the tasks' control ticks.
        blend_s: cross-fade of the actuator targets at starts and returns, s (0 = none).
        physics_hz, control_hz, settle_s: of every :class:`ManipulationTask`.
        width, height: frame size of :meth:`render`, pixels.

    Raises:
        InvalidInputError: an unknown hand (the message lists the built-in ones), a bad rate, or a
            ``step_s`` that is not a whole number of control ticks.
    """

    def __init__(
        self,
        hand: Any,
        *,
        step_s: float,
        blend_s: float = 0.2,
        physics_hz: float = 500.0,
        control_hz: float = 100.0,
        settle_s: float = 0.25,
        width: int = 320,
        height: int = 240,
    ) -> None:
        for name, v in (("blend_s", blend_s), ("settle_s", settle_s)):
            if isinstance(v, bool) or not isinstance(v, int | float) or not 0 <= v <= 10:
                raise InvalidInputError(f"{name} must be a number of seconds in 0–10, got {v!r}")
        if isinstance(control_hz, bool) or not isinstance(control_hz, int | float) or not control_hz > 0:
            raise InvalidInputError(f"control_hz must be a positive number of Hz, got {control_hz!r}")
        ticks = step_s * control_hz
        if abs(ticks - round(ticks)) > 1e-6 or round(ticks) < 1:
            raise InvalidInputError(
                f"control_hz {control_hz!r} Hz does not divide the step of {step_s * 1000:g} ms into whole "
                f"control ticks; use a multiple of {1 / step_s:g} Hz"
            )
        self.ticks = round(ticks)
        self.blend_s = float(blend_s)
        self._task_kw = {"physics_hz": physics_hz, "control_hz": control_hz, "settle_s": settle_s}
        self.size = (width, height)
        self._tasks: dict[int, tuple[ManipulationTask, GripExpert, np.ndarray]] = {}
        self._renderers: dict[int, TaskRenderer] = {}
        self.set_hand(hand)
        self._rng = np.random.default_rng(0)
        self._render_rng = np.random.default_rng(0)
        self.scene: int | None = None
        self.last_report: dict[str, Any] = {}
        self._running: int | None = None

    # -- tasks -----------------------------------------------------------------------------------
    def set_hand(self, hand: Any) -> None:
        """Use ``hand`` from now on (the tasks of another hand are dropped); checks it at once."""
        description = resolve_hand(hand)
        if getattr(self, "hand", None) == description:
            return
        self.close()
        self.hand = description
        self.scene = None

    def task(self, motion: int | str) -> ManipulationTask:
        """The cached task of ``motion`` (id or name), built at first use.

        Raises:
            InvalidInputError: an unknown motion (listing them), or a hand that cannot reach the
                object (from :class:`ManipulationTask`).
        """
        return self._entry(get_motion(motion).id)[0]

    def _entry(self, motion: int) -> tuple[ManipulationTask, GripExpert, np.ndarray]:
        if motion not in self._tasks:
            task = ManipulationTask(self.hand, motion, **self._task_kw)
            if abs(self.ticks * task.control_dt - self.ticks / self._task_kw["control_hz"]) > 1e-9:
                raise InvalidInputError(f"the task's control step {task.control_dt} s differs from the env's")
            task.reset(None)
            self._tasks[motion] = (task, GripExpert(task), task.hand_state()[2].copy())
        return self._tasks[motion]

    # -- episode ---------------------------------------------------------------------------------
    def reset(self, motion: int, rng: np.random.Generator) -> None:
        """Put the hand at rest in the scene of ``motion``; later starts draw from ``rng``."""
        self._rng = rng
        self._render_rng = np.random.default_rng(int(rng.integers(2**63 - 1)))
        for r in self._renderers.values():
            r.seed(self._render_rng)
        task, _, rest = self._entry(motion)
        task.reset(rng)
        self.scene, self._running, self.last_report = motion, None, {}
        self._ctrl = task.hand_state()[2].copy()
        self._target_rest = rest
        self._blend_from, self._blend_k = self._ctrl.copy(), math.inf
        self._start_s = 0.0

    @property
    def executed(self) -> int:
        """The motion being executed (its primitive running or settling), else :data:`REST_ACTION`."""
        return REST_ACTION if self._running is None else self._running

    @property
    def phase(self) -> float:
        """Phase 0–1 of the running primitive, 0.0 at rest."""
        return 0.0 if self._running is None else float(self._current[0].phase())

    @property
    def _current(self) -> tuple[ManipulationTask, GripExpert, np.ndarray]:
        return self._tasks[self.scene]  # type: ignore[index]

    def failure(self) -> str | None:
        """The scene's object failure now (``"dropped"``, ``"ejected"``, ``"penetration"``) or None."""
        return None if self.scene is None else self._current[0].failed()

    def _report(self, aborted: bool) -> dict[str, Any]:
        task = self._current[0]
        r = task.success()
        report = {
            "motion": self._running,
            "name": task.motion.name,
            "start_s": self._start_s,
            "success": bool(r.success) and not aborted,
            "progress": float(r.progress),
            "failure": r.failure,
            "metrics": {k: float(v) for k, v in r.metrics.items()},
            "aborted": aborted,
        }
        self.last_report = report
        self._running = None
        self._blend_from, self._blend_k = self._ctrl.copy(), 0
        return report

    def command(self, motion: int, t: float) -> list[dict[str, Any]]:
        """Start ``motion``'s primitive at the caller's time ``t`` (s); returns the aborted one's report."""
        out = []
        if self._running == motion:
            return out
        if self._running is not None:
            task = self._current[0]
            out.append(self._report(aborted=task.t < task.duration - 1e-9))
        qpos, qvel, ctrl = self._current[0].hand_state()
        task, expert, rest = self._entry(motion)
        task.reset(self._rng, hand_state=(qpos, qvel, ctrl))
        expert.reset()
        self.scene, self._running, self._start_s = motion, motion, float(t)
        self._ctrl, self._target_rest = ctrl, rest
        self._blend_from, self._blend_k = ctrl.copy(), 0
        return out

    def advance(self) -> list[dict[str, Any]]:
        """Run one step's control ticks; returns the reports of primitives scored in it."""
        out = []
        task, expert, _ = self._current
        dt, blend_s = task.control_dt, self.blend_s
        for _ in range(self.ticks):
            target = expert.act() if self._running is not None else self._target_rest
            self._blend_k += 1
            if blend_s > 0 and self._blend_k * dt < blend_s:
                w = minjerk_weight(self._blend_k * dt / blend_s)
                target = self._blend_from + w * (target - self._blend_from)
            self._ctrl = target  # (n_act,) float64: the expert's, the rest's or their blend
            task.step(target)
            if self._running is not None and task.t >= task.episode_s - 1e-9:
                out.append(self._report(aborted=False))
        return out

    def finish(self) -> list[dict[str, Any]]:
        """End of the episode: score a running primitive that has reached its duration."""
        if self._running is None:
            return []
        task = self._current[0]
        if task.t < task.duration - 1e-9:
            return []
        return [self._report(aborted=False)]

    # -- rendering and lifetime ------------------------------------------------------------------
    def render(self, mode: str) -> np.ndarray:
        """The scene's frame: ``"rgb_array"`` (H, W, 3) uint8 or ``"depth_array"`` (H, W) uint16 mm."""
        if self.scene is None:
            raise InvalidInputError("nothing to render before the first reset()")
        r = self._renderers.get(self.scene)
        if r is None:
            r = TaskRenderer(self._current[0], *self.size, rng=self._render_rng)
            self._renderers[self.scene] = r
        return r.rgb() if mode == "rgb_array" else r.depth()

    def close(self) -> None:
        """Free the renderers and drop the tasks."""
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()
        self._tasks.clear()
