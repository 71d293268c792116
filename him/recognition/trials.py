"""Trials: the per-trial inputs of the recogniser, cut from recordings.

A trial is a :class:`TrialData`: its sEMG in µV with the sampling rate, and the Kinect crops taken
while it was performed. :func:`trials_from_recording` cuts a :class:`~him.data.Recording` into trials,
either by its ground-truth trial table or by the segmentation of Eq. 12–15.

:func:`segment_recording` is the one place that segments a whole recording, with defaults that work
whatever the unit of its sEMG (:func:`recording_unit`):

* **Threshold from rest.** Eq. 12 is calibrated on the recording's rest-labelled samples (the median
  over their 3 s windows, less half a second after each motion for the lag of cue-based labels;
  :func:`him.emg.calibration.calibrate_rest_threshold`); a recording without rest labels calibrates on
  its first ``calibration_s``, which must be rest.
* **Clip by unit.** The paper's 30–100 µV per channel for sEMG in µV; for counts of unknown unit the
  rest clip, between the 50th and 80th percentiles of the rest's own envelope
  (:func:`him.emg.calibration.clip_for_unit`). Both are documented and measured in
  :mod:`him.emg.calibration`.
* **The channel sum first.** The int16 counts are summed exactly (:func:`him.emg.segmentation.sum_counts`)
  and only the sum is high-passed at 20 Hz (removing the DC offsets that would add up in it) and
  segmented (:func:`him.emg.segmentation.segment_sum`): by linearity the same signal as the sum of the
  high-passed channels, at the cost of one pass over the stored samples.

For recordings of unknown unit each trial carries ``rest_rms_uV``, the per-channel RMS of the
high-passed rest, from which ``zc_eps_uV="auto"`` / ``ssc_eps_uV="auto"`` set the ZC and SSC thresholds
(:func:`him.emg.features.eps_from_rest`).

:func:`read_trials` reads the recordings of a data set and cuts them, on threads: one recording is read
while those read before it are segmented and cut.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Sequence
from typing import Any, NamedTuple, Protocol

import numpy as np

from him._validation import format_choices
from him.data.recording import Recording
from him.depth.camera import CameraIntrinsics
from him.emg.calibration import calibrate_rest_threshold, check_emg_unit, clip_for_unit, rest_runs
from him.emg.envelope import CALIBRATION_S
from him.emg.filters import EMGFilter
from him.emg.segmentation import Segment, segment_sum, sum_counts
from him.errors import InvalidInputError
from him.recognition.choices import TRIAL_SOURCES
from him.recognition.parallel import thread_map

__all__ = [
    "REST_SOURCES",
    "SEGMENT_HIGHPASS_HZ",
    "TRIAL_SOURCES",
    "RecordingTrials",
    "TrialData",
    "TrialSet",
    "check_trials",
    "read_trials",
    "recording_unit",
    "segment_recording",
    "trials_from_recording",
]

logger = logging.getLogger(__name__)

REST_SOURCES: tuple[str, ...] = ("labels", "start")
"""Where :func:`segment_recording` calibrates the threshold: the rest labels, or the first seconds."""
SEGMENT_HIGHPASS_HZ = 20.0
"""Edge of the high-pass applied to the channel sum before segmenting, Hz."""


class TrialData(NamedTuple):
    """One trial: sEMG and the Kinect frames recorded during it.

    Attributes:
        emg_uV: (n, C) float32 sEMG, µV.
        fs: EMG sampling rate, Hz.
        depth: (k, H, W) uint16 depth crops in mm (0 = no reading), or None (no frames).
        rgb: (k, H, W, 3) uint8 colour crops, or None (depth alone).
        intrinsics: intrinsics of the full camera image, or None without frames.
        crop_origin: (k, 2) int (row, col) of each crop's top-left pixel in the full image, or None.
        frame_t: (k,) float64 capture time of each frame, s from the trial's first EMG sample (may be
            negative for a frame just before it), or None when unknown; the window mode with Kinect
            features needs it.
        rest_rms_uV: (C,) float64 RMS of each channel over the rest of the trial's recording (20 Hz
            high-passed), in the unit of ``emg_uV``; set by :func:`trials_from_recording` for
            recordings of unknown unit (``emg_unit="counts"``), where the ZC/SSC thresholds
            ``"auto"`` follow it; None for sEMG in µV, where they keep their µV values.
    """

    emg_uV: np.ndarray
    fs: float
    depth: np.ndarray | None = None
    rgb: np.ndarray | None = None
    intrinsics: CameraIntrinsics | None = None
    crop_origin: np.ndarray | None = None
    frame_t: np.ndarray | None = None
    rest_rms_uV: np.ndarray | None = None

    @property
    def n_frames(self) -> int:
        """Number of Kinect frames k (0 without depth)."""
        return 0 if self.depth is None else int(self.depth.shape[0])


class TrialSet(NamedTuple):
    """What :func:`trials_from_recording` returns: trials, labels (n,) motion ids and repetitions (n,)."""

    trials: list[TrialData]
    labels: np.ndarray
    repetitions: np.ndarray


def _frames(rec: Recording, idx: np.ndarray, start: int) -> dict:
    if rec.depth is None or idx.size == 0:
        return {}
    return {
        "depth": rec.depth[idx],
        "rgb": None if rec.rgb is None else rec.rgb[idx],
        "intrinsics": rec.intrinsics,
        "crop_origin": rec.crop_origin[idx],
        "frame_t": rec.frame_t[idx] - start / rec.fs,
    }


def recording_unit(rec: Recording) -> str:
    """The unit of ``rec``'s sEMG, one of :data:`him.emg.calibration.EMG_UNITS`.

    ``attrs["emg_unit"]`` when present; else ``"counts"`` when a free-text ``attrs["emg_units"]`` speaks
    of counts (as the Myo loader's did), else ``"uV"``.

    Raises:
        InvalidInputError: an ``emg_unit`` that is not one of the units.
    """
    unit = rec.attrs.get("emg_unit")
    if unit is not None:
        return check_emg_unit(unit)
    legacy = rec.attrs.get("emg_units")
    return "counts" if isinstance(legacy, str) and "count" in legacy.lower() else "uV"


def _high_passed_sum(rec: Recording) -> np.ndarray:
    """The recording's channel sum, µV, high-passed at :data:`SEGMENT_HIGHPASS_HZ`: (n,) float64."""
    u = sum_counts(rec.emg)
    u *= rec.scale_uV
    hp = EMGFilter(rec.fs, (SEGMENT_HIGHPASS_HZ, None), notch_hz=None, n_channels=1)
    return hp.process(u[:, None])[:, 0]


def segment_recording(
    rec: Recording,
    *,
    threshold_uV: float | None = None,
    rest: str = "labels",
    calibration_s: float = CALIBRATION_S,
    clip_uV: tuple[float, float] | str | None = "auto",
    window_s: float = 0.05,
    hold_s: float = 0.0125,
    min_duration_s: float = 0.3,
    wave_ratio: float = 0.5,
) -> list[Segment]:
    """Segments of a whole recording (Eq. 12–15), calibrated from its rest (see the module docstring).

    Args:
        rec: the recording.
        threshold_uV: threshold T on the moving RMS of the channel sum, in the unit of the sEMG; None
            calibrates it.
        rest: ``"labels"`` calibrates on the rest-labelled samples (on the first ``calibration_s`` when
            the recording has none), ``"start"`` on the first ``calibration_s``.
        calibration_s: the Eq. 12 sample, s (the paper's 3 s).
        clip_uV: ``"auto"`` (the clip of :func:`recording_unit`'s unit), or as in
            :func:`him.emg.segmentation.segment`.
        window_s, hold_s, min_duration_s, wave_ratio: as in :class:`him.emg.segmentation.Segmenter`.

    Returns:
        The accepted segments in time order (sample indices of ``rec``).

    Raises:
        InvalidInputError: an unknown ``rest`` or unit, or as :func:`him.emg.segmentation.segment_sum`.
    """
    if rest not in REST_SOURCES:
        raise InvalidInputError(f"unknown rest {rest!r}; expected one of: {format_choices(REST_SOURCES)}")
    if isinstance(clip_uV, str) and clip_uV == "auto":
        clip_uV = clip_for_unit(recording_unit(rec))
    kw = {"window_s": window_s, "hold_s": hold_s, "min_duration_s": min_duration_s, "wave_ratio": wave_ratio}
    u = _high_passed_sum(rec)
    if threshold_uV is None and rest == "labels":
        runs = rest_runs(rec.emg_label, rec.fs)
        if runs.size:
            threshold_uV = calibrate_rest_threshold(
                u,
                rec.fs,
                rec.n_channels,
                runs,
                calibration_s=calibration_s,
                clip_uV=clip_uV,
                window_s=window_s,
            )
        else:
            logger.info(
                "subject %d: no rest labels; calibrating on the first %g s", rec.subject_id, calibration_s
            )
    return segment_sum(
        u,
        rec.fs,
        rec.n_channels,
        threshold_uV=threshold_uV,
        calibration_s=calibration_s,
        clip_uV=clip_uV,
        **kw,
    )


def _rest_rms(rec: Recording) -> np.ndarray | None:
    """(C,) RMS of each high-passed channel over the recording's rest runs, or None without rest."""
    runs = rest_runs(rec.emg_label, rec.fs)
    total = np.zeros(rec.n_channels)
    count = 0
    for a, b in runs:
        hp = EMGFilter(rec.fs, (SEGMENT_HIGHPASS_HZ, None), notch_hz=None).process(rec.emg[a:b])
        total += np.einsum("ij,ij->j", hp, hp)
        count += b - a
    return np.sqrt(total / count) * rec.scale_uV if count else None


def trials_from_recording(
    rec: Recording,
    *,
    source: str = "trials",
    segments: Sequence[Segment] | None = None,
    **segment_kwargs: object,
) -> TrialSet:
    """Cut a recording into trials.

    Args:
        rec: the recording.
        source: ``"trials"`` uses the ground-truth trial table (frames by ``frame_trial``);
            ``"segmentation"`` the segments of :func:`segment_recording` (threshold from the rest,
            clip by unit, 20 Hz high-pass of the channel sum; features are then taken from the
            unfiltered µV inside each segment). A segment is labelled with the motion of the
            ground-truth trial it overlaps most; segments that overlap no trial (false detections)
            are dropped and counted in the log. Frames are those whose ``frame_t`` lies inside the
            segment.
        segments: with ``source="segmentation"``, segments already found by :func:`segment_recording`
            (which then is not run again).
        segment_kwargs: keywords of :func:`segment_recording` (``threshold_uV``, ``window_s``, …).

    Returns:
        A :class:`TrialSet`; for a recording without any motion, empty lists and arrays (not an error).
        Trials of a recording whose unit is ``"counts"`` carry ``rest_rms_uV``.

    Raises:
        InvalidInputError: an unknown ``source``, or segments given with ``source="trials"``.
    """
    if source not in TRIAL_SOURCES:
        raise InvalidInputError(
            f"unknown source {source!r}; expected one of: {format_choices(TRIAL_SOURCES)}"
        )
    if segments is not None and source != "segmentation":
        raise InvalidInputError(f"segments are the trials of source='segmentation', not of {source!r}")
    scale = np.float32(rec.scale_uV)

    def emg(a: int, b: int) -> np.ndarray:  # as rec.emg_uV()[a:b], converting only the trial
        return rec.emg[a:b].astype(np.float32) * scale

    rest_rms = _rest_rms(rec) if recording_unit(rec) == "counts" else None
    extra = {} if rest_rms is None else {"rest_rms_uV": rest_rms}
    trials: list[TrialData] = []
    labels: list[int] = []
    reps: list[int] = []
    if source == "trials":
        for i in range(rec.n_trials):
            t = rec.trial(i)
            x = emg(t.samples.start, t.samples.stop)
            trials.append(TrialData(x, rec.fs, **_frames(rec, t.frames, t.samples.start), **extra))
            labels.append(t.motion)
            reps.append(t.repetition)
    else:
        if segments is None:
            segments = segment_recording(rec, **segment_kwargs)
        starts, stops = rec.trials["start"].astype(np.int64), rec.trials["stop"].astype(np.int64)
        dropped = 0
        for s in segments:
            overlap = np.minimum(stops, s.stop) - np.maximum(starts, s.start)
            if overlap.size == 0 or overlap.max() <= 0:
                dropped += 1
                continue
            j = int(np.argmax(overlap))
            idx = np.flatnonzero((rec.frame_t >= s.start / rec.fs) & (rec.frame_t < s.stop / rec.fs))
            trials.append(TrialData(emg(s.start, s.stop), rec.fs, **_frames(rec, idx, s.start), **extra))
            labels.append(int(rec.trials["motion"][j]))
            reps.append(int(rec.trials["repetition"][j]))
        if dropped:
            logger.info("subject %d: %d segment(s) outside every trial dropped", rec.subject_id, dropped)
    if not trials:
        logger.info("subject %d: no motion trials in this recording", rec.subject_id)
    return TrialSet(trials, np.asarray(labels, dtype=np.int64), np.asarray(reps, dtype=np.int64))


def check_trials(X: object) -> list[TrialData]:
    if isinstance(X, TrialData) or not isinstance(X, Sequence | np.ndarray):
        raise InvalidInputError(f"X must be a sequence of TrialData, got {type(X).__name__}")
    out = list(X)
    for i, t in enumerate(out):
        if not isinstance(t, TrialData):
            raise InvalidInputError(f"X[{i}] must be a TrialData, got {type(t).__name__}")
    return out


class RecordingSource(Protocol):
    """What :func:`read_trials` reads: a :class:`~him.data.Dataset`, or recordings held alike."""

    def __len__(self) -> int: ...

    def read(self, i: int, *, load_frames: bool = True) -> Recording: ...


class RecordingTrials(NamedTuple):
    """The trials of one recording, as :func:`read_trials` returns them.

    Attributes:
        subject_id: the recording's subject.
        attrs: the recording's attributes (``session``, ``class_names``, …).
        trials: its :class:`TrialSet`.
        segmentation: ``(start, stop)`` of its :func:`segment_recording`, s of ``time.perf_counter``,
            or None when it was not segmented.
    """

    subject_id: int
    attrs: dict[str, Any]
    trials: TrialSet
    segmentation: tuple[float, float] | None


_READ_LOCK = threading.Lock()
"""One recording file is read at a time: HDF5 serves one call at a time anyway, and reading from several
threads at once is not safe in every h5py build."""


def read_trials(
    dataset: RecordingSource,
    *,
    source: str = "trials",
    segment: bool = False,
    load_frames: bool = True,
    n_jobs: int | None = 1,
    progress: bool = False,
) -> list[RecordingTrials]:
    """Read every recording of ``dataset`` and cut it into trials (:func:`trials_from_recording`).

    With ``n_jobs`` > 1 the recordings are read one at a time, in order, on a pool of threads, each
    segmented and cut while the next is read (the reads release the GIL); the trials are those of the
    serial loop, in the same order. Each thread holds one recording at a time (then only its trials).

    Args:
        dataset: the recordings.
        source: as in :func:`trials_from_recording`; ``"segmentation"`` segments every recording.
        segment: segment every recording with :func:`segment_recording` whatever the ``source`` (and
            time it).
        load_frames: read the Kinect frames.
        n_jobs: threads (None / -1: every core; 1: this thread).
        progress: show a progress bar over the recordings.

    Returns:
        One :class:`RecordingTrials` per recording, in order.

    Raises:
        InvalidInputError: an unknown ``source`` or a bad ``n_jobs``. The errors of reading, segmenting
            and cutting the first recording in order that fails.
    """
    if source not in TRIAL_SOURCES:
        raise InvalidInputError(
            f"unknown source {source!r}; expected one of: {format_choices(TRIAL_SOURCES)}"
        )

    def one(i: int) -> RecordingTrials:
        with _READ_LOCK:
            rec = dataset.read(i, load_frames=load_frames)
        kw, interval = {}, None
        if segment or source == "segmentation":
            t0 = time.perf_counter()
            kw["segments"] = segment_recording(rec)
            interval = (t0, time.perf_counter())
        if source != "segmentation":
            kw = {}
        ts = trials_from_recording(rec, source=source, **kw)
        return RecordingTrials(rec.subject_id, rec.attrs, ts, interval)

    bar = "reading recordings" if progress else None
    return thread_map(one, range(len(dataset)), n_jobs, progress=bar, unit="rec")
