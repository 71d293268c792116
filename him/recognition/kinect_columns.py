"""The Kinect columns of the recogniser's features: Eq. 25 of a trial's frames, or of a window's frame.

* Of a trial (:func:`kinect_trial_features`): the distance + curvature vector of Eq. 25 of every frame
  of the trial, **averaged** over the trial's valid frames, then one column ``kinect_valid_fraction``,
  the share of the trial's frames in which a hand was found; zeros and a fraction of 0 for a trial
  without any valid frame.
* Of a window (:func:`kinect_window_columns`): the vector of *one* frame, the latest of its trial
  captured at or before the window's last sample (:attr:`~him.recognition.trials.TrialData.frame_t`),
  or the trial's first frame while none was captured yet; then 1 if a hand was found in that frame,
  else 0 with zeros for the vector (:func:`frame_kinect_vector`, which an online recogniser calls on
  the latest frame delivered with the stream).

:func:`kinect_trial_features` runs blocks of trials on ``n_jobs`` threads (:mod:`him.recognition.parallel`);
the result is the same, bit for bit, whatever ``n_jobs``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from him.depth.camera import CameraIntrinsics
from him.depth.features import KinectFeatureParams, kinect_features
from him.errors import InvalidInputError
from him.recognition import parallel
from him.recognition.parallel import block_slices, thread_map
from him.recognition.trials import TrialData

__all__ = ["KinectFrame", "frame_kinect_vector", "kinect_trial_features", "kinect_window_columns"]


class KinectFrame(NamedTuple):
    """One Kinect frame as the window mode uses it.

    Attributes:
        depth: (H, W) uint16 depth crop in mm (0 = no reading).
        rgb: (H, W, 3) uint8 colour crop, or None.
        camera: intrinsics of this crop (the full camera's ``cropped`` at the crop's origin).
    """

    depth: np.ndarray
    rgb: np.ndarray | None
    camera: CameraIntrinsics


def frame_kinect_vector(
    frame: KinectFrame | None, params: KinectFeatureParams | None = None, *, use_rgb: bool = True
) -> np.ndarray:
    """Eq. 25 of one frame plus its valid flag: (D + 1,) float64, the Kinect columns of a window.

    None (no frame yet) and a frame without a hand give zeros and a flag of 0, as a trial without any
    valid frame does in :func:`kinect_trial_features`. ``use_rgb=False`` ignores the colour crop.
    """
    p = KinectFeatureParams() if params is None else params
    out = np.zeros(p.n_features + 1)
    if frame is None:
        return out
    r = kinect_features(frame.depth, frame.rgb if use_rgb else None, frame.camera, p)
    if r.valid:
        out[:-1], out[-1] = r.vector, 1.0
    return out


def _trial_frame(t: TrialData, i: int, f: int) -> KinectFrame:
    """Frame ``f`` of trial ``i`` with the intrinsics of its crop."""
    if t.intrinsics is None:
        raise InvalidInputError(f"trial {i} has {t.n_frames} depth frames but no camera intrinsics")
    origin = (0, 0) if t.crop_origin is None else (int(t.crop_origin[f][0]), int(t.crop_origin[f][1]))
    camera = t.intrinsics.cropped(origin, t.depth.shape[1:])
    return KinectFrame(t.depth[f], None if t.rgb is None else t.rgb[f], camera)


def _trial_rows(
    trials: Sequence[TrialData], block: slice, p: KinectFeatureParams, use_rgb: bool
) -> np.ndarray:
    """(len(block), D + 1) Kinect columns of ``trials[block]`` (trials named by their index in ``trials``)."""
    out = np.zeros((block.stop - block.start, p.n_features + 1))
    for row, i in enumerate(range(block.start, block.stop)):
        t = trials[i]
        if t.n_frames == 0:
            continue
        v = np.array(
            [frame_kinect_vector(_trial_frame(t, i, f), p, use_rgb=use_rgb) for f in range(t.n_frames)]
        )
        valid = v[:, -1] > 0
        if valid.any():
            out[row, :-1] = np.mean(v[valid, :-1], axis=0)
            out[row, -1] = valid.sum() / t.n_frames
    return out


def kinect_trial_features(
    trials: Sequence[TrialData],
    params: KinectFeatureParams | None = None,
    *,
    use_rgb: bool = True,
    n_jobs: int | None = 1,
    progress: bool = False,
) -> np.ndarray:
    """Eq. 25 averaged over each trial's valid frames, plus the valid fraction: (n_trials, D + 1).

    Args:
        trials: the trials.
        params: Kinect feature parameters (None: the defaults).
        use_rgb: segment the hand with the colour crops where a trial has them (False: depth alone).
        n_jobs: threads over blocks of :data:`~him.recognition.parallel.BLOCK_TRIALS` trials: 1 (this
            thread), an integer >= 1, or None / -1 for every core; the result does not depend on it.
        progress: show a progress bar over the blocks.

    Raises:
        InvalidInputError: a trial has frames but no intrinsics, or a malformed frame (the first such
            trial in order, by its index in ``trials``); a bad ``n_jobs``.
    """
    p = KinectFeatureParams() if params is None else params
    trials = list(trials)
    blocks = thread_map(
        lambda b: _trial_rows(trials, b, p, use_rgb),
        block_slices(len(trials)),
        n_jobs,
        progress="kinect features" if progress else None,
        unit=f"×{parallel.BLOCK_TRIALS} trials",
    )
    return np.vstack(blocks) if blocks else np.zeros((0, p.n_features + 1))


def _window_frames(t: TrialData, i: int, ends: np.ndarray) -> np.ndarray:
    """Index of the frame each window of trial ``i`` uses: the latest captured at or before the window's
    last sample ``ends - 1`` (a frame at ``frame_t`` belongs to sample ``floor(frame_t · fs)``), or the
    trial's first frame (in time) while none was yet."""
    if t.frame_t is None:
        raise InvalidInputError(
            f"trial {i} has {t.n_frames} depth frame(s) but no frame_t; the window mode with Kinect "
            "features takes the latest frame at or before each window's end, so it needs the frames' "
            "times (trials_from_recording sets them)"
        )
    ft = np.asarray(t.frame_t, dtype=np.float64)
    if ft.shape != (t.n_frames,) or not np.isfinite(ft).all():
        raise InvalidInputError(
            f"trial {i}: frame_t must be ({t.n_frames},) finite seconds, one per frame; got shape {ft.shape}"
        )
    order = np.argsort(ft, kind="stable")
    at = np.floor(ft[order] * t.fs)
    return order[np.maximum(np.searchsorted(at, ends - 1, side="right") - 1, 0)]


def kinect_window_columns(
    t: TrialData, i: int, ends: np.ndarray, params: KinectFeatureParams | None, use_rgb: bool
) -> np.ndarray:
    """(n_windows, D + 1) Kinect columns of the windows of trial ``t`` (index ``i``, for messages) that
    end at the samples ``ends`` (exclusive).

    Raises:
        InvalidInputError: the trial has frames but no intrinsics or no valid ``frame_t``.
    """
    p = KinectFeatureParams() if params is None else params
    if t.n_frames == 0:
        return np.zeros((ends.size, p.n_features + 1))
    use = _window_frames(t, i, ends)
    vectors = {f: frame_kinect_vector(_trial_frame(t, i, f), p, use_rgb=use_rgb) for f in np.unique(use)}
    return np.stack([vectors[f] for f in use])
