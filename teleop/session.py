"""The teleoperation loop: an EMG stream recognised online drives a simulated hand.

:class:`TeleopSession` reads a :class:`~him.stream.Source` chunk by chunk. Per chunk: the
:class:`~him.stream.online.OnlineRecognizer` turns samples into decisions, the decisions become
commands and offsets of the :class:`~teleop.primitives.PrimitiveScheduler`, and the control ticks that
the chunk's samples cover run (:class:`~teleop.session_control.HandController`: targets → retargeting
→ IK → actuator guard → physics).

**Clocks.** Everything runs on the *stream clock*, the source's timestamps. Control ticks fall at
``t_first + k / control_hz`` (``t_first`` the first sample's timestamp); a tick runs once the stream
has covered its time (samples up to one sample period past the last one), so a replay as fast as
possible and a live stream make the same ticks. Within a chunk, decisions and ticks run in time
order; a decision is applied at its timestamp. The control clock never goes backwards: a chunk
stamped before it (late data after a stall) is applied at the current control time.

**Stalls.** A live source may deliver nothing (``read`` → None). Once nothing has arrived for
``wait_s`` of wall time (50 ms, the longest chunk a device delivers), the control clock runs on the
wall clock from the last data, so the scheduler's watchdog sees the stall (hold after 200 ms, then
rest) and the hand keeps being controlled. ``realtime=True`` also keeps every tick from running ahead
of the wall clock, for a source that is replayed as fast as possible but watched in the viewer.

**Switching.** The online recogniser re-votes at every window of a segment and may change its mind
(a new ``"motion"`` decision). A primitive is a whole in-hand skill, and a hand that blends into
another one every 100 ms performs none, so by default (``switch="commit"``) the first motion decision
of a segment starts its primitive and the later ones are only recorded until the offset.
``"settle"`` waits ``settle_s`` after the first decision and executes the decision in effect then,
``"follow"`` executes every one (:mod:`teleop.session_decisions`).

**Latencies.** Every decision is recorded with the compute time of the recogniser's update that made
it, the stream time it was applied at, the first control tick of the primitive it started, and the
wall time from its chunk's arrival to that tick's actuator command; for a source on LSL's clock
(:class:`~him.stream.LSLSource`), also the time from its sample's timestamp (stamped by the outlet) to
that command, and per chunk the time from its last sample to the commands it allowed.

**Bad samples.** The online recogniser drops a chunk with NaN/inf samples and counts it; the
scheduler keeps doing what it did (the hand holds its motion), and the commands pass the actuator
guard and the step checks of :class:`~teleop.session_control.HandController`.

**Video** (optional): at ``video_fps`` on the stream clock, the demonstrator's hand (a replayed
recording's joint angles, or the simulated subject's) on the left, the simulated hand on the right
(:mod:`teleop.session_video`), with the executed motion as the recognised label, the true label and
the EMG envelope (:func:`teleop.overlay.compose_frame`), written to a :class:`~teleop.video.VideoWriter`
the caller owns and closes. Rendering dominates such a run: about 15 ms per hand in Mesa's software
EGL, so a filmed session runs near real time (a hand that has not moved is not rendered again).

**Speed** without video, measured by ``benchmarks/bench_teleop.py`` on the 2-core test machine under
load: 10× real time with the human-like and the robot hand, the four stages (recognise, schedule +
retarget, IK, physics) about a quarter of the compute each.

**Viewer.** ``viewer=True`` opens ``mujoco.viewer.launch_passive`` on the simulated hand (synced at
most 60 times a second); closing its window ends the run like Ctrl-C. It needs a display
(``DISPLAY`` or ``WAYLAND_DISPLAY``); without one the session is refused before anything is built.

**Ctrl-C** (``KeyboardInterrupt``) stops the loop at once; :meth:`TeleopSession.run` still returns the
summary, with status ``"interrupted"``.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Mapping
from typing import Any

from tqdm.auto import tqdm

from him.errors import InvalidInputError, SimulationError
from him.recognition.recognizer import Recognizer
from him.stream.lsl import LSLSource
from him.stream.online import OnlineRecognizer
from him.stream.source import Chunk, Source
from him.stream.vote import Decision
from teleop.hands.description import HandDescription
from teleop.hands.sim_hand import SimHand
from teleop.metrics import FIDELITY_THRESHOLD, TransferMetrics
from teleop.session_args import SWITCH_MODES, check_session_args, has_display, motion_ids
from teleop.session_control import HandController
from teleop.session_decisions import DecisionRouter
from teleop.session_progress import expected_stream_s, progress_bar, status_line
from teleop.session_summary import RunState, SessionSummary, summarise
from teleop.session_timing import StageTimer
from teleop.session_truth import DemonstratorHand, TruthTracker, demonstrator_for
from teleop.session_video import FrameMaker
from teleop.video import VideoWriter

__all__ = ["SWITCH_MODES", "TeleopSession", "has_display"]


logger = logging.getLogger(__name__)

_UNIT_SCALE = {"uV": 1.0, "mV": 1e3, "V": 1e6}


class TeleopSession:
    """An online-recognised EMG stream driving a simulated hand (see the module docstring).

    Args:
        recognizer: a :class:`~him.Recognizer` fitted with ``mode="window"`` on the ten motions, or an
            :class:`~him.stream.online.OnlineRecognizer` of one (for non-default online settings).
        source: the stream; its rate and channel count must be the model's.
        hand: ``"human"``, ``"robot"``, the path of a hand ``.toml`` or a :class:`HandDescription`.
        physics_hz: physics rate, Hz (the hand's time step is ``1 / physics_hz``).
        control_hz: control (IK) rate, Hz; ``physics_hz`` must be a whole multiple of it.
        video: an open :class:`~teleop.video.VideoWriter` to write frames to, or None.
        video_fps: frames per second of stream time, at most ``control_hz``.
        demonstrator: draw the demonstrator's hand and measure execution fidelity when the source
            knows the demonstrator's joints.
        duration_s: stop after this many seconds of stream time (None: when the source ends).
        realtime: never run a control tick ahead of the wall clock (see the module docstring).
        viewer: open MuJoCo's passive viewer on the simulated hand (needs a display).
        switch: which of a segment's motion decisions the hand executes: ``"commit"`` (the first),
            ``"settle"`` (the one in effect ``settle_s`` after the first) or ``"follow"`` (every one),
            see :mod:`teleop.session_decisions`.
        settle_s: the wait of ``switch="settle"``, s (0–5).
        retarget_mode: the :class:`~teleop.hands.Retargeter`'s mapping.
        scheduler: further arguments of :class:`~teleop.primitives.PrimitiveScheduler`.
        fidelity_threshold: largest fidelity error of a successful transfer (:mod:`teleop.metrics`).
        wait_s: wall time without data after which the control clock follows the wall clock, s.
        clock: the wall clock, s (``time.monotonic``; replaceable for tests).
        settings: extra entries recorded in the summary's settings (e.g. the command line's).

    Raises:
        InvalidInputError: a recogniser that is not a fitted window-mode model of the motions, a source
            whose rate or channel count differs from the model's (naming both), an unknown hand, a bad
            rate or duration, or ``viewer`` without a display.
        DataFormatError: a hand description naming sites or bodies its MJCF lacks (listing what it
            has), or an MJCF MuJoCo cannot load.
        NotFittedYetError: an unfitted recogniser.
    """

    def __init__(
        self,
        recognizer: Recognizer | OnlineRecognizer,
        source: Source,
        hand: str | os.PathLike[str] | HandDescription = "robot",
        *,
        physics_hz: float = 500.0,
        control_hz: float = 100.0,
        video: VideoWriter | None = None,
        video_fps: float = 30.0,
        demonstrator: bool = True,
        duration_s: float | None = None,
        realtime: bool = False,
        viewer: bool = False,
        switch: str = "commit",
        settle_s: float = 0.3,
        retarget_mode: str = "opposition",
        scheduler: Mapping[str, Any] | None = None,
        fidelity_threshold: float = FIDELITY_THRESHOLD,
        wait_s: float = 0.05,
        clock: Callable[[], float] = time.monotonic,
        settings: Mapping[str, Any] | None = None,
    ) -> None:
        online = recognizer if isinstance(recognizer, OnlineRecognizer) else OnlineRecognizer(recognizer)
        online.check_source(source)  # type, rate, channels, units: before anything is built
        self.online = online
        self.source = source
        self._labels = motion_ids(online.recognizer)
        a = check_session_args(
            physics_hz=physics_hz,
            control_hz=control_hz,
            video=video,
            video_fps=video_fps,
            duration_s=duration_s,
            wait_s=wait_s,
            fidelity_threshold=fidelity_threshold,
            flags={"demonstrator": demonstrator, "realtime": realtime, "viewer": viewer},
            switch=switch,
            settle_s=settle_s,
        )
        self.physics_hz, self.control_hz, self.video_fps = a.physics_hz, a.control_hz, a.video_fps
        self.duration_s, self.wait_s, self.settle_s = a.duration_s, a.wait_s, a.settle_s
        self.realtime, self.viewer, self.switch = realtime, viewer, switch
        self.video = video
        self.clock = clock
        self.hand = SimHand(hand, video=video is not None, timestep=1.0 / self.physics_hz)
        self.controller = HandController(
            self.hand,
            control_hz=self.control_hz,
            substeps=a.substeps,
            retarget_mode=retarget_mode,
            scheduler_kw=dict(scheduler or {}),
        )
        self.joints_at = demonstrator_for(source) if demonstrator else None
        self._demo_hand = DemonstratorHand() if self.joints_at is not None else None
        c = self.controller
        self.metrics = TransferMetrics(
            c.retargeter.targets,
            c.retargeter.weights,
            {k: p.finger_mask for k, p in c.primitives.items()},
            c.masks,
            c.durations,
            self.hand.length_m,
            self._demo_hand.length_m if self._demo_hand is not None else 0.19,
            self.control_hz,
            threshold=a.fidelity_threshold,
        )
        self._scale = _UNIT_SCALE.get(source.units, 1.0)
        self._source_clock = self._lsl_clock() if isinstance(source, LSLSource) else None
        self.extra_settings = dict(settings or {})
        self.interrupted_by: KeyboardInterrupt | None = None
        self.state = RunState()
        self._ran = False

    @staticmethod
    def _lsl_clock() -> Callable[[], float]:
        import pylsl  # importable: an LSLSource was opened

        return pylsl.local_clock

    # -- the loop --------------------------------------------------------------------------------
    def run(self, progress: bool = True) -> SessionSummary:
        """Run the loop until the source ends, the duration is reached, or Ctrl-C; return the summary.

        A session runs once (the hand, the scheduler and the recogniser keep their state).

        Args:
            progress: show a progress bar over stream seconds (:func:`teleop.session_progress.progress_bar`).

        Returns:
            The :class:`~teleop.session_summary.SessionSummary`; its ``status`` says how the run ended.

        Raises:
            InvalidInputError: the session has run before.
        """
        self._start_run()
        bar = progress_bar(expected_stream_s(self.source, self.duration_s), progress)
        status, error = "finished", None
        self.interrupted_by = None
        try:
            status = self._loop(bar)
        except KeyboardInterrupt as exc:
            status, self.interrupted_by = "interrupted", exc
        except SimulationError as exc:
            status, error = "error", str(exc)
            logger.error("teleoperation stopped: %s", exc)
        finally:
            bar.close()
            self._stop_run()
        o = self.online  # its counters, before finish() resets them
        self.state.online_stats = (o.threshold_uV_, o.dropped_chunks, o.dropped_samples, o.lost_samples)
        if status in ("finished", "duration"):
            for d in self.online.finish():
                self.router.apply(d, 0.0, self.clock())
        self.metrics.finish(self.truth.trials)
        return summarise(self, status, error)

    def _start_run(self) -> None:
        if self._ran:
            raise InvalidInputError("a TeleopSession runs once; make a new one for another run")
        self._ran = True
        self.timer = StageTimer()
        self.truth = TruthTracker(self.online.fs)
        self.router = DecisionRouter(
            self.controller.scheduler, self._labels, self.switch, self.settle_s, self.metrics, self.truth
        )
        self.decisions = self.router.records
        self.state = RunState(wall0=self.clock(), wall_data=self.clock(), cpu0=time.process_time())
        self._frames = None
        if self.video is not None:
            self._frames = FrameMaker(
                self.hand,
                self.online,
                self.video,
                self.video_fps,
                self._scale,
                demonstrator=self.joints_at is not None,
            )
        self._viewer = None
        if self.viewer:
            import mujoco.viewer

            self._viewer = mujoco.viewer.launch_passive(self.hand.model, self.hand.data)
            self._viewer_sync = 0.0

    def _stop_run(self) -> None:
        if self._frames is not None:
            self._frames.close()
        if self._viewer is not None:
            self._viewer.close()

    def _loop(self, bar: tqdm) -> str:
        src = self.source
        timeout = 1.0 / self.control_hz
        while True:
            if self._done():
                return "duration"
            if src.finished:
                return "finished"
            chunk = src.read(timeout)
            if chunk is None:
                if src.finished:
                    return "finished"
                idle = self.clock() - self.state.wall_data
                if self.state.cover is not None and idle > self.wait_s:
                    self._ticks_until(self.state.cover + idle, None)
                    self.timer.end_chunk()
                if self._viewer is not None and not self._viewer.is_running():
                    return "interrupted"
                continue
            before = self.state.cover
            self._chunk(chunk)
            if self.state.cover is not None:
                bar.update(self.state.cover - (self.state.t_first if before is None else before))
                if self.state.chunks % 50 == 0:
                    bar.set_postfix_str(f"x{self._x_realtime():.1f} real time", refresh=False)
            if self._viewer is not None and not self._viewer.is_running():
                return "interrupted"

    def _done(self) -> bool:
        """Whether the next control tick lies at or beyond ``duration_s`` from the first sample."""
        return self.duration_s is not None and self.state.ticks / self.control_hz >= self.duration_s - 1e-9

    def _chunk(self, chunk: Chunk) -> None:
        self.state.wall_data = wall = self.clock()
        self.state.chunks += 1
        if chunk.n_samples == 0:
            return
        self.state.samples += chunk.n_samples
        ts = chunk.timestamps
        if self.state.t_first is None:
            self.state.t_first = float(ts[0])
        self.truth.update(chunk)
        r0 = time.perf_counter()
        decisions = self.online.update(chunk)
        compute = time.perf_counter() - r0
        self.timer.add(0, compute)
        if self._frames is not None:
            self._frames.envelope.update(chunk, self.online.in_segment)
        self.router.call(float(ts[0]), "data")
        self.state.cover = float(ts[-1]) + 1.0 / self.online.fs
        self._ticks_until(self.state.cover, decisions, compute, wall)
        if self._source_clock is not None:  # the chunk's last sample → the commands it allowed
            self.state.latency.append(self._source_clock() - float(ts[-1]))
        self.timer.end_chunk()
        self.metrics.poll(self.truth.trials, self.router.t_ctrl)

    def _ticks_until(
        self, t_end: float, decisions: list[Decision] | None, compute: float = 0.0, wall: float = 0.0
    ) -> None:
        """Run the decisions and the control ticks up to stream time ``t_end`` in time order."""
        pending = list(decisions or ())
        dt = 1.0 / self.control_hz
        while True:
            t_tick = self.state.t_first + self.state.ticks * dt
            if pending and pending[0].t <= min(t_tick, t_end) + 1e-12:
                self.router.apply(pending.pop(0), compute, wall)
                continue
            if t_tick > t_end + 1e-9:
                break
            if self._done():
                break
            self.router.due(t_tick, self.clock())
            self._tick(max(t_tick, self.router.t_ctrl))
            self.state.ticks += 1
        for d in pending:
            self.router.apply(d, compute, wall)

    def _tick(self, t: float) -> None:
        if self.realtime:
            ahead = (t - self.state.t_first) - (self.clock() - self.state.wall0)
            if ahead > 0:
                time.sleep(ahead)
        c = self.controller
        c.tick(t, self.timer)
        self.router.t_ctrl = t
        stalled = c.scheduler.stalled
        self.state.stalled_ticks += stalled
        self.state.stalls += stalled and not self.state.was_stalled
        self.state.was_stalled = stalled
        q = self.joints_at(t) if self.joints_at is not None else None
        human = None if q is None or self._demo_hand is None else self._demo_hand.tips(q)
        for n in self.metrics.tick(t, self.hand.tip_positions_palm(), human):
            rec = self.decisions[n]
            rec["start_t"] = t
            rec["to_actuator_s"] = self.clock() - rec["_wall"]
            if self._source_clock is not None:
                rec["stream_to_actuator_s"] = self._source_clock() - rec["t"]
        if self._frames is not None:
            truth = self.truth.label if self.truth.known else None
            status = status_line(
                self.hand.description.name, self.control_hz, stalled, self.online.dropped_chunks
            )
            self._frames.tick(t, q, self.router.executed, self.router.confidence, truth, self.timer, status)
        if self._viewer is not None and self.clock() - self._viewer_sync > 1 / 60:
            self._viewer.sync()
            self._viewer_sync = self.clock()

    def _x_realtime(self) -> float:
        wall = self.clock() - self.state.wall0
        if self.state.t_first is None or wall <= 0:
            return 0.0
        return (self.router.t_ctrl - self.state.t_first) / wall
