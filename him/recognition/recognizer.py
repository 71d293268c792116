"""The motion recogniser: per-trial (or per-window) features → standard scaling → classifier.

:class:`Recognizer` is a scikit-learn classifier whose ``X`` is a sequence of
:class:`~him.recognition.features.TrialData` and whose ``y`` holds motion ids. Inside is the
:class:`~sklearn.pipeline.Pipeline` ``pipeline_`` = ``[("features", TrialFeatures), ("scale",
StandardScaler), ("classifier", …)]``, the classifier by name from :mod:`him.recognition.classifiers`.

Two modes:

* ``mode="trial"`` (the paper): one feature vector per trial, one prediction per trial.
* ``mode="window"`` (teleoperation): the classifier is trained on sliding windows (``window_s`` =
  0.2 s, ``step_s`` = 0.05 s) inside each trial, every window labelled with its trial's motion. A
  window's features are the Table 2 features of its sEMG and, for ``kinect`` and ``hybrid``, the Kinect
  features of the latest frame of its trial at or before the window's end (the trial's first frame
  while none was yet; :func:`~him.recognition.features.window_matrix`).
  :meth:`Recognizer.predict_window` classifies one (n, C) window (with its latest frame; the online
  fast path), :meth:`Recognizer.predict_windows` every window of an sEMG signal (sEMG models);
  :meth:`Recognizer.predict` still returns one label per trial, the majority of its windows (ties go
  to the lowest label), so ``score`` and cross-validation work in both modes.

Any channel count and sampling rate work; they are fixed by ``fit`` and checked afterwards. Labels are
integer motion ids or class-name strings (:func:`him.recognition.checks.check_labels`); sEMG beyond
±10⁶ µV is refused as a unit error (:data:`~him.recognition.checks.EMG_LIMIT_UV`).

:meth:`Recognizer.save` / :meth:`Recognizer.load` use the skops file format of
:mod:`him.recognition.model_file`, which accepts only the types a Recognizer is made of. So that every
model can be stored that way, ``knn`` searches its neighbours by brute force (exact, like the k-d tree
scikit-learn would otherwise pick for few features, whose arrays a crafted file could make it read out
of bounds), and per-pair parameters (``classifier_params={"pair_params": {(a, b): (C, γ), …}}``, whose
tuple keys skops cannot store) are written as a tuple of ``((a, b), (C, γ))`` items and read back as the
dict. A loaded model is checked to be a fitted Recognizer of the expected structure with valid
parameters.
"""

from __future__ import annotations

import copy
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler

from him._validation import check_finite
from him.classify.pairwise import ADAGClassifier, DAGClassifier
from him.depth.features import KinectFeatureParams
from him.emg.features import DEFAULT_FEATURES
from him.errors import InvalidInputError, NotFittedYetError
from him.motions import MOTION_NAMES
from him.recognition.checks import check_emg_range, check_labels
from him.recognition.choices import MODES
from him.recognition.classifiers import SVM_CLASSIFIERS, classifier_for
from him.recognition.emg_columns import check_emg_features, emg_segment_vector, emg_window_matrix
from him.recognition.features import (
    KinectFrame,
    TrialData,
    TrialFeatures,
    frame_kinect_vector,
    window_matrix,
)
from him.recognition.model_file import load_model, save_model
from him.recognition.params import check_params
from him.recognition.stored import encode_pair_params, restore_loaded
from him.recognition.thresholds import AUTO_EPS
from him.recognition.trials import check_trials
from him.recognition.window_stride import every_kth_window

__all__ = ["MODES", "SVM_CLASSIFIERS", "Recognizer", "classifier_for"]


class Recognizer(ClassifierMixin, BaseEstimator):
    """sEMG / Kinect / hybrid in-hand motion recogniser (see the module docstring).

    Parameters:
        modality: ``"hybrid"`` (Eq. 26), ``"semg"`` or ``"kinect"``.
        classifier: ``"adag"``, ``"dag"``, ``"ovo"``, ``"ovr"``, ``"knn"`` or ``"fcm"``.
        mode: ``"trial"`` or ``"window"``.
        C, gamma: RBF SVM parameters of the SVM methods (Eq. 10–11), C > 0, gamma > 0 or ``"scale"`` /
            ``"auto"``; ignored by knn and fcm.
        order: node order of ADAG / DAG (a permutation of the labels), None for sorted.
        classifier_params: further keywords of the classifier's factory, or None.
        emg_features: Table 2 feature names, in column order, or a feature-set string such as
            ``"tdpsd+logvar"`` (:mod:`him.recognition.emg_columns`, :mod:`him.emg.feature_sets`).
        zc_eps_uV, ssc_eps_uV: ZC and SSC thresholds ε, µV, >= 0, or ``"auto"`` (the default): relative
            to the rest noise of training trials of unknown unit (their ``rest_rms_uV``), else 2 µV, so
            that models of sEMG in µV are those of ε = 2 µV exactly; resolved at ``fit``
            (:mod:`him.recognition.thresholds`) and kept for every later window and trial.
        window_s, step_s: window length and hop of the window mode, s, > 0.
        train_stride: the window mode fits on every k-th window of each trial, from its first (an
            integer >= 1; 1, the default: every window); prediction always slides every ``step_s``.
            Neighbouring windows overlap (0.2 s every 0.05 s: by three quarters), so a stride of
            ``window_s / step_s`` keeps the trials' signal while an SVM fits many times faster (its
            cost grows with about the square of the windows); must be 1 in trial mode.
        kinect_params: Kinect feature parameters (None: the defaults).
        class_names: names indexed by label (None: :data:`him.motions.MOTION_NAMES`); integer labels
            outside it are named by their number, string labels name themselves.

    Attributes:
        pipeline_: the fitted Pipeline. classes_: (k,) labels (int64, or str for string labels).
        class_names_: their names. n_channels_, fs_: channel count and sampling rate (Hz) the model was
        fitted on. window_samples_: window length in samples (window mode).

    Raises (``fit`` / ``predict``): InvalidInputError for unknown modality, classifier, mode or feature
    names (listing the valid ones), out-of-range numeric parameters, labels that are neither integers
    nor strings, non-finite EMG or EMG beyond ±10⁶ µV (trial, sample and channel named), a channel count
    or sampling rate other than the fitted ones, a Kinect or hybrid model fitted on colour given trials
    without colour, in window mode with Kinect a trial with frames but no ``frame_t``, a trial shorter
    than one window, or no trials.
    NotFittedYetError (also scikit-learn's ``NotFittedError``) from ``predict``, ``predict_window``,
    ``predict_windows``, ``score`` and ``save`` before ``fit``.
    """

    def __init__(
        self,
        modality: str = "hybrid",
        classifier: str = "adag",
        mode: str = "trial",
        C: float = 1.0,
        gamma: float | str = "scale",
        order: npt.ArrayLike | None = None,
        classifier_params: dict[str, Any] | None = None,
        emg_features: tuple[str, ...] = DEFAULT_FEATURES,
        zc_eps_uV: float | str = AUTO_EPS,
        ssc_eps_uV: float | str = AUTO_EPS,
        window_s: float = 0.2,
        step_s: float = 0.05,
        train_stride: int = 1,
        kinect_params: KinectFeatureParams | None = None,
        class_names: Sequence[str] | None = None,
    ) -> None:
        self.modality = modality
        self.classifier = classifier
        self.mode = mode
        self.C = C
        self.gamma = gamma
        self.order = order
        self.classifier_params = classifier_params
        self.emg_features = emg_features
        self.zc_eps_uV = zc_eps_uV
        self.ssc_eps_uV = ssc_eps_uV
        self.window_s = window_s
        self.step_s = step_s
        self.train_stride = train_stride
        self.kinect_params = kinect_params
        self.class_names = class_names

    # -- fitting ---------------------------------------------------------------------------------
    def validate_params(self) -> None:
        """Check every parameter without fitting (``fit`` does it first); raise InvalidInputError naming
        the first bad one and what is allowed."""
        check_params(self)

    def _build(self) -> Pipeline:
        self.validate_params()
        params = dict(self.classifier_params or {})
        if self.classifier == "knn":
            params.setdefault("algorithm", "brute")  # see the module docstring
        clf = classifier_for(self.classifier, self.C, self.gamma, self.order, **params)
        features = TrialFeatures(
            self.modality,
            check_emg_features(self.emg_features),
            self.zc_eps_uV,
            self.ssc_eps_uV,
            self.kinect_params,
        )
        return Pipeline([("features", features), ("scale", StandardScaler()), ("classifier", clf)])

    def fit(self, X: Sequence[TrialData], y: npt.ArrayLike) -> Recognizer:
        """Fit on trials ``X`` (n_trials TrialData) with labels ``y`` (n_trials,); return ``self``."""
        pipe = self._build()
        trials = check_trials(X)
        y = check_labels(y, len(trials))
        if not trials:
            raise InvalidInputError("X holds no trials; fitting needs at least one trial per class")
        if self.mode == "trial":
            pipe.fit(trials, y)
        else:
            pipe.named_steps["features"].fit(trials)
            W, owner = window_matrix(trials, self.window_s, self.step_s, **self._window_kw(pipe))
            if self.train_stride > 1:
                keep = every_kth_window(owner, self.train_stride)
                W, owner = W[keep], owner[keep]
            pipe[1:].fit(W, y[owner])
            self.window_samples_ = int(self.window_s * trials[0].fs + 0.5)
        self.pipeline_ = pipe
        feats = pipe.named_steps["features"]
        self.n_channels_, self.fs_ = feats.n_channels_, feats.fs_
        self.classes_ = pipe.named_steps["classifier"].classes_
        self.class_names_ = self._names_of(self.classes_)
        return self

    def _names_of(self, classes: np.ndarray) -> list[str]:
        if classes.dtype.kind in "US":
            return [str(c) for c in classes]
        names = MOTION_NAMES if self.class_names is None else tuple(self.class_names)
        return [names[c] if 0 <= int(c) < len(names) else str(c) for c in classes]

    def _emg_kw(self, pipe: Pipeline | None = None) -> dict[str, Any]:
        """Feature names and the fitted ZC/SSC thresholds (``"auto"`` resolved at ``fit``)."""
        feats = (self.pipeline_ if pipe is None else pipe).named_steps["features"]
        return {"features": check_emg_features(self.emg_features), **feats.thresholds()}

    def _window_kw(self, pipe: Pipeline) -> dict[str, Any]:
        feats = pipe.named_steps["features"]
        kw = {"modality": self.modality, "kinect_params": self.kinect_params}
        emg = self._emg_kw(pipe)
        emg["names"] = emg.pop("features")
        return {**emg, **kw, "use_rgb": getattr(feats, "uses_rgb_", True)}

    def _check_fitted(self, what: str) -> None:
        if not hasattr(self, "pipeline_"):
            raise NotFittedYetError(
                f"this Recognizer is not fitted yet; call fit(trials, labels) or Recognizer.load(path) "
                f"before {what}"
            )

    # -- prediction ------------------------------------------------------------------------------
    def predict(self, X: Sequence[TrialData]) -> np.ndarray:
        """One label per trial, (n_trials,) (window mode: the majority of the trial's windows)."""
        self._check_fitted("predict")
        trials = check_trials(X)
        if self.mode == "trial":
            return self.pipeline_.predict(trials)
        feats = self.pipeline_.named_steps["features"]
        feats._check_consistent(trials)
        feats._check_colour(trials)
        W, owner = window_matrix(trials, self.window_s, self.step_s, **self._window_kw(self.pipeline_))
        idx = np.searchsorted(self.classes_, self.pipeline_[1:].predict(W))
        votes = np.zeros((len(trials), self.classes_.size), dtype=np.int64)
        np.add.at(votes, (owner, idx), 1)
        return self.classes_[np.argmax(votes, axis=1)]

    def _check_window_mode(self, what: str) -> None:
        self._check_fitted(what)
        if self.mode != "window":
            raise InvalidInputError(
                f"{what} needs a model fitted with mode='window'; this one has mode={self.mode!r}"
            )

    def _check_emg(self, emg_uV: npt.ArrayLike, fs: float | None) -> np.ndarray:
        x = np.asarray(emg_uV)
        if x.dtype.kind not in "fiu":
            raise InvalidInputError(f"emg_uV must be numeric, got dtype {x.dtype}")
        x = x.astype(np.float64, copy=False)
        if x.ndim != 2:
            raise InvalidInputError(f"emg_uV must be (n_samples, n_channels), got shape {x.shape}")
        if x.shape[1] != self.n_channels_:
            raise InvalidInputError(f"expected {self.n_channels_} channels, got {x.shape[1]}")
        if fs is not None and float(fs) != self.fs_:
            raise InvalidInputError(f"fitted at {self.fs_:g} Hz, got {float(fs):g} Hz")
        if not np.isfinite(x).all():
            check_finite(x, "emg_uV", columns=[f"ch{j}" for j in range(x.shape[1])])
        check_emg_range(x)
        return x

    def frame_vector(self, frame: KinectFrame | None) -> np.ndarray:
        """The Kinect columns of a window whose latest frame is ``frame``: (D_kinect + 1,) float64.

        Computed with this model's Kinect parameters and colour choice
        (:func:`~him.recognition.features.frame_kinect_vector`); None gives zeros and a flag of 0.
        """
        self._check_window_mode("frame_vector")
        use_rgb = getattr(self.pipeline_.named_steps["features"], "uses_rgb_", True)
        return frame_kinect_vector(frame, self.kinect_params, use_rgb=use_rgb)

    def window_vector(
        self,
        emg_window_uV: npt.ArrayLike,
        frame: KinectFrame | None = None,
        *,
        kinect_vector: np.ndarray | None = None,
    ) -> np.ndarray:
        """Unscaled features of one window, the columns the classifier was trained on: (D,) float64.

        Args:
            emg_window_uV: (window_samples_, n_channels_) sEMG of the window, µV, at the fitted rate.
            frame: for ``kinect`` and ``hybrid`` models, the latest Kinect frame at or before the
                window's end; None (no frame yet) gives the Kinect columns of a frame without a hand
                (zeros, flag 0). Ignored by ``semg`` models.
            kinect_vector: the Kinect columns already computed by :meth:`frame_vector` (a stream
                classifies many windows with the same frame); replaces ``frame``.

        Raises:
            InvalidInputError: not a window model, wrong channel count or window length, NaN/inf, a
                sample beyond ±10⁶ µV (:data:`~him.recognition.checks.EMG_LIMIT_UV`), a malformed frame.
            NotFittedYetError: before ``fit``.
        """
        self._check_window_mode("window_vector")
        x = self._check_emg(emg_window_uV, None)
        if x.shape[0] != self.window_samples_:
            raise InvalidInputError(
                f"expected a window of {self.window_samples_} samples ({self.window_s} s at "
                f"{self.fs_:g} Hz), got {x.shape[0]}"
            )
        parts = []
        if self.modality in ("semg", "hybrid"):
            parts.append(emg_segment_vector(x, **self._emg_kw()))
        if self.modality in ("kinect", "hybrid"):
            parts.append(self.frame_vector(frame) if kinect_vector is None else kinect_vector)
        return np.concatenate(parts)

    def predict_window(self, emg_window_uV: npt.ArrayLike, frame: KinectFrame | None = None) -> Any:
        """Label of one window: (window_samples_, n_channels_) µV at the fitted rate → one label.

        ``frame`` as in :meth:`window_vector` (Kinect and hybrid models). Raises as
        :meth:`window_vector`.
        """
        self._check_window_mode("predict_window")
        f = self.window_vector(emg_window_uV, frame)  # checks the window
        scaler = self.pipeline_.named_steps["scale"]
        z = ((f - scaler.mean_) / scaler.scale_)[None, :]  # (1, D) float64, C-contiguous
        clf = self.pipeline_.named_steps["classifier"]
        if isinstance(clf, ADAGClassifier | DAGClassifier):
            return clf.predict_validated(z)[0]
        return clf.predict(z)[0]

    def predict_windows(self, emg_uV: npt.ArrayLike, fs: float) -> np.ndarray:
        """Labels of every sliding window of a signal (n, C) µV at ``fs`` Hz: (n_windows,).

        Window ``k`` starts at sample ``k · round(step_s · fs)``
        (:func:`him.emg.features.window_starts`). Raises as :meth:`predict_window`, for a signal
        shorter than one window, and for a ``kinect`` or ``hybrid`` model (whose windows need frames:
        use :meth:`predict` on trials, or :meth:`predict_window` with each window's frame)."""
        self._check_window_mode("predict_windows")
        if self.modality != "semg":
            raise InvalidInputError(
                f"predict_windows classifies sEMG alone; this model has modality={self.modality!r}, whose "
                "windows need their Kinect frames: use predict(trials) or predict_window(window, frame)"
            )
        x = self._check_emg(emg_uV, fs)
        if x.shape[0] < self.window_samples_:
            raise InvalidInputError(
                f"signal has {x.shape[0]} samples, shorter than one window of {self.window_samples_} samples "
                f"({self.window_s} s at {self.fs_:g} Hz)"
            )
        W = emg_window_matrix(x, self.fs_, self.window_s, self.step_s, **self._emg_kw())
        return self.pipeline_[1:].predict(W)

    # -- persistence -----------------------------------------------------------------------------
    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the fitted model to ``path`` (skops format, atomically; an existing file is replaced).

        Raises:
            NotFittedYetError: before ``fit``.
            InvalidInputError: ``path`` cannot be written (a directory, under a file, in a missing or
                read-only directory; the message names ``path``), or the model holds objects a model
                file may not contain (see :mod:`him.recognition.model_file`).
        """
        self._check_fitted("save")
        model = self
        encoded = encode_pair_params(self.classifier_params)
        if encoded is not self.classifier_params:
            model = copy.copy(self)
            model.classifier_params = encoded
            clf = copy.copy(self.pipeline_.named_steps["classifier"])
            clf.pair_params = encoded["pair_params"]
            model.pipeline_ = Pipeline([*self.pipeline_.steps[:-1], ("classifier", clf)])
        settings = {k: v for k, v in model.get_params().items() if k not in ("kinect_params", "order")}
        settings["class_names"] = list(self.class_names_)
        settings["n_channels"], settings["fs_hz"] = self.n_channels_, self.fs_
        save_model(model, path, settings)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Recognizer:
        """Read a model written by :meth:`save`; raises ModelCompatibilityError for a foreign, damaged or
        incompatible file (see :mod:`him.recognition.model_file`), or one whose model is not a fitted
        Recognizer of the structure :meth:`fit` builds, with valid parameters."""
        model = load_model(path, cls)
        restore_loaded(model, Path(path))
        return model
