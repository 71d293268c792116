"""The feature step of the recogniser's pipeline (Eq. 25–26), over trials (:mod:`him.recognition.trials`).

:class:`TrialData`, :class:`TrialSet` and :func:`trials_from_recording` live in
:mod:`him.recognition.trials` and are re-exported here, where the pipeline's users have found them.

:class:`TrialFeatures` is the first step of the recogniser's scikit-learn pipeline. It maps a sequence
of trials to a feature matrix:

* ``semg``: the time-domain features of Table 2 over the whole trial, feature-major
  (:func:`him.emg.features.segment_features`), C · F columns.
* ``kinect``: the distance + curvature vector of Eq. 25 of every frame of the trial, **averaged** over
  the trial's valid frames (the paper keeps two frames per trial; averaging gives a vector of fixed
  length whatever the number of frames, where concatenation would not), followed by one column
  ``kinect_valid_fraction``, the share of the trial's frames in which a hand was found. A trial without
  any valid frame gets zeros and a fraction of 0: a flag the classifier can learn from, never NaN.
* ``hybrid``: Eq. 26, the concatenation ``[semg, kinect]``.

**ZC and SSC thresholds** (``zc_eps_uV``, ``ssc_eps_uV``): µV, (C,) arrays, or ``"auto"``, relative
to the rest noise where the unit is unknown (:mod:`him.recognition.thresholds`).
:func:`emg_trial_features` and :func:`window_matrix` resolve ``"auto"`` trial by trial;
:class:`TrialFeatures` once, at ``fit``, from the training trials, and keeps those thresholds for every
trial it transforms.

The per-window features of teleoperation (:func:`window_matrix`) use the same Table 2 features over
sliding windows inside each trial. With Kinect (``kinect`` / ``hybrid``), a window's Kinect part is the
vector of Eq. 25 of *one* frame, the latest of its trial captured at or before the window's last sample
(:attr:`TrialData.frame_t`), or the trial's first frame while none was captured yet; then one column
``kinect_valid_fraction``, 1 if a hand was found in that frame, else 0 with zeros for the vector
(:func:`frame_kinect_vector`). An online recogniser uses the latest frame delivered with the stream,
through the same function. The Kinect columns are computed in :mod:`him.recognition.kinect_columns`.

``n_jobs`` of :func:`emg_trial_features`, :func:`kinect_trial_features` and :func:`window_matrix`:
threads over blocks of trials (:mod:`him.recognition.parallel`); 1 (the default) runs in the calling
thread, and the features are the same, bit for bit, whatever ``n_jobs``.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator, TransformerMixin

from him._validation import check_finite, format_choices
from him.depth.features import KinectFeatureParams
from him.depth.features import feature_names as kinect_feature_names
from him.emg.features import (
    DEFAULT_FEATURES,
    SSC_EPS_UV,
    ZC_EPS_UV,
    window_starts,
)
from him.errors import InvalidInputError, NotFittedYetError
from him.recognition import parallel
from him.recognition.checks import check_emg_range
from him.recognition.choices import MODALITIES
from him.recognition.emg_columns import (
    EmgFeatures,
    check_emg_features,
    emg_columns,
    emg_segment_vector,
    emg_window_matrix,
)
from him.recognition.kinect_columns import (
    KinectFrame,
    frame_kinect_vector,
    kinect_trial_features,
    kinect_window_columns,
)
from him.recognition.parallel import block_slices, thread_map
from him.recognition.thresholds import AUTO_EPS, Eps, check_eps, fit_eps, trial_eps
from him.recognition.trials import TRIAL_SOURCES, TrialData, TrialSet, check_trials, trials_from_recording

__all__ = [
    "AUTO_EPS",
    "MODALITIES",
    "TRIAL_SOURCES",
    "KinectFrame",
    "TrialData",
    "TrialFeatures",
    "TrialSet",
    "check_eps",
    "check_modality",
    "emg_trial_features",
    "frame_kinect_vector",
    "kinect_trial_features",
    "trial_eps",
    "trials_from_recording",
    "window_matrix",
]

logger = logging.getLogger(__name__)


def check_modality(modality: str) -> str:
    """Return ``modality`` if it is one of :data:`MODALITIES`, else raise listing them."""
    if modality not in MODALITIES:
        raise InvalidInputError(
            f"unknown modality {modality!r}; expected one of: {format_choices(MODALITIES)}"
        )
    return modality


def _trial_emg(t: TrialData, i: int) -> np.ndarray:
    x = np.asarray(t.emg_uV)
    if x.ndim != 2 or x.shape[1] == 0:
        raise InvalidInputError(f"trial {i}: emg_uV must be (n_samples, n_channels), got shape {x.shape}")
    try:
        check_finite(x, "emg_uV", columns=[f"ch{j}" for j in range(x.shape[1])])
        check_emg_range(x)
    except InvalidInputError as err:
        raise InvalidInputError(f"trial {i}: {err}") from None
    return x


def _emg_rows(
    trials: Sequence[TrialData], block: slice, names: EmgFeatures, zc: Eps, ssc: Eps
) -> list[np.ndarray]:
    """The sEMG feature vectors of ``trials[block]`` (trials named by their index in ``trials``)."""
    rows = []
    for i in range(block.start, block.stop):
        t = trials[i]
        eps = {"zc_eps_uV": trial_eps(zc, t, ZC_EPS_UV), "ssc_eps_uV": trial_eps(ssc, t, SSC_EPS_UV)}
        try:
            rows.append(emg_segment_vector(t.emg_uV, names, **eps))
        except InvalidInputError as err:
            _trial_emg(t, i)  # a bad sample: raise its message in the recogniser's terms
            raise InvalidInputError(f"trial {i}: {err}") from None
    return rows


def emg_trial_features(
    trials: Sequence[TrialData],
    names: EmgFeatures = DEFAULT_FEATURES,
    *,
    zc_eps_uV: Eps = AUTO_EPS,
    ssc_eps_uV: Eps = AUTO_EPS,
    n_jobs: int | None = 1,
) -> np.ndarray:
    """sEMG features of each whole trial: (n_trials, D) float64, feature-major.

    ``names``: Table 2 names, or a feature set (:mod:`him.recognition.emg_columns`).

    Each trial is read once as stored (float32 µV, or int16 counts), its samples checked on the way
    (finite, within ±10⁶ µV) by :func:`him.emg.features.segment_features`. ``zc_eps_uV`` /
    ``ssc_eps_uV``: µV, (C,) arrays, or ``"auto"`` resolved per trial (:func:`trial_eps`). ``n_jobs``:
    threads over blocks of trials (module docstring).

    Raises:
        InvalidInputError: a bad name, threshold or ``n_jobs``; a trial that is not (n, C) with n ≥ 2, or
            with a non-finite sample or one beyond ±10⁶ µV (the first in order: trial, sample and
            channel named).
    """
    names = check_emg_features(names)
    zc, ssc = check_eps(zc_eps_uV, "zc_eps_uV"), check_eps(ssc_eps_uV, "ssc_eps_uV")
    trials = list(trials)
    blocks = thread_map(lambda b: _emg_rows(trials, b, names, zc, ssc), block_slices(len(trials)), n_jobs)
    rows = [r for block in blocks for r in block]
    if not rows:
        return np.zeros((0, len(emg_columns(names, 1))))
    return np.vstack(rows)


def _window_rows(
    trials: Sequence[TrialData], block: slice, window_s: float, step_s: float, kw: dict
) -> list[tuple[np.ndarray, int]]:
    """``(features, trial index)`` of each trial of ``trials[block]`` for :func:`window_matrix`."""
    out = []
    for i in range(block.start, block.stop):
        t = trials[i]
        x = _trial_emg(t, i)
        size = int(window_s * t.fs + 0.5)
        if x.shape[0] < size:
            raise InvalidInputError(
                f"trial {i} has {x.shape[0]} samples, shorter than one window of {size} samples "
                f"({window_s} s at {t.fs:g} Hz)"
            )
        parts = []
        if kw["modality"] in ("semg", "hybrid"):
            eps = {
                "zc_eps_uV": trial_eps(kw["zc"], t, ZC_EPS_UV),
                "ssc_eps_uV": trial_eps(kw["ssc"], t, SSC_EPS_UV),
            }
            parts.append(emg_window_matrix(x, t.fs, window_s, step_s, kw["names"], **eps))
        if kw["modality"] in ("kinect", "hybrid"):
            ends = window_starts(x.shape[0], t.fs, window_s, step_s) + size
            parts.append(kinect_window_columns(t, i, ends, kw["kinect_params"], kw["use_rgb"]))
        out.append((np.hstack(parts), i))
    return out


def window_matrix(
    trials: Sequence[TrialData],
    window_s: float,
    step_s: float,
    names: EmgFeatures = DEFAULT_FEATURES,
    *,
    zc_eps_uV: Eps = AUTO_EPS,
    ssc_eps_uV: Eps = AUTO_EPS,
    modality: str = "semg",
    kinect_params: KinectFeatureParams | None = None,
    use_rgb: bool = True,
    n_jobs: int | None = 1,
    progress: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """Sliding-window features inside each trial (windows of :func:`him.emg.features.window_starts`).

    Args:
        trials: the trials.
        window_s, step_s: window length and hop, s.
        names, zc_eps_uV, ssc_eps_uV: the Table 2 features and their thresholds (``"auto"`` resolved
            per trial, :func:`trial_eps`).
        modality: ``"semg"`` (Table 2 of each sEMG window), ``"kinect"`` (the Kinect columns of the
            window's frame, see the module docstring) or ``"hybrid"`` (both, sEMG first, Eq. 26).
        kinect_params: Kinect feature parameters (None: the defaults).
        use_rgb: use the colour crops in the hand segmentation.
        n_jobs: threads over blocks of trials (module docstring); 1 runs in this thread.
        progress: show a progress bar over the blocks of trials.

    Returns:
        ``(X, owner)``: (n_windows, D) features and (n_windows,) index of the trial of each row.

    Raises:
        InvalidInputError: an unknown modality or a bad ``n_jobs``; a trial shorter than one window
            (named, with its length and the window's); with Kinect, a trial with frames but without
            intrinsics or ``frame_t`` (the first such trial in order).
    """
    check_modality(modality)
    names = check_emg_features(names)
    zc, ssc = check_eps(zc_eps_uV, "zc_eps_uV"), check_eps(ssc_eps_uV, "ssc_eps_uV")
    trials = list(trials)
    kw = {"modality": modality, "names": names, "zc": zc, "ssc": ssc}
    kw.update(kinect_params=kinect_params, use_rgb=use_rgb)
    blocks = thread_map(
        lambda b: _window_rows(trials, b, window_s, step_s, kw),
        block_slices(len(trials)),
        n_jobs,
        progress=f"{modality} window features" if progress else None,
        unit=f"×{parallel.BLOCK_TRIALS} trials",
    )
    rows = [r for block in blocks for r in block]
    if not rows:
        return np.zeros((0, 0)), np.zeros(0, dtype=np.int64)
    X = np.vstack([f for f, _ in rows])
    return X, np.concatenate([np.full(f.shape[0], i, dtype=np.int64) for f, i in rows])


class TrialFeatures(TransformerMixin, BaseEstimator):
    """Pipeline step: a sequence of :class:`TrialData` → (n_trials, D) features (module docstring).

    Parameters: ``modality`` (one of :data:`MODALITIES`), ``emg_features`` (Table 2 names or a feature set,
    :mod:`him.recognition.emg_columns`),
    ``zc_eps_uV`` / ``ssc_eps_uV`` (µV, or ``"auto"``: see the module docstring), ``kinect_params``
    (:class:`KinectFeatureParams` or None).

    Attributes: ``n_channels_``, ``fs_`` (Hz) of the training trials; ``n_features_out_``;
    ``uses_rgb_``, whether the Kinect features were fitted on colour frames; ``zc_eps_``, ``ssc_eps_``,
    the thresholds in use (µV, or (C,) per channel where ``"auto"`` met trials of unknown unit).

    Colour: with colour, the hand is segmented by depth *and* the skin test of Eq. 16; without it, by
    depth alone, which gives other features. The Kinect and hybrid modalities therefore use colour iff
    every training trial with depth frames had colour crops (``uses_rgb_``), and hold the trials they
    transform to the same: a trial with depth frames but no colour is refused by a model fitted on
    colour (its features would not be those the classifier learnt), and the colour of a trial is left
    unused by a model fitted on depth alone. Training trials that mix both are refused.

    Raises (in ``fit`` / ``transform``): InvalidInputError for an unknown modality or feature name, a
    non-finite sample or one beyond ±10⁶ µV (trial, sample and channel named), trials whose channel
    count or sampling rate differs from the fitted ones, or colour as above. NotFittedYetError from
    ``transform`` before ``fit``.
    """

    def __init__(
        self,
        modality: str = "hybrid",
        emg_features: tuple[str, ...] = DEFAULT_FEATURES,
        zc_eps_uV: Eps = AUTO_EPS,
        ssc_eps_uV: Eps = AUTO_EPS,
        kinect_params: KinectFeatureParams | None = None,
    ) -> None:
        self.modality = modality
        self.emg_features = emg_features
        self.zc_eps_uV = zc_eps_uV
        self.ssc_eps_uV = ssc_eps_uV
        self.kinect_params = kinect_params

    def _kparams(self) -> KinectFeatureParams:
        return KinectFeatureParams() if self.kinect_params is None else self.kinect_params

    def fit(self, X: Sequence[TrialData], y: npt.ArrayLike | None = None) -> TrialFeatures:
        """Record the channel count and sampling rate of the trials ``X``; return ``self``."""
        check_modality(self.modality)
        check_emg_features(self.emg_features)  # raises on unknown names
        trials = check_trials(X)
        if not trials:
            raise InvalidInputError("X holds no trials; fitting needs at least one")
        x0 = _trial_emg(trials[0], 0)
        self.n_channels_ = int(x0.shape[1])
        self.fs_ = float(trials[0].fs)
        self.uses_rgb_ = self._fit_colour(trials)
        self._check_consistent(trials)
        self.zc_eps_ = fit_eps(self.zc_eps_uV, "zc_eps_uV", trials, self.n_channels_, ZC_EPS_UV)
        self.ssc_eps_ = fit_eps(self.ssc_eps_uV, "ssc_eps_uV", trials, self.n_channels_, SSC_EPS_UV)
        self.n_features_out_ = len(self.get_feature_names_out())
        return self

    def thresholds(self) -> dict[str, float | np.ndarray]:
        """``{"zc_eps_uV": …, "ssc_eps_uV": …}``, the thresholds of the fitted features."""
        return {
            "zc_eps_uV": getattr(self, "zc_eps_", self.zc_eps_uV),
            "ssc_eps_uV": getattr(self, "ssc_eps_", self.ssc_eps_uV),
        }

    def _fit_colour(self, trials: Sequence[TrialData]) -> bool:
        if self.modality == "semg":
            return False
        framed = [i for i, t in enumerate(trials) if t.n_frames]
        grey = [i for i in framed if trials[i].rgb is None]
        if grey and len(grey) < len(framed):
            raise InvalidInputError(
                f"{len(framed) - len(grey)} training trial(s) have colour crops and {len(grey)} "
                f"(trial {', '.join(map(str, grey[:5]))}{' …' if len(grey) > 5 else ''}) depth alone; "
                "the hand segmentation differs with and without colour (Eq. 16), so give colour to "
                "every trial or to none (t._replace(rgb=None))"
            )
        return bool(framed) and not grey

    def _check_colour(self, trials: Sequence[TrialData]) -> None:
        if self.modality == "semg" or not getattr(self, "uses_rgb_", False):
            return
        for i, t in enumerate(trials):
            if t.n_frames and t.rgb is None:
                raise InvalidInputError(
                    f"trial {i} has {t.n_frames} depth frame(s) but rgb=None, while this "
                    f"{self.modality} model was fitted on colour frames: its hand segmentation uses "
                    "the skin test of Eq. 16, so features from depth alone would not be those it "
                    "learnt; pass the colour crops, or fit a model on depth alone"
                )

    def _check_consistent(self, trials: Sequence[TrialData]) -> None:
        for i, t in enumerate(trials):
            c = np.shape(t.emg_uV)[1] if np.ndim(t.emg_uV) == 2 else None
            if c != self.n_channels_:
                raise InvalidInputError(
                    f"trial {i}: expected {self.n_channels_} channels, got {c} (shape {np.shape(t.emg_uV)})"
                )
            if float(t.fs) != self.fs_:
                raise InvalidInputError(f"trial {i}: fitted at {self.fs_:g} Hz, got {float(t.fs):g} Hz")

    def transform(self, X: Sequence[TrialData]) -> np.ndarray:
        """Features (n_trials, n_features_out_) float64 of the trials ``X``."""
        if not hasattr(self, "n_channels_"):
            raise NotFittedYetError("this TrialFeatures is not fitted yet; call fit(trials) first")
        trials = check_trials(X)
        self._check_consistent(trials)
        self._check_colour(trials)
        parts = []
        if self.modality in ("semg", "hybrid"):
            parts.append(emg_trial_features(trials, self.emg_features, **self.thresholds()))
        if self.modality in ("kinect", "hybrid"):
            use_rgb = getattr(self, "uses_rgb_", True)  # without the attribute: colour as given
            parts.append(kinect_trial_features(trials, self._kparams(), use_rgb=use_rgb))
        return np.hstack(parts) if len(trials) else np.zeros((0, self.n_features_out_))

    def get_feature_names_out(self, input_features: object = None) -> np.ndarray:
        """Names of the output columns, e.g. ``MAV_ch0`` …, ``dist_s00`` …, ``kinect_valid_fraction``."""
        names: list[str] = []
        if self.modality in ("semg", "hybrid"):
            names += emg_columns(self.emg_features, getattr(self, "n_channels_", 1))
        if self.modality in ("kinect", "hybrid"):
            names += [*kinect_feature_names(self._kparams()), "kinect_valid_fraction"]
        return np.asarray(names, dtype=object)
