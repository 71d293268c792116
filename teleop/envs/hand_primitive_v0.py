"""``him/HandPrimitive-v0``: a hand performs one in-hand primitive on its physical object.

The environment, :class:`HandPrimitiveEnv`; the checks of its arguments and reset options are in
:mod:`teleop.envs.hand_primitive_args`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from him._validation import format_choices
from him.errors import InvalidInputError
from him.motions import MOTIONS, get_motion
from teleop.envs.hand_primitive_args import (
    check_hand_scale_range,
    check_lookahead,
    check_reset_options,
    check_scale,
    check_weight,
)
from teleop.envs.rendering import DEFAULT_HEIGHT, DEFAULT_WIDTH, TaskRenderer
from teleop.hands.description import resolve_hand
from teleop.manip import GripExpert, ManipulationTask
from teleop.manip.kernels import kernels

__all__ = ["CONTROL_HZ", "HAND_SCALE_STEP", "LOOKAHEAD", "HandPrimitiveEnv"]

CONTROL_HZ = 100.0
"""Control rate: one env step is one control tick of the task (its physics runs at 500 Hz)."""
LOOKAHEAD = (1, 5, 10)
"""Default steps ahead at which the observation shows the demonstrated targets."""
HAND_SCALE_STEP = 0.05
"""Hand sizes drawn from the seed are rounded to this step, so that their compiled models are cached."""


class HandPrimitiveEnv(gym.Env[np.ndarray, np.ndarray]):
    """A hand performs one in-hand motion primitive on its physical object, by continuous joint control.

    ## Description

    The hand — the human-like one, our four-fingered robot hand or a user's MJCF hand described by a
    TOML file (``hand``) — is fixed in the world, palm up, with the object of one of the ten motions of
    :data:`him.motions.MOTIONS` at its grip (:class:`teleop.manip.ManipulationTask`: the object is a
    dynamic body moved only through contact, free or on its fixture's joint). The demonstrated
    primitive gives fingertip targets and an object trajectory over time; the agent sets the hand's
    joint position targets every 10 ms and is rewarded for following both. ``info["is_success"]`` is
    the task's object-centred criterion (:meth:`teleop.manip.ManipulationTask.success`: the dial turned,
    the pencil advanced, the bead held, …), judged over the whole primitive and therefore given with
    ``info["progress"]`` and ``info["object_metrics"]`` at the step that terminates the episode (False,
    0 and empty before). The grip-aware expert (:class:`teleop.manip.GripExpert`)
    is the reference policy: :meth:`expert_action` returns its action in this env's action space.

    ## Action Space

    ``Box(-1, 1, (n_act,), float32)``: one normalised position target per actuator of the hand, mapped
    linearly onto the actuator's control range (radians; -1 = the low end, +1 = the high end). Values
    outside [-1, 1] are clipped to the box. An action of another shape, of a non-floating dtype, or with
    a NaN or infinite entry is refused with an :class:`~him.errors.InvalidInputError` before anything
    moves.

    ## Observation Space

    ``Box(-inf, inf, (n,), float32)``, the concatenation of (palm frame, metres, radians, seconds):

    ======================================  =================================
    joint positions, velocities             ``n_joints`` each (rad, rad/s)
    fingertip positions                     ``n_tips × 3``
    object pose                             7: position + unit quaternion (w, x, y, z)
    object velocity                         6: linear (m/s) + angular (rad/s)
    target fingertips at each lookahead     ``len(lookahead) × n_tips × 3``
    target object pose at each lookahead    ``len(lookahead) × 7``
    motion one-hot                          10
    phase                                   1: time / primitive duration, 0–1
    ======================================  =================================

    :attr:`obs_slices` names the parts.

    ## Rewards

    ``reward = tip_weight · r_tip + object_weight · r_object`` in ``[0, tip_weight + object_weight]``
    (tolerance-style terms in [0, 1], 1 on target):

    * ``r_tip = exp(−(e_tip / tip_scale_m)²)``, ``e_tip`` the mean distance of the performing fingers'
      tips to their targets now (the demonstration is sampled on the control ticks at ``reset``);
    * ``r_object = ½ exp(−(e_pos / object_scale_m)²) + ½ exp(−(e_rot / object_scale_rad)²)``, the
      object's position and orientation errors against the demonstrated object pose now.

    :meth:`_get_rew` returns ``(reward, terms)``; ``info["reward_terms"]`` carries the terms and the
    errors.

    ## Starting State

    The hand at rest with small joint noise and the object at its start pose perturbed
    (:meth:`teleop.manip.ManipulationTask.reset`, drawn from ``self.np_random``); the motion drawn
    uniformly unless fixed by ``motion`` or ``reset(options={"motion": ...})``; the hand's size drawn
    uniformly from ``hand_scale_range`` and rounded to :data:`HAND_SCALE_STEP`.

    ## Episode End

    Terminated when the primitive and its settling time are over (``task.episode_s``) or the object
    fails (dropped, ejected, or pressed deeper into a finger than the task allows: ``info["failure"]``).
    Truncated by ``max_episode_steps`` (1000 steps = 10 s at registration). Stepping a terminated
    episode without ``reset`` raises :class:`gymnasium.error.ResetNeeded`.

    ## Arguments

    ``gymnasium.make("him/HandPrimitive-v0", hand="robot", motion="rotary_step", ...)``:

    * ``hand``: ``"human"``, ``"robot"``, a path to a hand TOML or a
      :class:`teleop.hands.HandDescription` (fixed for the env's life: its spaces depend on it).
    * ``motion``: an id 0–9 or name, or None (drawn per episode).
    * ``render_mode``: None, ``"rgb_array"`` ((H, W, 3) uint8) or ``"depth_array"`` ((H, W) uint16
      millimetres along the optical axis, 0 = no reading: the Kinect v1 sensor model of
      :class:`teleop.envs.rendering.TaskRenderer`); ``width``, ``height`` in pixels.
    * ``tip_weight``, ``object_weight`` (≥ 0), ``tip_scale_m``, ``object_scale_m``,
      ``object_scale_rad`` (> 0): the reward.
    * ``lookahead``: steps ahead of the targets in the observation (positive integers).
    * ``hand_scale_range``: (lo, hi) within 0.85–1.15; ``(1, 1)`` keeps the nominal size.
    * ``randomize``: False starts every episode from the nominal state (no joint noise or object
      perturbation; the motion and size are still drawn unless fixed).

    ## Version History

    * v0: first version.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array", "depth_array"],
        "render_fps": int(CONTROL_HZ),
    }

    def __init__(
        self,
        hand: Any = "human",
        motion: int | str | None = None,
        *,
        render_mode: str | None = None,
        tip_weight: float = 0.5,
        object_weight: float = 0.5,
        tip_scale_m: float = 0.01,
        object_scale_m: float = 0.01,
        object_scale_rad: float = 0.35,
        lookahead: Sequence[int] = LOOKAHEAD,
        hand_scale_range: tuple[float, float] = (0.9, 1.1),
        randomize: bool = True,
        width: int = DEFAULT_WIDTH,
        height: int = DEFAULT_HEIGHT,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InvalidInputError(
                f"unknown render_mode {render_mode!r}; expected None or one of: "
                f"{format_choices(self.metadata['render_modes'])}"
            )
        self.render_mode = render_mode
        self.hand = resolve_hand(hand)
        self._hand_arg = hand
        self.motion = None if motion is None else get_motion(motion).id
        self.tip_weight = check_weight(tip_weight, "tip_weight")
        self.object_weight = check_weight(object_weight, "object_weight")
        self.tip_scale_m = check_scale(tip_scale_m, "tip_scale_m")
        self.object_scale_m = check_scale(object_scale_m, "object_scale_m")
        self.object_scale_rad = check_scale(object_scale_rad, "object_scale_rad")
        self.lookahead = check_lookahead(lookahead)
        self.hand_scale_range = check_hand_scale_range(hand_scale_range)
        if not isinstance(randomize, bool):
            raise InvalidInputError(f"randomize must be True or False, got {randomize!r}")
        self.randomize = randomize
        self._size = (width, height)
        self._tasks: dict[tuple[int, float], ManipulationTask] = {}
        # Every motion and size is checked here, so a hand that cannot reach an object fails at once.
        first = self._get_task(0 if self.motion is None else self.motion, 1.0)
        self.n_joints, self.n_act, self.n_tips = first.n_joints, first.n_act, len(first.tip_names)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (self.n_act,), np.float32)
        sizes = {
            "joint_pos": self.n_joints,
            "joint_vel": self.n_joints,
            "tips": 3 * self.n_tips,
            "object_pose": 7,
            "object_vel": 6,
            "target_tips": 3 * self.n_tips * len(self.lookahead),
            "target_object": 7 * len(self.lookahead),
            "motion": len(MOTIONS),
            "phase": 1,
        }
        self.obs_slices: dict[str, slice] = {}
        start = 0
        for name, n in sizes.items():
            self.obs_slices[name] = slice(start, start + n)
            start += n
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (start,), np.float32)
        self._obs = np.zeros(start, np.float32)  # filled part by part, returned as a copy
        sl = self.obs_slices
        self._tips_at, self._pose_at, self._targets_at = (
            sl["tips"].start,
            sl["object_pose"].start,
            sl["target_tips"].start,
        )
        self._lookahead = np.asarray(self.lookahead)
        compiled = kernels()
        self._normalised_ctrl, self._kernel_observe = compiled.normalised_ctrl, compiled.observe
        self.task: ManipulationTask = first
        self.expert: GripExpert | None = None
        self._experts: dict[int, GripExpert] = {}
        self._renderers: dict[int, TaskRenderer] = {}
        self._done = True
        self._scale_now = 1.0

    # -- tasks -------------------------------------------------------------------------------------
    def _get_task(self, motion: int, scale: float) -> ManipulationTask:
        key = (motion, scale)
        if key not in self._tasks:
            self._tasks[key] = ManipulationTask(self.hand, motion, hand_scale=scale, control_hz=CONTROL_HZ)
        return self._tasks[key]

    # -- gymnasium API -----------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        asked = check_reset_options(options, self.hand)
        rng = self.np_random
        motion = asked if asked is not None else self.motion
        if motion is None:
            motion = int(rng.integers(len(MOTIONS)))
        lo, hi = self.hand_scale_range
        scale = round(float(rng.uniform(lo, hi)) / HAND_SCALE_STEP) * HAND_SCALE_STEP if hi > lo else lo
        self._scale_now = round(min(max(scale, lo), hi), 6)
        self.task = self._get_task(motion, self._scale_now)
        self.task.reset(rng if self.randomize else None)
        if id(self.task) not in self._experts:  # one per task: reset, it starts afresh
            self._experts[id(self.task)] = GripExpert(self.task)
        self.expert = self._experts[id(self.task)]
        self.expert.reset()
        # The demonstration on the tick grid, once per episode: observations and rewards look it up.
        t = self.task
        ticks = np.arange(round(t.episode_s / t.control_dt) + max(self.lookahead) + 1) * t.control_dt
        self._tips_table = t.target_tips(ticks)
        self._object_table = t.target_object(ticks)
        active = np.asarray(t.demo.active, dtype=bool)  # the tips that perform the motion
        self._performing = np.flatnonzero(active) if active.any() else np.arange(self.n_tips)
        # The observed targets of every tick (k + lookahead), and the tick range, once per episode.
        self._last_tick = len(ticks) - 1 - max(self.lookahead)
        ahead = np.arange(self._last_tick + 1)[:, None] + self._lookahead
        self._targets = np.concatenate(
            [
                self._tips_table[ahead].reshape(len(ahead), -1),
                self._object_table[ahead].reshape(len(ahead), -1),
            ],
            axis=1,
        )
        self._half_span = (t.ctrl_high - t.ctrl_low) / 2.0
        self._dt, self._end, self._duration, self._motion_name = (
            t.control_dt, t.episode_s - 1e-9, t.duration, t.motion.name
        )  # fmt: skip
        self._task_state = t.state  # the observation's start: joint_pos … object_vel
        self._obs[self.obs_slices["motion"]] = np.arange(len(MOTIONS)) == t.motion.id
        self._done = False
        self._observe()
        return self._get_obs(), self._info(self._get_rew()[1])

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._done:
            raise gym.error.ResetNeeded("the episode has ended; call reset() before step()")
        task = self.task
        task.step_normalised(self._action(action))
        self._observe()
        reward, terms = self._get_rew()
        failure = task.failed()
        terminated = failure is not None or task.data.time >= self._end
        self._done = terminated
        info = self._info(terms, failure, final=terminated)
        return self._get_obs(), reward, terminated, False, info

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode; make the env with render_mode='rgb_array'")
            return None
        r = self._renderers.get(id(self.task))
        if r is None:
            r = TaskRenderer(self.task, *self._size, rng=int(self.np_random.integers(2**31)))
            self._renderers[id(self.task)] = r
        return r.rgb() if self.render_mode == "rgb_array" else r.depth()

    def close(self) -> None:
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()

    @property
    def reward_bounds(self) -> tuple[float, float]:
        """The range every step's reward lies in: ``(0, tip_weight + object_weight)``."""
        return 0.0, self.tip_weight + self.object_weight

    # -- the expert --------------------------------------------------------------------------------
    def expert_action(self) -> np.ndarray:
        """The grip-aware expert's action for the current state, in the action space (float32)."""
        if self.expert is None:
            raise gym.error.ResetNeeded("call reset() before expert_action()")
        return self._normalise(self.expert.act())

    # -- parts -------------------------------------------------------------------------------------
    def _normalise(self, ctrl: np.ndarray) -> np.ndarray:
        t = self.task
        span = np.where(t.ctrl_high > t.ctrl_low, t.ctrl_high - t.ctrl_low, 1.0)
        return np.clip(2.0 * (ctrl - t.ctrl_low) / span - 1.0, -1.0, 1.0).astype(np.float32)

    def _action(self, action: object) -> np.ndarray:
        """``action`` as an array of the action space's shape and a floating dtype, else the error."""
        a = action if type(action) is np.ndarray else np.asarray(action)
        if a.shape != (self.n_act,):
            raise InvalidInputError(
                f"action must have shape ({self.n_act},) (one normalised target per actuator), got {a.shape}"
            )
        if a.dtype.kind != "f":
            raise InvalidInputError(f"action must be floating point (float32), got dtype {a.dtype}")
        return a

    def _ctrl(self, action: object) -> np.ndarray:
        """The actuator targets (n_act,) rad of ``action`` (as :meth:`ManipulationTask.step_normalised`)."""
        a = self._action(action)
        if a.dtype != np.float32 or not a.flags.c_contiguous:
            a = np.ascontiguousarray(a, dtype=np.float64)  # exact from any float dtype
        u = np.empty(self.n_act)  # low + (clip(a, -1, 1) + 1) / 2 · (high - low)
        i = self._normalised_ctrl(a, self.task.ctrl_low, self._half_span, u)
        if i >= 0:
            raise InvalidInputError(f"action[{i}] is {a[i]}; actions must be finite numbers in [-1, 1]")
        return u

    def _observe(self) -> None:
        """The observation and the tracking errors of the task's current state, for :meth:`_get_obs`
        and :meth:`_get_rew` (once per state: after the reset and every step)."""
        t = self.task.data.time
        k = min(round(t / self._dt), self._last_tick)  # the tick in the target tables
        self._errors_now = self._kernel_observe(
            self._task_state, self._targets, k, self._targets_at, min(max(t / self._duration, 0.0), 1.0),
            self._obs, self._tips_at, self._pose_at, self._performing, self._tips_table, self._object_table,
        )  # fmt: skip

    def _get_obs(self) -> np.ndarray:
        return self._obs.copy()

    def _get_rew(self) -> tuple[float, dict[str, float]]:
        e_tip, e_pos, e_rot = self._errors_now
        r_tip = math.exp(-((e_tip / self.tip_scale_m) ** 2))
        r_obj = 0.5 * math.exp(-((e_pos / self.object_scale_m) ** 2)) + 0.5 * math.exp(
            -((e_rot / self.object_scale_rad) ** 2)
        )
        reward = self.tip_weight * r_tip + self.object_weight * r_obj
        terms = {
            "tip": r_tip,
            "object": r_obj,
            "tip_error_m": e_tip,
            "object_position_error_m": e_pos,
            "object_angle_error_rad": e_rot,
        }
        return float(reward), terms

    def _info(
        self, terms: dict[str, float], failure: str | None = None, final: bool = False
    ) -> dict[str, Any]:
        """The step's info; the object-centred verdict only when the episode has ended (``final``)."""
        report = self.task.success() if final else None
        return {
            "reward_terms": terms,
            "is_success": bool(report.success) if report else False,
            "progress": float(report.progress) if report else 0.0,
            "failure": failure if failure is not None else (report.failure if report else None),
            "object_metrics": dict(report.metrics) if report else {},
            "motion": self._motion_name,
            "phase": self.task.phase(),
            "hand_scale": self._scale_now,
        }
