"""sEMG motion segmentation: the paper's threshold method (Section 4.1, Eq. 12–15), offline and streaming.

How the paper's equations are read here:

* **Sum signal.** Eq. 13 sums the channels, ``u(i) = Σ_j f_j(i)`` (µV); the threshold of Eq. 12 is
  computed on the same sum signal, so threshold and envelope are the same quantity. The input should be
  free of DC offset (high-pass it first, e.g. with :class:`him.emg.filters.EMGFilter`), or the offsets
  add up in the sum.
* **Threshold (Eq. 12).** From a rest sample (the first 3 s of a signal or stream; for a recording
  with labels, its labelled rest: :mod:`him.emg.calibration`), with ``a = |u|``:
  ``T = 3·mean(a)`` if ``max(a) > 30·mean(a)`` (a few spikes dominate), else ``T = max(a)/3``; then,
  for sEMG in µV, clipped to the paper's 30–100 µV, read as the range for *one channel's worth* of
  signal: the sum of ``C`` channels of independent noise grows as ``√C``, so the sum's threshold is
  clipped to ``[30, 100]·√C`` µV (120–400 µV for 16 channels; for one channel exactly the paper's
  range). A clip that did not scale would bind for most 16-channel recordings, whose summed rest noise
  alone reaches 80–165 µV in our synthetic data, and flood the rest periods with false segments. For
  counts of unknown unit the clip is relative to the rest's own envelope (``clip_uV="rest"``).
* **Envelope (Eq. 13).** ``F_p(t) = (1/l) Σ_{i=t−l+1..t} u(i)²`` is a moving power (µV²); it is compared
  with the amplitude threshold as its square root, the moving RMS ``r(t) = sqrt(F_p(t))`` (µV), against
  ``T`` (µV): like with like. Before the stream has ``l`` samples the missing ones count as zeros, as if
  the stream were preceded by silence. ``u`` is rounded to 1/4 µV and the window sums are kept in exact
  int64 arithmetic, so the envelope of a sample does not depend on how the stream was cut into chunks;
  the rounding error (power 1/192 µV²) is far below any threshold of 30 µV or more (or, for counts,
  below the rest noise of a few counts summed over the channels).
* **Onset and offset.** A segment opens when ``r > T`` for ``s`` consecutive samples; its ``start`` is
  the first of them, the sample whose entry into the window lifted the power above ``T``. It closes
  when ``r ≤ T`` for ``s`` consecutive samples; if the first of them is ``t'``, the sample that left
  the window there is ``t' − l``, the last one that carried the contraction, so ``stop = t' − l + 1``
  (exclusive; at least ``start + 1``). The window's delay is thus compensated at the end, where it would
  otherwise lengthen every segment by ``l``. ``l = 200`` and ``s = 50`` samples at 4 kHz are
  ``window_s = 0.05`` s and ``hold_s = 0.0125`` s; any rate works, windows round to whole samples
  (half up) and are clamped to ≥ 1 sample (at 200 Hz: 10 and 3 samples).
* **Wave criterion (Eq. 14–15).** The printed equations are garbled; they say a peak counts as a wave
  when it stands out by at least half of the local range (Eq. 15, ``0.5·(max − min)``). Implemented as a
  rejection of spurious segments: with ``P`` the segment's peak envelope and ``b`` the baseline (the
  lowest full-window envelope while the segmenter was idle before the onset), the segment is kept only
  if the threshold lies in the lower part of its rise, ``T − b ≤ wave_ratio · (P − b)``
  (``wave_ratio = 0.5``: the threshold is below the half-range level ``(P + b)/2`` of Eq. 15). This
  rejects noise excursions that barely cross ``T``; ``wave_ratio = 1`` disables it. A segment that
  begins before any full window was seen has no baseline and passes.
* **Minimum duration.** Segments shorter than ``min_duration_s`` (0.3 s) are rejected too: an electrode
  spike lifts the power for one window but gives a segment of a few samples, and a brief burst of
  tonic activity in rest is not a motion (in-hand motions last seconds).

:class:`Segmenter` (:mod:`him.emg.segmenter`) is the one implementation; :func:`segment` runs it over a
whole (n, C) signal and :func:`segment_sum` over a channel sum already formed, so offline and streaming
give identical segments. The threshold is calibrated by :func:`calibrate_threshold` on the first
``calibration_s``; how it is clipped in µV and in counts of unknown unit, and how it is calibrated from
the rest labels of a recording (:func:`him.recognition.trials.segment_recording`), is documented in
:mod:`him.emg.calibration`.

**The channel sum first.** Eq. 13 needs only the channel sum ``u``, and a linear filter of the sum is
the sum of the filtered channels, so a recording is summed first (for int16 counts exactly, see
:func:`sum_counts`) and only the one sum signal is high-passed: one pass over the stored samples
instead of a filter per channel. The segments equal those of the per-channel path up to float64
rounding of the filter, which moves the envelope by far less than its 1/4 µV resolution.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from him._validation import check_emg, check_positive, check_sampling_rate
from him.emg.envelope import (
    CALIBRATION_S,
    REST_CLIP,
    THRESHOLD_RANGE_UV,
    calibrate_threshold,
    check_clip_range,
    clip_threshold,
    duration_samples,
    eq12_threshold,
    moving_rms,
    rest_envelope,
    sum_channels,
)
from him.emg.segmenter import Segment, Segmenter, SegmentEvent, check_durations
from him.errors import InvalidInputError

__all__ = [
    "CALIBRATION_S",
    "REST_CLIP",
    "THRESHOLD_RANGE_UV",
    "Segment",
    "SegmentEvent",
    "Segmenter",
    "calibrate_threshold",
    "moving_rms",
    "segment",
    "segment_sum",
    "sum_counts",
]

_SUM_BLOCK_ROWS = 1 << 14
"""Rows per block of :func:`sum_counts` (16 channels: 512 KB of float32, within the L2 cache)."""


def segment(
    emg_uV: npt.ArrayLike,
    fs: float,
    *,
    threshold_uV: float | None = None,
    calibration_s: float = CALIBRATION_S,
    clip_uV: tuple[float, float] | str | None = THRESHOLD_RANGE_UV,
    window_s: float = 0.05,
    hold_s: float = 0.0125,
    min_duration_s: float = 0.3,
    wave_ratio: float = 0.5,
) -> list[Segment]:
    """Segments of a whole recording, by the same :class:`Segmenter` that serves streams.

    Args:
        emg_uV: (n, C) sEMG, µV (or counts, with ``clip_uV="rest"``).
        fs: sampling rate, Hz.
        threshold_uV: threshold T, µV; by default :func:`calibrate_threshold` on the first
            ``calibration_s`` seconds, which must then be rest.
        calibration_s: length of that rest sample, s.
        clip_uV: the per-channel clip of the calibrated threshold (the paper's 30–100 µV), for sEMG in
            µV; ``"rest"`` clips it to percentiles of the rest's own envelope, for signals of unknown
            unit such as the raw counts of a consumer armband (:mod:`him.emg.calibration`); ``None``
            leaves Eq. 12 unclipped.
        window_s, hold_s, min_duration_s, wave_ratio: as in :class:`Segmenter`.

    Returns:
        The accepted segments in time order; ``[]`` for a recording without motion.

    Raises:
        InvalidInputError: ``fs`` outside 1 Hz – 1 MHz (checked first), any other bad argument (checked
            before the samples), a bad shape, dtype or sample, more channels than samples (a
            channels-first array) or than 256, a channel sum beyond ±1e6 µV, or a rest sample from
            which no threshold can be calibrated (see :func:`calibrate_threshold`).
    """
    fs = check_sampling_rate(fs)
    check_durations(fs, window_s, hold_s, min_duration_s, wave_ratio)
    if threshold_uV is not None:
        threshold_uV = check_positive(threshold_uV, "threshold_uV")
    else:
        check_positive(calibration_s, "calibration_s")
        check_clip_range(clip_uV)
    x = check_emg(emg_uV, "emg_uV")
    if threshold_uV is None:
        if x.shape[0] < 2:
            raise InvalidInputError(
                f"emg_uV has {x.shape[0]} samples; calibrating the threshold needs at least 2 "
                "(or pass threshold_uV)"
            )
        threshold_uV = calibrate_threshold(
            x, fs, duration_s=calibration_s, clip_uV=clip_uV, window_s=window_s
        )
    segmenter = Segmenter(
        fs,
        threshold_uV,
        window_s=window_s,
        hold_s=hold_s,
        min_duration_s=min_duration_s,
        wave_ratio=wave_ratio,
        n_channels=x.shape[1],
    )
    events = segmenter.update(x) + segmenter.finish()
    return [e.segment for e in events if e.kind == "segment"]


def segment_sum(
    u: npt.ArrayLike,
    fs: float,
    n_channels: int,
    *,
    threshold_uV: float | None = None,
    calibration_s: float = CALIBRATION_S,
    clip_uV: tuple[float, float] | str | None = THRESHOLD_RANGE_UV,
    window_s: float = 0.05,
    hold_s: float = 0.0125,
    min_duration_s: float = 0.3,
    wave_ratio: float = 0.5,
) -> list[Segment]:
    """:func:`segment` of a signal given as its channel sum: the fast path for whole recordings.

    Args:
        u: (n,) channel sum of the (high-passed) sEMG, µV (or counts).
        fs: sampling rate, Hz.
        n_channels: channels in the sum (the √C of the paper's clip).
        threshold_uV, calibration_s, clip_uV, window_s, hold_s, min_duration_s, wave_ratio: as in
            :func:`segment`; the default threshold is Eq. 12 on the first ``calibration_s`` of ``u``.

    Returns:
        The segments :func:`segment` finds on an (n, C) signal whose channel sum is ``u``.

    Raises:
        InvalidInputError: as :func:`segment`; ``u`` not 1-D real, or non-finite.
    """
    fs = check_sampling_rate(fs)
    check_durations(fs, window_s, hold_s, min_duration_s, wave_ratio)
    if threshold_uV is not None:
        threshold_uV = check_positive(threshold_uV, "threshold_uV")
    else:
        check_positive(calibration_s, "calibration_s")
        check_clip_range(clip_uV)
    s = np.asarray(u)
    if s.ndim != 1 or s.dtype.kind not in "iuf":
        raise InvalidInputError(f"u must be the (n,) channel sum, got {s.dtype} of shape {s.shape}")
    s = s.astype(np.float64, copy=False)
    if threshold_uV is None:
        n = min(s.shape[0], duration_samples(calibration_s, fs))
        if n < 2:
            raise InvalidInputError(
                f"u has {s.shape[0]} samples; calibrating the threshold needs at least 2 "
                "(or pass threshold_uV)"
            )
        if not np.isfinite(s[:n]).all():
            i = int(np.flatnonzero(~np.isfinite(s[:n]))[0])
            raise InvalidInputError(f"u is {s[i]} at sample {i}; the channel sum must be finite")
        a = np.abs(s[:n])
        env = rest_envelope(s[:n], duration_samples(window_s, fs)) if clip_uV == REST_CLIP else None
        threshold_uV = clip_threshold(
            eq12_threshold(a), n_channels, clip_uV, env, peak=float(a.max()), sample=f"first {n} samples"
        )
    segmenter = Segmenter(
        fs,
        threshold_uV,
        window_s=window_s,
        hold_s=hold_s,
        min_duration_s=min_duration_s,
        wave_ratio=wave_ratio,
    )
    events = segmenter.update_sum(s) + segmenter.finish()
    return [e.segment for e in events if e.kind == "segment"]


def sum_counts(emg: np.ndarray) -> np.ndarray:
    """Exact channel sum (n,) float64 of integer sEMG ``emg`` (n, C) of at most 16 bits, in one pass.

    Blocks of rows are converted to float32 and multiplied by a vector of ones: every partial sum is an
    integer below 2**24 for up to 512 channels of int16, so float32 adds them exactly, in any order.
    Other dtypes are summed channel by channel in float64 (:func:`him.emg.envelope.sum_channels`).
    """
    x = np.asarray(emg)
    if x.dtype.kind not in "iu" or x.dtype.itemsize > 2 or x.ndim != 2 or x.shape[1] > 512:
        return sum_channels(x)
    n = x.shape[0]
    out = np.empty(n, dtype=np.float64)
    ones = np.ones(x.shape[1], dtype=np.float32)
    block = np.empty((min(n, _SUM_BLOCK_ROWS), x.shape[1]), dtype=np.float32)
    for a in range(0, n, _SUM_BLOCK_ROWS):
        b = min(n, a + _SUM_BLOCK_ROWS)
        np.copyto(block[: b - a], x[a:b], casting="unsafe")
        out[a:b] = block[: b - a] @ ones
    return out
