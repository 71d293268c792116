"""The online recogniser: EMG chunks from a :class:`~him.stream.source.Source` in, motion decisions out.

:class:`OnlineRecognizer` runs a :class:`~him.recognition.Recognizer` fitted with ``mode="window"``
on a live stream, chunk by chunk:

1. **Conditioning.** The model's features are taken from the raw µV, as offline (the training trials
   of :func:`~him.recognition.trials_from_recording` are unfiltered), so windows are classified
   unfiltered. The segmenter sees a causal 20 Hz high-pass copy (:class:`~him.emg.filters.EMGFilter`,
   state carried across chunks), the filter the offline segmentation applies before Eq. 12–15.
2. **Threshold.** ``threshold_uV``, or Eq. 12 (:func:`~him.emg.segmentation.calibrate_threshold`, as
   offline) on the first ``calibration_s`` seconds of accepted samples. **The stream must start at
   rest.** By default (``clip_uV="auto"``) the threshold is clipped to the paper's 30–100 µV per channel
   for sEMG in µV, and to percentiles of the rest's own envelope for sEMG of unknown unit
   (:mod:`him.emg.calibration`): a replayed recording whose ``emg_unit`` is ``"counts"``, as the raw
   values of a Myo armband, whose rest noise lies far below the µV clip. No decision is made while
   calibrating; the segmenter then runs over the calibration samples too, so its segments are those
   of :func:`~him.emg.segmentation.segment` on the same signal.
3. **Segments.** :class:`~him.emg.segmentation.Segmenter` finds onsets and offsets. Rest is the state
   outside a segment, so a quiet stream never makes a decision.
4. **Windows.** At every hop of the model's ``step_s`` on the stream's sample clock (window ends at
   multiples of the hop from stream sample 0, so chunking never moves them), while a segment is open,
   the last ``window_s`` of samples are classified (:meth:`Recognizer.window_vector`, the features of
   training, and :class:`~him.stream.confidence.WindowClassifier`). A window may begin before
   the onset (its early samples are rest, still in the buffer): it counts once at least
   ``min_in_segment_s`` of it lies in the segment (from the segment's first sample), a trade between
   decision delay and windows that look like training windows, which lie wholly inside trials.
5. **Vote.** :class:`~him.stream.vote.SegmentVote`: the first decision is the majority of the first
   ``vote_n`` windows, later ones the majority of the last ``vote_n``; votes below ``min_confidence``
   are ``"rejected"`` and the current motion is held. When a segment with a decided motion closes
   (accepted or rejected by the segmenter) an ``"offset"`` returns the state to rest.

**Decisions** carry the stream index of the sample that made them (the last sample of the deciding
window; for an offset, the sample that confirmed it: ``stop + envelope + hold − 2`` in samples) and
that sample's timestamp on the source's clock. Fed the same samples in chunks of any size, the
recogniser makes the same decisions at the same indices.

**Bad input.** A chunk with a NaN/inf sample, one beyond ±10⁶ µV, or one the segmenter refuses is
dropped and counted (:attr:`OnlineRecognizer.dropped_chunks`); lost samples (``Chunk.gap_before``,
or a ``first_index`` beyond the next expected one) are counted in :attr:`lost_samples`. Both are gaps
of quiet samples on the stream's clock, as the segmenter treats a refused chunk: no window that
overlaps a gap is classified and the current motion is held, but a gap of at least the segmenter's
``envelope_s + hold_s`` ends an open segment as a relaxation would (offset, rest). :meth:`update`
raises only for a chunk of the wrong type or channel count, or out of order.

**Hybrid and Kinect models** use the latest frame delivered with the chunks (:attr:`Chunk.frames`; a
frame at ``t`` belongs to the last sample stamped at or before ``t``) at or before each window's end;
before any frame arrived, the Kinect columns of a frame without a hand (zeros, flag 0). Offline, a
window's frame is the latest of its trial (the trial's first frame before that); online the latest
frame may be from the rest before the onset. A frame's crop intrinsics come from ``camera``, or, for
a :class:`~him.stream.replay.ReplaySource`, from its recording (:meth:`check_source`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from him.depth.camera import CameraIntrinsics
from him.emg.calibration import clip_for_unit
from him.emg.filters import EMGFilter
from him.errors import InvalidInputError, NotFittedYetError
from him.motions import REST_LABEL
from him.recognition.checks import EMG_LIMIT_UV, check_number
from him.recognition.recognizer import Recognizer
from him.recognition.trials import recording_unit
from him.stream.confidence import WindowClassifier
from him.stream.online_buffers import LatestFrame, WindowBuffer
from him.stream.online_segments import StreamSegmenter
from him.stream.replay import ReplaySource
from him.stream.source import Chunk, Frame, Source
from him.stream.vote import DECISION_KINDS, Decision, SegmentVote, as_python

__all__ = ["DECISION_KINDS", "Decision", "OnlineRecognizer"]

_UNIT_SCALE = {"uV": 1.0, "mV": 1e3, "V": 1e6}


def _is_auto(clip: object) -> bool:
    return isinstance(clip, str) and clip == "auto"


class OnlineRecognizer:
    """A fitted window-mode :class:`Recognizer` run on a stream (see the module docstring).

    Args:
        recognizer: a Recognizer fitted with ``mode="window"``.
        threshold_uV: segmentation threshold on the moving RMS of the channel sum, µV; None calibrates
            it from the start of the stream, which must be rest.
        calibration_s: length of the calibration sample, s.
        clip_uV: clip of the calibrated threshold: ``"auto"`` (the clip of the stream's unit: the
            paper's 30–100 µV per channel for µV, the rest clip ``"rest"`` for a replayed recording of
            unknown unit; µV until :meth:`check_source` tells otherwise), a (low, high) range per
            channel in µV, ``"rest"``, or None (unclipped).
        vote_n: windows per vote, ≥ 1.
        min_confidence: votes of lower confidence are rejected, in [0, 1]. The default 0.4 comes from
            the synthetic ``paper`` data (``benchmarks/bench_online.py``): the same first-decision
            accuracy as 0.5 with a median delay of 260 ms instead of 300 ms, but more changes of the
            decision inside a segment; higher values trade delay for fewer, surer decisions.
        min_in_segment_s: least part of a window inside the segment for it to be classified, s, from 0
            to the model's ``window_s``.
        envelope_s, hold_s, min_duration_s, wave_ratio: the segmenter's ``window_s``, ``hold_s``,
            ``min_duration_s`` and ``wave_ratio`` (:class:`~him.emg.segmentation.Segmenter`).
        highpass_hz: edge of the segmenter's causal high-pass, Hz (None: none).
        camera: intrinsics of the frames' crops, one for all or a function of the :class:`Frame`; hybrid
            and Kinect models need it unless :meth:`check_source` takes it from a replayed recording.

    Attributes:
        recognizer, fs, n_channels, window, step: the model, its rate (Hz) and channel count, and its
            window and hop in samples.
        threshold_uV_: the threshold in use, µV (None while calibrating).
        dropped_chunks, dropped_samples: chunks dropped for their values, and their samples.
        lost_samples: samples the source lost (gaps).
        position: stream index of the next sample.

    Raises:
        NotFittedYetError: an unfitted recognizer.
        InvalidInputError: not a Recognizer, a trial-mode model, or a bad parameter (named).
    """

    def __init__(
        self,
        recognizer: Recognizer,
        *,
        threshold_uV: float | None = None,
        calibration_s: float = 3.0,
        clip_uV: tuple[float, float] | str | None = "auto",
        vote_n: int = 3,
        min_confidence: float = 0.4,
        min_in_segment_s: float = 0.1,
        envelope_s: float = 0.05,
        hold_s: float = 0.0125,
        min_duration_s: float = 0.3,
        wave_ratio: float = 0.5,
        highpass_hz: float | None = 20.0,
        camera: CameraIntrinsics | Callable[[Frame], CameraIntrinsics] | None = None,
    ) -> None:
        if not isinstance(recognizer, Recognizer):
            raise InvalidInputError(f"recognizer must be a him.Recognizer, got {type(recognizer).__name__}")
        if not hasattr(recognizer, "pipeline_"):
            raise NotFittedYetError("the Recognizer is not fitted; fit it with mode='window' first")
        if recognizer.mode != "window":
            raise InvalidInputError(
                f"OnlineRecognizer classifies sliding windows as they arrive, so it needs a Recognizer "
                f"fitted with mode='window'; this one has mode={recognizer.mode!r}: fit "
                "Recognizer(..., mode='window')"
            )
        if isinstance(vote_n, bool) or not isinstance(vote_n, int | np.integer) or vote_n < 1:
            raise InvalidInputError(f"vote_n must be an integer ≥ 1, got {vote_n!r}")
        check_number(min_confidence, "min_confidence", inclusive=True)
        if min_confidence > 1:
            raise InvalidInputError(f"min_confidence must be in [0, 1], got {min_confidence!r}")
        check_number(min_in_segment_s, "min_in_segment_s", inclusive=True)
        if min_in_segment_s > recognizer.window_s:
            raise InvalidInputError(
                f"min_in_segment_s must be at most the model's window_s = {recognizer.window_s} s, "
                f"got {min_in_segment_s!r}"
            )
        self.recognizer = recognizer
        self.fs, self.n_channels = float(recognizer.fs_), int(recognizer.n_channels_)
        self.window = int(recognizer.window_samples_)
        self.step = max(1, int(recognizer.step_s * self.fs + 0.5))  # as him.emg.features.window_starts
        self.min_in = int(min_in_segment_s * self.fs + 0.5)
        self.vote_n, self.min_confidence = int(vote_n), float(min_confidence)
        if highpass_hz is not None:
            EMGFilter(self.fs, (highpass_hz, None), notch_hz=None)  # validates the edge
        self._clip = clip_uV
        self._seg_args = {
            "threshold_uV": threshold_uV,
            "calibration_s": calibration_s,
            "clip_uV": clip_for_unit("uV") if _is_auto(clip_uV) else clip_uV,
            "segmenter": {
                "window_s": envelope_s,
                "hold_s": hold_s,
                "min_duration_s": min_duration_s,
                "wave_ratio": wave_ratio,
            },
        }
        StreamSegmenter(self.fs, self.n_channels, **self._seg_args)  # validates every argument
        self.highpass_hz = highpass_hz
        self._frame = LatestFrame(recognizer, camera)  # checks camera
        self._buffer = WindowBuffer(self.window, self.n_channels)
        self._scale = 1.0
        self._kinect = recognizer.modality != "semg"
        scaler = recognizer.pipeline_.named_steps["scale"]
        self._mean, self._sd = scaler.mean_, scaler.scale_
        self._classify_z = WindowClassifier(recognizer.pipeline_.named_steps["classifier"])
        self._vote = SegmentVote(self.vote_n, self.min_confidence)
        self.reset()

    # -- stream state ----------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the stream (a calibrated threshold too); the next chunk starts a new one at index 0."""
        self._segments = StreamSegmenter(self.fs, self.n_channels, **self._seg_args)
        self._filter = (
            None
            if self.highpass_hz is None
            else EMGFilter(self.fs, (self.highpass_hz, None), notch_hz=None, n_channels=self.n_channels)
        )
        self._buffer.reset()
        self.position = 0
        self._t_ref = (0, 0.0)  # (index, timestamp) of the latest stamped sample
        self._open, self._seg_start = False, 0
        self._vote.reset()
        self._frame.reset()
        self.dropped_chunks = self.dropped_samples = self.lost_samples = 0

    @property
    def threshold_uV_(self) -> float | None:
        """The segmentation threshold in use, µV (None while calibrating)."""
        return self._segments.threshold_uV

    @property
    def calibrating(self) -> bool:
        """True until the threshold is known."""
        return self._segments.threshold_uV is None

    @property
    def in_segment(self) -> bool:
        """True while a segment is open (as known at the last sample processed)."""
        return self._open

    @property
    def state(self) -> Any:
        """The current motion label, or :data:`~him.motions.REST_LABEL` at rest."""
        cur = self._vote.current
        return REST_LABEL if cur is None else as_python(self.recognizer.classes_[cur])

    def check_source(self, source: Source) -> None:
        """Check that ``source`` fits the model before streaming; adopt its units and camera.

        Samples in mV or V are scaled to µV; a :class:`ReplaySource` serving frames gives the crop
        intrinsics of hybrid and Kinect models when ``camera`` was not given. With ``clip_uV="auto"``
        a replayed recording of unknown unit (:func:`~him.recognition.trials.recording_unit`
        ``"counts"``) takes the rest clip; the segmenter is rebuilt for it if the stream has not begun.

        Raises:
            InvalidInputError: not a Source; a sampling rate, channel count or units (raw counts) other
                than the model's, naming both.
        """
        if not isinstance(source, Source):
            raise InvalidInputError(f"source must be a him.stream.Source, got {type(source).__name__}")
        if abs(float(source.fs) - self.fs) > 1e-9 * self.fs:
            raise InvalidInputError(
                f"the source streams at {float(source.fs):g} Hz but the model was fitted at {self.fs:g} Hz; "
                "resample the stream or fit a model at the source's rate"
            )
        if source.n_channels != self.n_channels:
            raise InvalidInputError(
                f"the source has {source.n_channels} channels but the model was fitted on {self.n_channels}"
            )
        if source.units not in _UNIT_SCALE:
            raise InvalidInputError(
                f"the source delivers {source.units!r} but the model was fitted on µV ('uV'); expected "
                f"one of: {', '.join(_UNIT_SCALE)} (scale raw counts to µV first)"
            )
        self._scale = _UNIT_SCALE[source.units]
        if _is_auto(self._clip):
            unit = recording_unit(source.recording) if isinstance(source, ReplaySource) else "uV"
            if clip_for_unit(unit) != self._seg_args["clip_uV"]:
                self._seg_args["clip_uV"] = clip_for_unit(unit)
                if self.position == 0:
                    self._segments = StreamSegmenter(self.fs, self.n_channels, **self._seg_args)
        if self._kinect and isinstance(source, ReplaySource) and source.frames:
            rec = source.recording
            self._frame.adopt_camera(
                lambda f: rec.intrinsics.cropped(tuple(rec.crop_origin[f.index]), f.depth.shape)
            )

    def run(self, source: Source) -> Iterator[Decision]:
        """Check ``source``, then yield the decisions of its chunks until it finishes, then :meth:`finish`."""
        self.check_source(source)
        for chunk in source:
            yield from self.update(chunk)
        yield from self.finish()

    # -- chunks ----------------------------------------------------------------------------------
    def update(self, chunk: Chunk) -> list[Decision]:
        """Process the next chunk; return the decisions it brought, in stream order.

        Raises:
            InvalidInputError: not a Chunk, a channel count other than the model's, or a chunk that
                starts before the end of the previous one (out of order: call :meth:`reset` for a new
                stream). Bad sample values never raise (see the module docstring).
        """
        if not isinstance(chunk, Chunk):
            raise InvalidInputError(f"chunk must be a him.stream.Chunk, got {type(chunk).__name__}")
        if chunk.n_channels != self.n_channels:
            raise InvalidInputError(
                f"the chunk has {chunk.n_channels} channels but the model was fitted on {self.n_channels}"
            )
        gap = int(chunk.first_index) - self.position
        if gap < 0:
            raise InvalidInputError(
                f"the chunk starts at stream index {chunk.first_index}, before the next expected sample "
                f"{self.position}: chunks out of order, or a new stream (call reset() first)"
            )
        out: list[Decision] = []
        if chunk.n_samples:
            self._t_ref = (int(chunk.first_index), float(chunk.timestamps[0]))
        if gap:
            self.lost_samples += gap
            out += self._advance(None, gap, None, ())
        x = chunk.samples if self._scale == 1.0 else chunk.samples * np.float32(self._scale)
        ok = bool(np.isfinite(x).all()) and (x.size == 0 or float(np.abs(x).max()) <= EMG_LIMIT_UV)
        if not ok:
            self.dropped_chunks += 1
            self.dropped_samples += chunk.n_samples
        out += self._advance(x if ok else None, chunk.n_samples, chunk.timestamps, chunk.frames)
        return out

    def finish(self) -> list[Decision]:
        """End the stream: close an open segment (an offset if a motion was decided) and :meth:`reset`."""
        last = self.position - 1
        out = []
        self._segments.finish()
        if self._vote.current is not None:
            out.append(self._offset(last, self._time(last, 0, None)))
        self.reset()
        return out

    def _time(self, index: int, pos: int, ts: np.ndarray | None) -> float:
        if ts is not None and pos <= index < pos + ts.size:
            return float(ts[index - pos])
        i0, t0 = self._t_ref
        return t0 + (index - i0) / self.fs

    def _advance(self, x: np.ndarray | None, n: int, ts: np.ndarray | None, frames: tuple) -> list[Decision]:
        """Run ``n`` samples ``x`` (None: a gap of quiet samples) through segmenter, windows and vote."""
        pos = self.position
        if x is None:
            events = self._segments.quiet(n, pos)
        else:
            hp = x.astype(np.float64) if self._filter is None else self._filter.process(x)
            events, refused = self._segments.update(hp, pos)
            if refused:
                self.dropped_chunks += 1
                self.dropped_samples += n
                x = None
        decide_from = self._segments.decide_from
        items: list[tuple[int, int, Any]] = [(i, 0, ev) for i, ev in events]
        if ts is not None:
            for f in frames:
                j = int(np.searchsorted(ts, f.t, side="right")) - 1
                items.append((pos + min(max(j, 0), n - 1), 1, f))
        first_end = -(-(pos + 1) // self.step) * self.step  # the first multiple of step in (pos, pos+n]
        items += [(e - 1, 2, None) for e in range(first_end, pos + n + 1, self.step)]
        items.sort(key=lambda it: (it[0], it[1]))
        out: list[Decision] = []
        for index, kind, item in items:
            if kind == 0:
                if item[0] == "onset":
                    self._open, self._seg_start = True, item[1]
                    self._vote.reset()
                else:
                    if self._vote.current is not None:
                        out.append(self._offset(index, self._time(index, pos, ts)))
                    self._open = False
                    self._vote.reset()
            elif kind == 1:
                self._frame.set(item)
            elif (
                self._open
                and x is not None
                and index >= decide_from
                and index + 1 - self._seg_start >= self.min_in
                and self._buffer.usable(index)
            ):
                d = self._classify(self._buffer.window_at(index, pos, x))
                if d is not None:
                    out.append(d._replace(index=index, t=self._time(index, pos, ts)))
        self._buffer.push(x, n, pos)
        self.position = pos + n
        return out

    def _classify(self, window: np.ndarray) -> Decision | None:
        kv = self._frame.vector() if self._kinect else None
        f = self.recognizer.window_vector(window, kinect_vector=kv)
        idx, conf = self._classify_z(((f - self._mean) / self._sd)[None, :])
        outcome = self._vote.add(int(idx[0]), float(conf[0]))
        if outcome is None:
            return None
        classes, names = self.recognizer.classes_, self.recognizer.class_names_
        votes = tuple(as_python(classes[v]) for v in outcome.votes)
        label, name = as_python(classes[outcome.index]), names[outcome.index]
        return Decision(outcome.kind, label, name, outcome.confidence, 0, 0.0, votes)

    def _offset(self, index: int, t: float) -> Decision:
        self._vote.reset()
        return Decision("offset", REST_LABEL, "rest", 1.0, int(index), float(t), ())
