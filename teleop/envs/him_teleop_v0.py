"""``him/HIMTeleop-v0``: closed-loop evaluation of a recogniser on a hand with physical objects.

The environment, :class:`HIMTeleopEnv`; the checks of its arguments, reset options and actions are
in :mod:`teleop.envs.him_teleop_args`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from him._validation import check_real, format_choices
from him.emg.envelope import CALIBRATION_S
from him.emg.subject import SubjectModel
from him.errors import InvalidInputError
from him.motions import MOTIONS, REST_LABEL
from him.recognition.checks import EMG_LIMIT_UV
from teleop.envs.him_teleop_args import (
    check_action,
    check_count,
    check_flag,
    check_initial_rest_s,
    check_motion_ids,
    check_reset_options,
    check_session,
    check_subject_ids,
)
from teleop.envs.primitive_executor import REST_ACTION, PrimitiveExecutor
from teleop.generate.live import SimulatedSubject
from teleop.generate.protocol import get_preset

__all__ = ["HOP_S", "REST_ACTION", "WINDOW_S", "HIMTeleopEnv"]

WINDOW_S = 0.2
"""Length of the observed sEMG window, s (the recognisers' window)."""
HOP_S = 0.05
"""Stream time of one step, s (the recognisers' hop): the env runs at 20 Hz."""


def _copy_report(report: dict[str, Any]) -> dict[str, Any]:
    """A copy of an executor's report (flat, but for its ``metrics`` dict of floats), or ``{}``."""
    return {**report, "metrics": dict(report["metrics"])} if report else {}


class HIMTeleopEnv(gym.Env):
    """A simulated subject's sEMG in, one of ten motions or rest out, executed on a hand with its objects.

    ## Description

    An episode is one session of a simulated subject (:class:`teleop.generate.live.SimulatedSubject`)
    wearing the 16-electrode ring: ``initial_rest_s`` (≥ 3 s, the online segmenter's calibration) of
    rest, then ``n_motions`` motions drawn from ``motions``, each followed by a rest drawn from
    ``rest_s``. Each step the agent sees the latest sEMG window and chooses a motion or rest; the env
    executes it on the hand (:class:`~teleop.envs.primitive_executor.PrimitiveExecutor`): each motion's
    primitive is performed by the grip-aware expert (:class:`teleop.manip.GripExpert`) on that motion's
    physical object (:class:`teleop.manip.ManipulationTask`), the hand carried from object to object.

    **How actions are executed.** A *command* is an action that differs from the previous step's (the
    first step compares with rest). A command of a motion other than the running one aborts the
    running primitive (unscored) and starts the new one: the object is put back to its start pose and
    the hand continues from where it is. A command of the running motion, and rest (10), start
    nothing: a running primitive always runs to its end, so that a recogniser's offset, which comes
    when the person's (faster or slower) motion ends, does not cut the robot's motion short. A finished
    primitive is held for the task's ``settle_s``, scored (:meth:`ManipulationTask.success`), and the
    hand returns to rest; holding the same action afterwards does not repeat it (issue rest or another
    motion first). Actuator targets cross-fade (minimum jerk, ``blend_s``) at every start and return.

    ## Action Space

    ``Discrete(11)``: 0–9 the motions of :data:`him.motions.MOTIONS` (0 = pinch … 9 = twiddle),
    10 = rest. Anything else (a float, an array of another shape, a value outside 0–10) is refused with
    :class:`~him.errors.InvalidInputError`.

    ## Observation Space

    ``Box(±1e6, (16, 800), float32)``: the latest 0.2 s window of sEMG, µV, channels first (800 samples
    at 4 kHz); each step shifts it by the 50 ms (200 samples) the step lasted. With
    ``include_kinect=True`` a ``Dict`` of ``"emg"`` (that window) and ``"kinect"``: the latest
    ``(200, 200) uint16`` depth crop of the subject's hand, millimetres, 0 = no reading (zeros until
    the first frame, Kinect at 30 fps).

    ## Rewards

    ``match + switch + success`` (``info["reward_terms"]``): ``match`` = +1 when the motion executed
    in the step (10 while the hand is at rest) is the intended one, the subject's true label at the
    end of the observed window (what :meth:`expert_action` returns); ``switch`` = −``switch_penalty``
    for a command; ``success`` = +``success_bonus`` for a primitive scored a success in the step. A
    step's reward lies in [−switch_penalty, 1 + success_bonus].

    ## Starting State

    From ``self.np_random``: the subject (an id of ``subject_ids``; the sEMG model
    ``SubjectModel.sample(id, population_seed, difficulty)``, a new session of it), its motion order
    (rounds of random permutations of ``motions``) and rests, the session's seed, the objects' start
    perturbations and the hand's joint noise. The hand rests in the scene of the first motion.

    ## Episode End

    Terminated after the subject's last motion and its closing rest (``info["is_success"]``: every
    motion *transferred*, i.e. a primitive of the right motion started during that motion or the rest
    after it and scored a success). Truncated at ``max_episode_steps`` (1200 = 60 s when made by id).
    Stepping a terminated episode raises :class:`gymnasium.error.ResetNeeded` until :meth:`reset`.

    ``info`` (the same keys and types at every step, so that vector envs can batch them):
    ``true_label`` and ``executed`` (0–10), ``phase`` (0–1 of the running primitive, 0.0 at rest),
    ``failure`` (the object's failure now, or None), ``completed`` (the report of a primitive scored
    or aborted in this step, else ``{}``) and ``object`` (the latest such report): ``motion``,
    ``name``, ``start_s``, ``success``, ``progress``, ``failure``, ``metrics`` (the object's measured
    quantities), ``aborted``; ``reward_terms``; ``transferred``, ``n_motions``, ``success_rate`` and
    ``is_success``; ``t`` (stream time of the window's end, s), ``fs``, ``emg_new_samples`` and
    ``emg_stop_index`` (what a streaming recogniser needs, see
    :class:`teleop.envs.policies.RecognizerPolicy`).

    ## Arguments

    * ``hand``: ``"robot"``, ``"human"`` or the path of a hand ``.toml``.
    * ``n_motions``: motions per episode (1–50). ``motions``: the ids or names drawn from (all ten).
    * ``include_kinect``: add the Kinect crop to the observation (costs 10–20 ms per frame).
    * ``switch_penalty``, ``success_bonus``: reward weights (≥ 0).
    * ``render_mode``: ``"rgb_array"`` (``(height, width, 3) uint8``) or ``"depth_array"``
      (``(height, width) uint16`` mm, 0 = no reading) of the hand's scene, see
      :class:`teleop.envs.rendering.TaskRenderer`.
    * ``rest_s`` (lo, hi) and ``initial_rest_s``: the subject's rests, s. ``subject_ids``,
      ``population_seed``, ``difficulty``: who the subjects are. ``blend_s``: actuator cross-fade, s.
    * ``physics_hz``, ``control_hz``, ``settle_s``: of every :class:`ManipulationTask` (the control rate
      must divide into 50 ms steps).

    ``reset(options=...)`` takes ``"motions"`` (the episode's motions, in order), ``"subject"`` (an id)
    and ``"hand"`` (rebuilds the objects' tasks for that hand).

    ## Version History

    * v0: initial version.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array", "depth_array"],
        "render_fps": round(1 / HOP_S),
    }

    def __init__(
        self,
        hand: Any = "robot",
        *,
        n_motions: int = 3,
        include_kinect: bool = False,
        switch_penalty: float = 1.0,
        success_bonus: float = 10.0,
        render_mode: str | None = None,
        motions: Sequence[int | str] | None = None,
        rest_s: tuple[float, float] = (1.5, 3.0),
        initial_rest_s: float = CALIBRATION_S,
        subject_ids: Sequence[int] = tuple(range(10)),
        population_seed: int = 0,
        difficulty: str = "default",
        blend_s: float = 0.2,
        physics_hz: float = 500.0,
        control_hz: float = 100.0,
        settle_s: float = 0.25,
        width: int = 320,
        height: int = 240,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InvalidInputError(
                f"unknown render_mode {render_mode!r}; expected None or one of: "
                f"{format_choices(self.metadata['render_modes'])}"
            )
        self.render_mode = render_mode
        self.n_motions = check_count(n_motions, "n_motions", 1, 50)
        self.motions = (
            tuple(m.id for m in MOTIONS) if motions is None else check_motion_ids(motions, "motions")
        )
        self.include_kinect = check_flag(include_kinect, "include_kinect")
        self.switch_penalty = check_real(switch_penalty, "switch_penalty", low=0.0, high=1e6)
        self.success_bonus = check_real(success_bonus, "success_bonus", low=0.0, high=1e6)
        self.initial_rest_s = check_initial_rest_s(initial_rest_s)
        self.subject_ids = check_subject_ids(subject_ids)
        self.population_seed = check_count(population_seed, "population_seed", 0, 2**32 - 1)
        self.difficulty, self.rest_s = difficulty, rest_s
        self.protocol = get_preset("paper").replace(store_rgb=False)
        # Checks rest_s and difficulty now, before any episode starts.
        check_session(
            self.subject_ids[0],
            self.population_seed,
            difficulty,
            rest_s,
            initial_rest_s,
            chunk_s=HOP_S,
            protocol=self.protocol,
        )
        self.executor = PrimitiveExecutor(
            hand,
            step_s=HOP_S,
            blend_s=blend_s,
            physics_hz=physics_hz,
            control_hz=control_hz,
            settle_s=settle_s,
            width=width,
            height=height,
        )
        self.fs = float(self.protocol.emg_fs)
        self.window = round(WINDOW_S * self.fs)
        self.n_channels = 16
        emg = gym.spaces.Box(-EMG_LIMIT_UV, EMG_LIMIT_UV, (self.n_channels, self.window), np.float32)
        crop = self.protocol.crop_size
        self.observation_space = (
            gym.spaces.Dict({"emg": emg, "kinect": gym.spaces.Box(0, 65535, (crop, crop), np.uint16)})
            if self.include_kinect
            else emg
        )
        self.action_space = gym.spaces.Discrete(len(MOTIONS) + 1)
        self._subject: SimulatedSubject | None = None
        self._done = True
        self._emg = np.zeros((self.n_channels, self.window), np.float32)
        self._depth = np.zeros((crop, crop), np.uint16)

    # -- episode ---------------------------------------------------------------------------------
    def _options(self, options: dict[str, Any] | None) -> tuple[tuple[int, ...] | None, int | None]:
        motions, subject = check_reset_options(options)
        if options is not None and "hand" in options:
            self.executor.set_hand(options["hand"])
        return motions, subject

    def _draw_motions(self) -> tuple[int, ...]:
        out: list[int] = []
        while len(out) < self.n_motions:
            out += [self.motions[i] for i in self.np_random.permutation(len(self.motions))]
        return tuple(out[: self.n_motions])

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        """Start a new session (see Starting State); returns the first window and ``info``."""
        super().reset(seed=seed)
        motions, subject = self._options(options)
        motions = self._draw_motions() if motions is None else motions
        sid = (
            self.subject_ids[int(self.np_random.integers(len(self.subject_ids)))]
            if subject is None
            else subject
        )
        session_seed = int(self.np_random.integers(2**31 - 1))
        if self._subject is not None:
            self._subject.close()
        self._subject = SimulatedSubject(
            subject=SubjectModel.sample(sid, self.population_seed, self.difficulty),
            motions=motions,
            rest_s=self.rest_s,
            initial_rest_s=self.initial_rest_s,
            chunk_s=HOP_S,
            realtime=False,
            frames=self.include_kinect,
            seed=session_seed,
            protocol=self.protocol,
            prefetch=False,
        )
        self.episode_motions = motions
        self.subject_id = sid
        self._emg[:] = 0.0
        self._depth[:] = 0
        self._position, self._label, self._last_action = 0, REST_ACTION, REST_ACTION
        self._transferred: set[int] = set()
        self.executor.reset(motions[0], self.np_random)
        new = 0
        while self._position < self.window:
            new += self._read()
        self._done = False
        return self._obs(), self._info(
            min(new, self.window), {"match": 0.0, "switch": 0.0, "success": 0.0}, {}
        )

    def _read(self) -> int:
        """Take the subject's next 50 ms into the window; return its sample count (0 at the end)."""
        chunk = self._subject.read(timeout=600.0)  # type: ignore[union-attr]
        if chunk is None:
            return 0
        n = min(chunk.n_samples, self.window)
        x = chunk.samples[-n:].T
        self._emg[:, :-n] = self._emg[:, n:]
        self._emg[:, -n:] = np.clip(x, -EMG_LIMIT_UV, EMG_LIMIT_UV)
        lab = int(chunk.labels[-1])  # type: ignore[index]
        self._label = REST_ACTION if lab == REST_LABEL else lab
        if chunk.frames:
            self._depth[:] = chunk.frames[-1].depth
        self._position = chunk.stop_index
        return chunk.n_samples

    @property
    def reward_bounds(self) -> tuple[float, float]:
        """The range every step's reward lies in: ``(-switch_penalty, 1 + success_bonus)``."""
        return -self.switch_penalty, 1.0 + self.success_bonus

    def expert_action(self) -> int:
        """The oracle's action: the subject's true label at the end of the observed window (10 = rest)."""
        return int(self._label)

    _check_action = staticmethod(check_action)  # step()'s check of its action

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        """Execute ``action`` for one 50 ms hop; see the class docstring."""
        a = self._check_action(action)
        if self._done:
            raise gym.error.ResetNeeded(
                "step() called on an ended episode (or before the first reset); call reset() first"
            )
        intended, t = self._label, self._position / self.fs
        command = a != self._last_action
        self._last_action = a
        done = self.executor.command(a, t) if command and a != REST_ACTION else []
        done += self.executor.advance()
        terms = {"match": float(self.executor.executed == intended), "switch": 0.0, "success": 0.0}
        if command:
            terms["switch"] = -self.switch_penalty
        completed: dict[str, Any] = {}
        for report in done:
            self._credit(report)
            if report["success"]:
                terms["success"] += self.success_bonus
            completed = report
        new = self._read()
        terminated = self._subject.finished or new == 0  # type: ignore[union-attr]
        if terminated:
            for report in self.executor.finish():
                self._credit(report)
                completed = report
            self._done = True
        info = self._info(new, terms, completed)
        info["true_label"] = intended
        return self._obs(), float(sum(terms.values())), bool(terminated), False, info

    def _credit(self, report: dict[str, Any]) -> None:
        """Count a successful primitive for the performed motion during or after which it started."""
        if not report["success"]:
            return
        trials = [p for p in self._subject.performed if p.start_s <= report["start_s"] + 1e-9]  # type: ignore[union-attr]
        if trials and trials[-1].motion == report["motion"]:
            self._transferred.add(trials[-1].index)

    def _obs(self) -> Any:
        emg = self._emg.copy()
        return {"emg": emg, "kinect": self._depth.copy()} if self.include_kinect else emg

    def _info(self, new: int, terms: dict[str, float], completed: dict[str, Any]) -> dict[str, Any]:
        ex = self.executor
        return {
            "true_label": self._label,
            "executed": ex.executed,
            "phase": ex.phase,
            "failure": ex.failure(),
            "completed": _copy_report(completed),
            "object": _copy_report(ex.last_report),
            "reward_terms": terms,
            "transferred": len(self._transferred),
            "n_motions": len(self.episode_motions),
            "success_rate": len(self._transferred) / len(self.episode_motions),
            "is_success": len(self._transferred) == len(self.episode_motions),
            "t": self._position / self.fs,
            "fs": self.fs,
            "emg_new_samples": int(new),
            "emg_stop_index": int(self._position),
        }

    # -- rendering and lifetime ------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        """The hand's scene: ``(H, W, 3) uint8`` (rgb_array) or ``(H, W) uint16`` mm (depth_array)."""
        if self.render_mode is None:
            return None
        return self.executor.render(self.render_mode)

    def close(self) -> None:
        """Stop the subject and free the tasks' renderers."""
        if self._subject is not None:
            self._subject.close()
            self._subject = None
        self.executor.close()
        self._done = True
