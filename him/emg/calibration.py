"""The segmentation threshold of Eq. 12 calibrated from rest, in µV or in counts of unknown unit.

Eq. 12 itself does not depend on the unit: its threshold scales with the signal. What does is the clip
the paper puts on it, 30–100 µV; applied to the raw counts of a consumer armband (the Myo's signed 8-bit
values, whose rest noise is a few counts per channel) its lower bound lies above most of the gestures,
and the segmenter finds a fifth of them. So the clip follows the unit (:data:`EMG_UNITS`):

* ``"uV"``: the paper's clip, ``[30, 100]·√C`` µV for the sum of ``C`` channels
  (:data:`~him.emg.envelope.THRESHOLD_RANGE_UV`; see :mod:`him.emg.segmentation`).
* ``"counts"`` (the unit is not known: ``scale_uV`` is nominal): the *rest clip*
  (:data:`~him.emg.envelope.REST_CLIP`), which keeps T between the 50th and the 80th percentile of the
  rest's own envelope (the moving RMS of the sum signal of Eq. 13 over the rest sample). Below the
  median of the rest envelope a threshold would be crossed by half of the rest; above its 80th
  percentile it would lie above the weak gestures. Eq. 12's ``max/3`` reads the peak of a quiet
  sample, and real rest is not quiet: people shift their hand, so on real recordings the peak of a
  rest sample often comes from such a movement, and T from it misses the weaker gestures. The remaining
  fifth of the rest envelope above T is mostly short excursions, which the wave criterion and the
  minimum duration of :class:`~him.emg.segmentation.Segmenter` reject.

  Measured on the 51 shared Myo recordings (``benchmarks/bench_segmentation.py --only real``; cued
  gesture blocks, criterion of :func:`~him.emg.segmentation_eval.evaluate_cued_segmentation`, pooled):
  the earlier default (first 3 s, the paper's µV clip, which is 85–283 counts for 8 channels) detects
  20.4 % of the gestures with 0.08 % of the rest under false segments; Eq. 12 on the labelled rest,
  unclipped, 89.2 % with 1.30 %; with the rest clip 92.9 % with 2.30 % (targets ≥ 90 % and ≤ 3 %).
  Calibrated on the first 3 s of each recording instead (a stream without labels), the rest clip
  detects 90.4 % with 6.8 %: the start of a recording is a small sample of its rest.

Which rest:

* **Labelled rest** (:func:`calibrate_rest_threshold`, used by
  :func:`him.recognition.trials.segment_recording`): the samples labelled rest, less the first
  :data:`REST_SETTLE_S` = 0.5 s after each motion. Labels that follow a cue lag the movement (reaction
  time 0.2–0.5 s), so the motion goes on, and the muscles relax, for up to about half a second into the
  rest that the label announces. Eq. 12 is defined on a 3 s sample, and its ``max/3`` grows with the
  length of the sample (the largest of more noise is larger), so it is applied to every whole
  ``calibration_s`` window of the rest runs and T is the **median** of the window thresholds: the
  threshold of a typical 3 s of this recording's rest. When no run holds a whole window, the longest
  run is the one sample.
* **The start of a stream or signal** (:func:`~him.emg.envelope.calibrate_threshold`, used by
  :func:`~him.emg.segmentation.segment` and the online recogniser): the first ``calibration_s`` = 3 s,
  which must be rest; one window.

On the synthetic ``paper`` data (µV) the Eq. 12 value of the rest is 50–81 µV whichever rest is used,
below the paper's lower bound of 120 µV for 16 channels, so the threshold is that bound as before and
the segments are unchanged (all ten subjects, ``--only defaults``).

Scale: nothing here depends on the unit, but the envelope is computed on the sum rounded to 1/4 of its
unit (:mod:`him.emg.segmentation`) and the sum may not exceed ±10⁶: µV and ADC counts, whose rest noise
is a few units or more, are inside both bounds; a signal in volts or millivolts is not, and must be
given in µV.
"""

from __future__ import annotations

import logging

import numpy as np
import numpy.typing as npt

from him._validation import check_positive, check_real, check_sampling_rate, format_choices
from him.emg.envelope import (
    CALIBRATION_S,
    REST_CLIP,
    THRESHOLD_RANGE_UV,
    check_clip_range,
    clip_threshold,
    duration_samples,
    eq12_threshold,
    rest_envelope,
)
from him.errors import InvalidInputError
from him.motions import REST_LABEL

__all__ = [
    "EMG_UNITS",
    "REST_SETTLE_S",
    "calibrate_rest_threshold",
    "check_emg_unit",
    "clip_for_unit",
    "rest_runs",
]

logger = logging.getLogger(__name__)

EMG_UNITS: tuple[str, ...] = ("uV", "counts")
"""Units a recording's sEMG can be in: ``"uV"`` (``scale_uV`` converts counts to µV) or ``"counts"``
(the unit is not known and ``scale_uV`` is nominal, as for the Myo armband's raw values)."""
REST_SETTLE_S = 0.5
"""Rest dropped after each motion before calibrating, s: the lag of cue-based labels (see above)."""


def check_emg_unit(unit: object) -> str:
    """``unit`` if it is one of :data:`EMG_UNITS`, else raise listing them."""
    if not isinstance(unit, str) or unit not in EMG_UNITS:
        raise InvalidInputError(f"unknown emg_unit {unit!r}; expected one of: {format_choices(EMG_UNITS)}")
    return unit


def clip_for_unit(unit: str) -> tuple[float, float] | str:
    """The threshold clip for sEMG in ``unit``: the paper's µV range, or the rest clip for counts."""
    return THRESHOLD_RANGE_UV if check_emg_unit(unit) == "uV" else REST_CLIP


def rest_runs(
    labels: npt.ArrayLike, fs: float, *, rest_label: int = REST_LABEL, settle_s: float = REST_SETTLE_S
) -> np.ndarray:
    """The runs of rest in per-sample ``labels``, less ``settle_s`` after each non-rest sample.

    Args:
        labels: (n,) integer label per sample.
        fs: sampling rate, Hz.
        rest_label: the label of rest.
        settle_s: rest dropped at the start of every run that follows a motion, s (a run that starts
            the recording keeps its first samples).

    Returns:
        (k, 2) int64 rows ``[start, stop)`` of the (trimmed, non-empty) rest runs, in time order.
    """
    lab = np.asarray(labels)
    if lab.ndim != 1 or (lab.size and lab.dtype.kind not in "iu"):
        raise InvalidInputError(f"labels must be (n_samples,) integers, got {lab.dtype} of shape {lab.shape}")
    settle = int(
        check_real(settle_s, "settle_s", low=0.0, high=1e6, unit="s") * check_sampling_rate(fs) + 0.5
    )
    rest = lab == rest_label
    change = np.flatnonzero(rest[1:] != rest[:-1]) + 1
    edges = np.concatenate(
        [[0] if rest.size and rest[0] else [], change, [lab.size] if rest.size and rest[-1] else []]
    )
    starts, stops = edges[0::2].astype(np.int64), edges[1::2].astype(np.int64)
    starts = np.where(starts > 0, starts + settle, starts)
    keep = stops > starts
    return np.stack([starts[keep], stops[keep]], axis=1).astype(np.int64)


def calibrate_rest_threshold(
    u: np.ndarray,
    fs: float,
    n_channels: int,
    runs: np.ndarray,
    *,
    calibration_s: float = CALIBRATION_S,
    clip_uV: tuple[float, float] | str | None = THRESHOLD_RANGE_UV,
    window_s: float = 0.05,
) -> float:
    """Threshold T from the rest runs of the sum signal: the median of Eq. 12 over their 3 s windows.

    Args:
        u: (n,) float64 channel sum of the high-passed sEMG, µV (or counts).
        fs: sampling rate, Hz.
        n_channels: channels in the sum.
        runs: (k, 2) rest runs ``[start, stop)`` from :func:`rest_runs`.
        calibration_s: window of Eq. 12, s (the paper's 3 s sample).
        clip_uV: as in :func:`~him.emg.envelope.calibrate_threshold` (:func:`clip_for_unit`).
        window_s: the envelope window of the rest clip, s.

    Raises:
        InvalidInputError: no rest run of at least 2 samples, a bad clip, or a flat rest.
    """
    fs = check_sampling_rate(fs)
    check_clip_range(clip_uV)
    n_cal = duration_samples(check_positive(calibration_s, "calibration_s"), fs)
    lengths = runs[:, 1] - runs[:, 0] if runs.size else np.zeros(0, dtype=np.int64)
    windows = [
        (int(a) + k * n_cal, int(a) + (k + 1) * n_cal)
        for a, m in zip(runs[:, 0], lengths // n_cal, strict=True)
        for k in range(int(m))
    ]
    if not windows:
        if not lengths.size or lengths.max() < 2:
            raise InvalidInputError(
                f"no rest run of at least 2 samples to calibrate the threshold on ({lengths.size} run(s)); "
                "pass threshold_uV, or calibrate on the start of the recording"
            )
        i = int(np.argmax(lengths))
        windows = [(int(runs[i, 0]), int(runs[i, 1]))]
        logger.info(
            "no rest run of %.2f s: calibrating on the longest, %.2f s", calibration_s, lengths[i] / fs
        )
    raw = [eq12_threshold(np.abs(u[a:b])) for a, b in windows]
    peak = max(float(np.abs(u[a:b]).max()) for a, b in windows)
    envelope = None
    if clip_uV == REST_CLIP:
        window = duration_samples(check_positive(window_s, "window_s"), fs)
        envelope = np.concatenate([rest_envelope(u[a:b], window) for a, b in runs])
    sample = f"median of {len(windows)} rest window(s) of {windows[0][1] - windows[0][0]} samples"
    return clip_threshold(float(np.median(raw)), n_channels, clip_uV, envelope, peak=peak, sample=sample)
