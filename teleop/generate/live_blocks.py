"""Blocks of a simulated live subject: one rest gap and one motion at a time, IK → sEMG → Kinect.

:class:`BlockGenerator` is the producer behind :class:`teleop.generate.live.SimulatedSubject`. Each
call of :meth:`BlockGenerator.next_block` performs the next trial the way
:func:`teleop.generate.demonstrator.simulate_session` performs a whole session: the primitive's
fingertip targets go through mink IK at the control rate, the joint trajectory (rest posture around
the motion) drives :func:`him.emg.synth.synthesize_emg`, and, with frames, the Kinect renders crops of
the posed hand and object.

**Block boundaries.** A block is the rest gap before a motion, the motion and the first
:data:`SETTLE_S` of the rest after it (the last block of a finite stream holds its whole closing rest),
so consecutive blocks join in rest, after the muscles of the motion have relaxed. The synthesiser is not
streamable (each call starts its filters from zero and draws a new mains phase, baseline wander and
repetition gain), so every block is synthesised with :data:`PRE_ROLL_S` of rest before it, dropped
(the filters settle), and :data:`CROSSFADE_S` of rest after it; that tail is cross-faded into the
first samples of the next block with equal-power weights (``cos``/``sin`` of a quarter period), which
keep the variance of independent noise constant through the join. What changes at a join, inside
those 50 ms of rest: the mains phase, the wander and the per-muscle repetition gain (which scales the
rest tone too, by about ±20 %: a slow drift of the rest level from trial to trial, as in real
recordings). Motions and their electromechanical lead never touch a join.

Randomness: the seed and the subject id determine the whole stream through
``SeedSequence([seed, subject_id])`` streams of their own (the schedule, the sEMG, the Kinect), drawn
in block order, so a stream is reproducible whether or not blocks are generated ahead in a thread.
"""

from __future__ import annotations

import dataclasses
import itertools
import time
from collections.abc import Iterator, Sequence
from typing import NamedTuple

import numpy as np

from him.emg.subject import SubjectModel
from him.emg.synth import synthesize_emg
from him.joints import CANONICAL_JOINTS
from him.motions import MOTIONS, REST_LABEL, get_motion
from him.stream.source import Frame
from teleop.generate.demonstrator import SessionPlan, TrialMotion, perform, pose_scene, wrist_pose
from teleop.generate.protocol import Protocol, TrialPlan
from teleop.primitives import AMPLITUDE_RANGE, SPEED_RANGE, hand_anchors
from teleop.sim.hand import HandModel
from teleop.sim.ik import FingertipIK
from teleop.sim.kinect import KinectCamera

__all__ = [
    "CROSSFADE_S",
    "LIVE_SEED_KEY",
    "PRE_ROLL_S",
    "SETTLE_S",
    "BlockGenerator",
    "BlockTimings",
    "LiveBlock",
    "motion_order",
]

PRE_ROLL_S = 0.25
"""Rest synthesised before each block and dropped, s: the sensor's 20 Hz band-pass and the spectral
shapers start from zero state and settle within about 0.1 s."""
CROSSFADE_S = 0.05
"""Length of the equal-power cross-fade between consecutive blocks, s (in rest on both sides)."""
SETTLE_S = 0.2
"""Rest after a motion that belongs to its block, s: the join comes after the 50 ms deactivation time
constant has run four times (the electromechanical lead has ended the activity's rise even earlier)."""
LIVE_SEED_KEY = 0x4C495645
"""Spawn key of the live streams in ``SeedSequence([seed, subject_id])`` (``"LIVE"``): distinct from the
data set's streams, so the live subject has the data set's body but a session of its own."""


class BlockTimings(NamedTuple):
    """Compute time of one block, s of wall clock: IK, sEMG synthesis and Kinect rendering."""

    ik_s: float
    emg_s: float
    frames_s: float


class LiveBlock(NamedTuple):
    """One generated block of the stream (positions count samples from the stream's start).

    Attributes:
        index: block number, 0 first.
        start, stop: its samples ``[start, stop)`` on the stream.
        tick_start: its first control tick; ``q[i]`` is tick ``tick_start + i``.
        emg_uV: (stop - start, C) float32 sEMG, µV, already cross-faded with the previous block.
        labels: (stop - start,) int16: the motion id during the motion, -1 at rest.
        q: (ticks, 20) float64 canonical joint angles, radians, at the control rate.
        trial: what was performed (``start_s`` in seconds from the stream's start).
        motion_start, motion_stop: the motion's samples ``[motion_start, motion_stop)`` on the stream.
        frames: Kinect crops of the block, ``t`` in seconds from the stream's start.
        frame_pos: (m,) int64 stream sample during which each frame was captured.
        timings: the block's compute time.
    """

    index: int
    start: int
    stop: int
    tick_start: int
    emg_uV: np.ndarray
    labels: np.ndarray
    q: np.ndarray
    trial: TrialPlan
    motion_start: int
    motion_stop: int
    frames: tuple[Frame, ...]
    frame_pos: np.ndarray
    timings: BlockTimings


def motion_order(
    motions: Sequence[int] | None, n_motions: int | None, rng: np.random.Generator
) -> Iterator[int]:
    """The motion ids to perform, in order.

    A script (``motions``) is performed once, or cycled to ``n_motions`` motions when that is given.
    Random mode (``motions=None``) performs rounds of the ten motions, each round a new random
    permutation (every motion once per round, as balanced as the recording protocol, yet not
    predictable), ``n_motions`` of them or for ever when None.
    """
    if motions is not None:
        it: Iterator[int] = iter(motions) if n_motions is None else itertools.cycle(motions)
    else:
        it = (int(m) for _ in itertools.count() for m in rng.permutation(len(MOTIONS)))
    return it if n_motions is None else itertools.islice(it, n_motions)


class BlockGenerator:
    """Performs one trial after another and returns them as :class:`LiveBlock`.

    Args:
        subject: the sEMG model of the subject.
        plan: the subject's body and style (hand length, skin, amplitude and speed bias), from
            :func:`teleop.generate.demonstrator.plan_session`.
        protocol: rates, jitters and Kinect settings (``control_hz``, ``emg_fs``, ``fps``,
            ``crop_size``, ``store_rgb``, amplitude/speed/wrist spreads).
        motions, n_motions: what to perform, see :func:`motion_order`; the stream ends with it.
        rest_s: (lo, hi) range of the rest before each motion after the first and of the closing rest
            of a finite stream, s (uniform draws).
        initial_rest_s: rest before the first motion, s.
        frames: render Kinect crops at ``protocol.fps``.
        seed: the stream's seed.

    Not thread-safe; all its MuJoCo work (IK and the camera's OpenGL context, created at the first
    frame) happens in the thread that calls :meth:`next_block`, which must be the same thread
    throughout, :meth:`close` included.
    """

    def __init__(
        self,
        subject: SubjectModel,
        plan: SessionPlan,
        protocol: Protocol,
        motions: Sequence[int] | None,
        n_motions: int | None,
        rest_s: tuple[float, float],
        initial_rest_s: float,
        frames: bool,
        seed: int,
    ) -> None:
        self.subject, self.plan, self.protocol = subject, plan, protocol
        self.rate = float(protocol.control_hz)
        self.fs = float(protocol.emg_fs)
        self.samples_per_tick = round(self.fs / self.rate)
        self.rest_s, self.initial_rest_s, self.frames = rest_s, float(initial_rest_s), bool(frames)
        root = np.random.SeedSequence([int(seed), int(subject.subject_id)], spawn_key=(LIVE_SEED_KEY,))
        self._rng, self._rng_emg, self._rng_kinect = map(np.random.default_rng, root.spawn(3))
        self._order = motion_order(motions, n_motions, self._rng)
        self._next_motion = next(self._order, None)
        self.hand = HandModel(plan.hand_length, skin_rgb=plan.skin_rgb)
        self.ik = FingertipIK(self.hand.model, dt=1.0 / self.rate)
        self.anchors = hand_anchors(self.hand)
        self.rest_q = self.hand.rest_q()
        # How this subject holds the hand in this session, drawn anew (offsets from the scene's pose).
        self._wrist_pos = self._normal(protocol.wrist_pos_sd_m, 3)
        self._wrist_rpy = self._normal(np.deg2rad(protocol.wrist_rot_sd_deg), 3)
        self._camera: KinectCamera | None = None
        self._tick = 0
        self._frame = 0
        self._index = 0
        self._repetitions: dict[int, int] = {}
        self._tail: np.ndarray | None = None  # the previous block's cross-fade tail, µV
        fade = round(CROSSFADE_S * self.fs)
        x = (np.arange(fade) + 0.5) / fade
        self._fade_in = np.sin(0.5 * np.pi * x).astype(np.float32)[:, None]
        self._fade_out = np.cos(0.5 * np.pi * x).astype(np.float32)[:, None]

    def _normal(self, sd: float, n: int | None = None) -> np.ndarray:
        return sd * np.clip(self._rng.standard_normal(n), -2.5, 2.5)

    @property
    def exhausted(self) -> bool:
        """True once every motion of the order has been generated."""
        return self._next_motion is None

    def _ticks(self, seconds: float) -> int:
        return max(1, round(seconds * self.rate))

    def _trial(self, motion: int) -> tuple[TrialPlan, float]:
        """Draw the next trial's amplitude, speed and wrist pose (``start_s`` is NaN) and its rest, s."""
        p, pl = self.protocol, self.plan
        rest = self.initial_rest_s if self._index == 0 else float(self._rng.uniform(*self.rest_s))
        amp = float(np.clip(1.0 + pl.amplitude_bias + self._normal(p.amplitude_jitter), *AMPLITUDE_RANGE))
        speed = float(np.clip(1.0 + pl.speed_bias + self._normal(p.speed_jitter), *SPEED_RANGE))
        pos = self._wrist_pos + self._normal(p.trial_wrist_pos_sd_m, 3)
        rpy = self._wrist_rpy + self._normal(np.deg2rad(p.trial_wrist_rot_sd_deg), 3)
        rep = self._repetitions.get(motion, 0)
        self._repetitions[motion] = rep + 1
        trial = TrialPlan(
            self._index, motion, rep, np.nan, amp, speed, tuple(map(float, pos)), tuple(map(float, rpy))
        )
        return trial, rest

    def next_block(self) -> LiveBlock | None:
        """Generate the next block; None once the order is exhausted."""
        motion = self._next_motion
        if motion is None:
            return None
        draft, rest = self._trial(motion)
        # Drawn for every block, so the schedule of the first n motions does not depend on what follows.
        closing = float(self._rng.uniform(*self.rest_s))
        self._next_motion = next(self._order, None)
        last = self._next_motion is None

        t_ik = time.perf_counter()
        performed = perform(self.hand, self.ik, motion, draft.amplitude, draft.speed, self.anchors)
        t_emg = time.perf_counter()
        lead = rest if self._index == 0 else rest - SETTLE_S  # the previous block held SETTLE_S of it
        rest_ticks, move_ticks = self._ticks(lead), len(performed.t)
        ticks = rest_ticks + move_ticks + self._ticks(closing if last else SETTLE_S)
        pre, post = self._ticks(PRE_ROLL_S), 0 if last else self._ticks(CROSSFADE_S)
        q = np.tile(self.rest_q, (pre + ticks + post, 1))
        q[pre + rest_ticks : pre + rest_ticks + move_ticks] = performed.q
        sig = synthesize_emg(q, CANONICAL_JOINTS, self.rate, self.subject, rng=self._rng_emg, fs=self.fs)
        spt = self.samples_per_tick
        uv = sig.uV[pre * spt :]
        emg, tail = uv[: ticks * spt], uv[ticks * spt :]
        if self._tail is not None:
            m = self._tail.shape[0]
            emg[:m] = self._tail * self._fade_out[:m] + emg[:m] * self._fade_in[:m]
        self._tail = np.ascontiguousarray(tail) if post else None
        start = self._tick * spt
        labels = np.full(ticks * spt, REST_LABEL, np.int16)
        labels[rest_ticks * spt : (rest_ticks + move_ticks) * spt] = motion
        trial = dataclasses.replace(draft, start_s=(self._tick + rest_ticks) / self.rate)
        t_frames = time.perf_counter()
        frames, frame_pos = self._render(trial, performed, q[pre : pre + ticks], start, start + ticks * spt)
        t_end = time.perf_counter()

        block = LiveBlock(
            index=self._index,
            start=start,
            stop=start + ticks * spt,
            tick_start=self._tick,
            emg_uV=emg,
            labels=labels,
            q=q[pre : pre + ticks].copy(),
            trial=trial,
            motion_start=start + rest_ticks * spt,
            motion_stop=start + (rest_ticks + move_ticks) * spt,
            frames=frames,
            frame_pos=frame_pos,
            timings=BlockTimings(t_emg - t_ik, t_frames - t_emg, t_end - t_frames),
        )
        self._tick += ticks
        self._index += 1
        return block

    def _render(
        self, trial: TrialPlan, performed: TrialMotion, q: np.ndarray, start: int, stop: int
    ) -> tuple[tuple[Frame, ...], np.ndarray]:
        """Kinect crops of the frames captured during samples ``[start, stop)``.

        Frame ``f`` is captured at ``f / fps`` s, during sample ``floor(f · fs / fps)``. The hand takes
        the joint angles interpolated at that time; the trial's object follows its scripted pose, held
        at its start pose during the rest before the motion (the subject holds the next object) and at
        its end pose after it.
        """
        if not self.frames:
            return (), np.zeros(0, np.int64)
        p, fs = self.protocol, self.fs
        if self._camera is None:
            self._camera = KinectCamera(self.hand.model, rng=self._rng_kinect)
        hi = int(np.ceil(stop * p.fps / fs - 1e-9))
        fidx = np.arange(self._frame, hi)  # f < stop · fps / fs, so every frame lies before `stop`
        pos = np.minimum(np.floor(fidx * fs / p.fps + 1e-9).astype(np.int64), stop - 1)
        obj_name = get_motion(trial.motion).object
        prim = performed.primitive
        self.hand.set_root_pose(*wrist_pose(self.hand, trial))
        out = []
        for f in fidx:
            t = f / p.fps
            x = min(max(t * self.rate - self._tick, 0.0), len(q) - 1.0)
            i = min(int(x), len(q) - 2)
            w = x - i
            qi = (1 - w) * q[i] + w * q[i + 1]
            pose = prim.object_pose(np.array([t - trial.start_s]))
            pose_scene(self.hand, qi, obj_name, None if pose is None else pose[0], self.plan.body_distance)
            crop = self._camera.render_crop(self.hand.data, size=p.crop_size, rgb=p.store_rgb)
            out.append(Frame(float(t), crop.depth_mm, crop.rgb, int(f)))
        self._frame = max(self._frame, hi)
        return tuple(out), pos

    def close(self) -> None:
        """Free the camera's OpenGL context (call from the generating thread); idempotent."""
        if self._camera is not None:
            self._camera.close()
            self._camera = None
