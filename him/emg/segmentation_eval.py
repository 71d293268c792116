"""Scoring a motion segmentation against ground truth: detection, onset/offset errors, false segments.

Definitions used by :func:`evaluate_segmentation` (all intervals are half-open sample ranges
``[start, stop)``):

* **Overlap.** A segment and a trial overlap when they share at least one sample; the overlap is the
  number of shared samples.
* **Matching.** One-to-one, greedy by largest overlap: all overlapping (segment, trial) pairs are
  taken in order of decreasing overlap (ties: earlier trial, then earlier segment) and a pair is kept
  when neither its segment nor its trial is matched yet. A trial is **detected** when it is matched.
  A segment that spans two trials is matched to one of them only, so merging costs detections.
* **Onset / offset error.** For a matched pair, ``(segment.start − trial.start) / fs`` and
  ``(segment.stop − trial.stop) / fs``, s, signed (positive: the segment starts / ends late).
* **Split trial.** A trial overlapped by more than one segment. **Merged segment.** A segment that
  overlaps more than one trial.
* **False segment.** A segment that overlaps no trial at all (a segment that overlaps a trial but lost
  the matching to another segment is part of a split, not false).
* **Rest.** The samples outside every trial, or, when per-sample ``labels`` are given, the samples
  labelled :data:`him.motions.REST_LABEL`.
* **"False segments in rest"** is measured two ways: ``false_rest_fraction``, the fraction of rest
  samples covered by false segments (the figure the ≤ 1 % target is read against: how much of the
  rest a detector wrongly calls motion), and ``false_per_min``, the number of false segments per
  minute of rest. ``false_segment_fraction`` is the share of all segments that are false.

:func:`ground_truth_from_labels` turns per-sample labels (e.g. the Myo recordings' 5 s rest/gesture
alternation) into the trial table this scoring needs.

**Cue-based labels** (:func:`evaluate_cued_segmentation`). Where the labels follow a cue (the Myo
protocol: rest and gesture alternate every 5 s on a prompt), the movement lags its label by a reaction
time of 0.2–0.5 s and ends up to as much after the label does, so onset and offset errors say more
about the person than about the segmenter. The criterion used for such data:

* each gesture block (a run of one non-rest label) is taken as ``[start, stop + lag_s)``, ``lag_s`` =
  :data:`CUE_LAG_S` = 0.5 s (clipped to the next block);
* a block is **detected** when a segment overlaps it by at least ``min_overlap_s`` =
  :data:`MIN_OVERLAP_S` = 0.5 s (a tenth of a 5 s block, longer than any reaction time), matched one
  to one (greedy by overlap, as above), so that a segment spanning two blocks detects one of them;
* a **false** segment overlaps no block; ``false_rest_fraction`` is the share of the rest-labelled
  samples that false segments cover, and ``busy_rest_fraction`` the share of the rest outside the
  blocks covered by any segment (segments that run on into the rest count there too).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from him._validation import check_positive, check_real
from him.errors import InvalidInputError
from him.motions import REST_LABEL

__all__ = [
    "CUE_LAG_S",
    "MIN_OVERLAP_S",
    "CuedScore",
    "SegmentationScore",
    "evaluate_cued_segmentation",
    "evaluate_segmentation",
    "ground_truth_from_labels",
]

CUE_LAG_S = 0.5
"""Lag of a movement behind its cue-based label that :func:`evaluate_cued_segmentation` allows, s."""
MIN_OVERLAP_S = 0.5
"""Overlap with a gesture block by which a segment detects it in :func:`evaluate_cued_segmentation`, s."""


class SegmentationScore(NamedTuple):
    """Scores of one segmentation against its ground truth (definitions in the module docstring).

    Attributes:
        n_trials: number of ground-truth trials.
        n_segments: number of detected segments.
        n_detected: trials matched one-to-one to a segment.
        detection_rate: ``n_detected / n_trials`` (NaN without trials).
        matched_segment: (n_trials,) int64 index of the segment matched to each trial, -1 if none.
        onset_error_s: (n_detected,) float64 signed onset errors of the detected trials in trial order, s.
        offset_error_s: (n_detected,) float64 signed offset errors, same order, s.
        median_abs_onset_error_s: median of ``|onset_error_s|``, s (NaN when nothing is detected).
        median_abs_offset_error_s: median of ``|offset_error_s|``, s (NaN when nothing is detected).
        n_false: segments that overlap no trial.
        false_segment_fraction: ``n_false / n_segments`` (0 without segments).
        false_rest_fraction: rest samples covered by false segments / rest samples (NaN without rest).
        false_per_min: ``n_false`` per minute of rest, 1/min (NaN without rest).
        rest_s: duration of rest, s.
        n_split: trials overlapped by more than one segment.
        n_merged: segments that overlap more than one trial.
    """

    n_trials: int
    n_segments: int
    n_detected: int
    detection_rate: float
    matched_segment: np.ndarray
    onset_error_s: np.ndarray
    offset_error_s: np.ndarray
    median_abs_onset_error_s: float
    median_abs_offset_error_s: float
    n_false: int
    false_segment_fraction: float
    false_rest_fraction: float
    false_per_min: float
    rest_s: float
    n_split: int
    n_merged: int


def _intervals(x: object, name: str, n_samples: int) -> np.ndarray:
    """(n, 2) int64 ``[start, stop)`` rows from segments, an (n, 2) array or a trial table; checked."""
    if isinstance(x, np.ndarray) and x.dtype.names is not None:
        if not {"start", "stop"} <= set(x.dtype.names):
            raise InvalidInputError(
                f"{name} is a structured array with fields {x.dtype.names}; it needs 'start' and 'stop'"
            )
        a = np.stack([np.asarray(x["start"]), np.asarray(x["stop"])], axis=-1).reshape(-1, 2)
    else:
        try:
            rows = [tuple(s)[:2] for s in x] if isinstance(x, Sequence) and len(x) else x
            a = np.asarray(rows)
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"{name} must be (n, 2) rows of (start, stop) or Segment objects, got {x!r:.80}"
            ) from None
        if a.size == 0:
            a = a.reshape(0, 2)
        if a.ndim != 2 or a.shape[1] != 2:
            raise InvalidInputError(
                f"{name} must be (n, 2) rows of (start, stop) or Segment objects, got shape {a.shape}"
            )
    if a.size and a.dtype.kind not in "iu":
        raise InvalidInputError(f"{name} must hold integer sample indices, got dtype {a.dtype}")
    a = a.astype(np.int64)
    start, stop = a[:, 0], a[:, 1]
    bad = np.flatnonzero((start < 0) | (stop <= start) | (stop > n_samples))
    if bad.size:
        i = int(bad[0])
        raise InvalidInputError(
            f"{name}[{i}] is [{start[i]}, {stop[i]}); each row needs 0 ≤ start < stop ≤ n_samples "
            f"= {n_samples}"
        )
    bad = np.flatnonzero(start[1:] < stop[:-1])
    if bad.size:
        i = int(bad[0])
        raise InvalidInputError(
            f"{name} must be sorted and non-overlapping; row {i} [{start[i]}, {stop[i]}) and row {i + 1} "
            f"[{start[i + 1]}, {stop[i + 1]}) are not"
        )
    return a


def _labels(labels: npt.ArrayLike, name: str = "labels") -> np.ndarray:
    lab = np.asarray(labels)
    if lab.ndim != 1:
        raise InvalidInputError(f"{name} must be (n_samples,), got shape {lab.shape}")
    if lab.size and lab.dtype.kind not in "iu":
        raise InvalidInputError(f"{name} must be integer class ids, got dtype {lab.dtype}")
    return lab.astype(np.int64)


def ground_truth_from_labels(labels: npt.ArrayLike, *, rest_label: int = REST_LABEL) -> np.ndarray:
    """Contiguous runs of one non-rest label, as a trial table for :func:`evaluate_segmentation`.

    Two adjacent runs of different non-rest labels are two trials.

    Args:
        labels: (n_samples,) integer class id per sample.
        rest_label: the id of rest (-1, :data:`him.motions.REST_LABEL`).

    Returns:
        (n_trials, 2) int64 rows ``[start, stop)`` of sample indices, in time order.

    Raises:
        InvalidInputError: ``labels`` is not 1-D or not integer.
    """
    lab = _labels(labels)
    if lab.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    change = np.flatnonzero(lab[1:] != lab[:-1]) + 1
    starts = np.concatenate([[0], change])
    stops = np.concatenate([change, [lab.size]])
    keep = lab[starts] != rest_label
    return np.stack([starts[keep], stops[keep]], axis=1).astype(np.int64)


def _overlap_pairs(seg: np.ndarray, tri: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All overlapping (segment, trial) pairs of two sorted non-overlapping interval sets, and overlaps."""
    lo = np.searchsorted(tri[:, 1], seg[:, 0], side="right")  # first trial ending after the start
    hi = np.searchsorted(tri[:, 0], seg[:, 1], side="left")  # one past the last trial starting before stop
    count = np.maximum(hi - lo, 0)
    s_idx = np.repeat(np.arange(seg.shape[0]), count)
    first = np.cumsum(count) - count
    t_idx = np.repeat(lo, count) + np.arange(s_idx.size) - np.repeat(first, count)
    overlap = np.minimum(seg[s_idx, 1], tri[t_idx, 1]) - np.maximum(seg[s_idx, 0], tri[t_idx, 0])
    return s_idx, t_idx, overlap


def _greedy_match(
    s_idx: np.ndarray, t_idx: np.ndarray, overlap: np.ndarray, n_seg: int, n_tri: int
) -> np.ndarray:
    """(n_tri,) matched segment per trial (-1 if none), pairs taken by decreasing overlap."""
    matched = np.full(n_tri, -1, dtype=np.int64)
    used = np.zeros(n_seg, dtype=np.bool_)
    for k in np.lexsort((s_idx, t_idx, -overlap)):
        s, t = s_idx[k], t_idx[k]
        if matched[t] < 0 and not used[s]:
            matched[t], used[s] = s, True
    return matched


def evaluate_segmentation(
    segments: Sequence[object] | npt.ArrayLike,
    trials_start_stop: npt.ArrayLike,
    n_samples: int,
    fs: float,
    *,
    labels: npt.ArrayLike | None = None,
) -> SegmentationScore:
    """Score detected segments against ground-truth trials (definitions in the module docstring).

    Args:
        segments: detected segments in time order, non-overlapping: :class:`him.emg.segmentation.Segment`
            objects (or any ``(start, stop, ...)`` tuples) or an (n, 2) integer array, sample indices,
            stop exclusive.
        trials_start_stop: ground truth, sorted and non-overlapping: an (n_trials, 2) integer array of
            ``[start, stop)``, or a structured trial table with ``start`` and ``stop`` fields
            (:attr:`him.data.Recording.trials`).
        n_samples: length of the recording, samples.
        fs: sampling rate, Hz (errors and rest durations are reported in seconds).
        labels: optional (n_samples,) integer label per sample; rest is then where it equals
            :data:`him.motions.REST_LABEL` instead of everything outside the trials.

    Returns:
        A :class:`SegmentationScore`.

    Raises:
        InvalidInputError: a non-positive or non-finite ``fs``; a negative or non-integer ``n_samples``;
            rows that are not integer ``0 ≤ start < stop ≤ n_samples``, not sorted or overlapping
            (the message names the rows); ``labels`` of the wrong shape or dtype.
    """
    fs = check_positive(fs, "fs")
    if isinstance(n_samples, bool) or not isinstance(n_samples, int | np.integer) or n_samples < 0:
        raise InvalidInputError(f"n_samples must be an integer ≥ 0, got {n_samples!r}")
    n_samples = int(n_samples)
    seg = _intervals(segments, "segments", n_samples)
    tri = _intervals(trials_start_stop, "trials_start_stop", n_samples)
    n_seg, n_tri = seg.shape[0], tri.shape[0]

    s_idx, t_idx, overlap = _overlap_pairs(seg, tri)
    matched = _greedy_match(s_idx, t_idx, overlap, n_seg, n_tri)
    per_seg = np.bincount(s_idx, minlength=n_seg)
    per_tri = np.bincount(t_idx, minlength=n_tri)

    det = np.flatnonzero(matched >= 0)
    onset = (seg[matched[det], 0] - tri[det, 0]) / fs
    offset = (seg[matched[det], 1] - tri[det, 1]) / fs

    if labels is None:
        edges = np.zeros(n_samples + 1, dtype=np.int64)
        np.add.at(edges, tri[:, 0], 1)
        np.add.at(edges, tri[:, 1], -1)
        rest = np.cumsum(edges[:-1]) == 0
    else:
        lab = _labels(labels)
        if lab.shape[0] != n_samples:
            raise InvalidInputError(f"labels has {lab.shape[0]} samples; n_samples is {n_samples}")
        rest = lab == REST_LABEL
    rest_cum = np.concatenate([[0], np.cumsum(rest, dtype=np.int64)])
    n_rest = int(rest_cum[-1])
    false = per_seg == 0
    false_rest = int((rest_cum[seg[false, 1]] - rest_cum[seg[false, 0]]).sum())
    n_false = int(false.sum())
    rest_s = n_rest / fs

    return SegmentationScore(
        n_trials=n_tri,
        n_segments=n_seg,
        n_detected=int(det.size),
        detection_rate=det.size / n_tri if n_tri else float("nan"),
        matched_segment=matched,
        onset_error_s=onset,
        offset_error_s=offset,
        median_abs_onset_error_s=float(np.median(np.abs(onset))) if det.size else float("nan"),
        median_abs_offset_error_s=float(np.median(np.abs(offset))) if det.size else float("nan"),
        n_false=n_false,
        false_segment_fraction=n_false / n_seg if n_seg else 0.0,
        false_rest_fraction=false_rest / n_rest if n_rest else float("nan"),
        false_per_min=n_false / (rest_s / 60.0) if n_rest else float("nan"),
        rest_s=rest_s,
        n_split=int((per_tri > 1).sum()),
        n_merged=int((per_seg > 1).sum()),
    )


class CuedScore(NamedTuple):
    """Scores of a segmentation against cue-based labels (criterion in the module docstring).

    Attributes:
        n_blocks: gesture blocks (runs of one non-rest label).
        n_segments: segments.
        n_detected: blocks matched one to one to a segment overlapping them by ``min_overlap_s``.
        detection_rate: ``n_detected / n_blocks`` (NaN without blocks).
        n_false: segments that overlap no block (extended by ``lag_s``).
        n_merged: segments that overlap more than one block.
        rest_samples: rest-labelled samples.
        false_rest_samples: rest-labelled samples covered by false segments.
        false_rest_fraction: ``false_rest_samples / rest_samples`` (NaN without rest).
        busy_rest_fraction: share of the rest outside the extended blocks covered by any segment.
    """

    n_blocks: int
    n_segments: int
    n_detected: int
    detection_rate: float
    n_false: int
    n_merged: int
    rest_samples: int
    false_rest_samples: int
    false_rest_fraction: float
    busy_rest_fraction: float


def evaluate_cued_segmentation(
    segments: Sequence[object] | npt.ArrayLike,
    labels: npt.ArrayLike,
    fs: float,
    *,
    lag_s: float = CUE_LAG_S,
    min_overlap_s: float = MIN_OVERLAP_S,
    rest_label: int = REST_LABEL,
) -> CuedScore:
    """Score segments against per-sample cue-based labels (criterion in the module docstring).

    Args:
        segments: detected segments in time order, non-overlapping (as :func:`evaluate_segmentation`).
        labels: (n_samples,) integer label per sample, ``rest_label`` at rest.
        fs: sampling rate, Hz.
        lag_s: lag allowed after each block's end, s.
        min_overlap_s: overlap with a block that detects it, s.
        rest_label: the label of rest.

    Raises:
        InvalidInputError: as :func:`evaluate_segmentation`; a negative ``lag_s`` or ``min_overlap_s``.
    """
    fs = check_positive(fs, "fs")
    lab = _labels(labels)
    n = lab.shape[0]
    lag = int(check_real(lag_s, "lag_s", low=0.0, unit="s") * fs + 0.5)
    min_overlap = max(1, int(check_real(min_overlap_s, "min_overlap_s", low=0.0, unit="s") * fs + 0.5))
    seg = _intervals(segments, "segments", n)
    blocks = ground_truth_from_labels(lab, rest_label=rest_label)
    ext = blocks.copy()
    limit = np.append(blocks[1:, 0], n)
    ext[:, 1] = np.minimum(blocks[:, 1] + lag, limit)
    s_idx, t_idx, overlap = _overlap_pairs(seg, ext)
    strong = overlap >= min_overlap
    matched = _greedy_match(s_idx[strong], t_idx[strong], overlap[strong], seg.shape[0], ext.shape[0])
    per_seg = np.bincount(s_idx, minlength=seg.shape[0])
    false = per_seg == 0
    rest = lab == rest_label
    covered = np.zeros(n + 1, dtype=np.int64)
    np.add.at(covered, seg[false, 0], 1)
    np.add.at(covered, seg[false, 1], -1)
    false_cover = np.cumsum(covered[:-1]) > 0
    any_cover = np.zeros(n + 1, dtype=np.int64)
    np.add.at(any_cover, seg[:, 0], 1)
    np.add.at(any_cover, seg[:, 1], -1)
    inside = np.zeros(n + 1, dtype=np.int64)
    np.add.at(inside, ext[:, 0], 1)
    np.add.at(inside, ext[:, 1], -1)
    outside_rest = rest & (np.cumsum(inside[:-1]) == 0)
    n_rest, n_out = int(rest.sum()), int(outside_rest.sum())
    false_rest = int((false_cover & rest).sum())
    busy = int(((np.cumsum(any_cover[:-1]) > 0) & outside_rest).sum())
    n_det = int((matched >= 0).sum())
    return CuedScore(
        n_blocks=int(blocks.shape[0]),
        n_segments=int(seg.shape[0]),
        n_detected=n_det,
        detection_rate=n_det / blocks.shape[0] if blocks.shape[0] else float("nan"),
        n_false=int(false.sum()),
        n_merged=int((per_seg > 1).sum()),
        rest_samples=n_rest,
        false_rest_samples=false_rest,
        false_rest_fraction=false_rest / n_rest if n_rest else float("nan"),
        busy_rest_fraction=busy / n_out if n_out else float("nan"),
    )
