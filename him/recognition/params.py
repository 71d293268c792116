"""The checks of a :class:`~him.recognition.recognizer.Recognizer`'s parameters, run by its
``validate_params`` (and so first thing in ``fit``, and on every loaded model file)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from him._validation import format_choices
from him.classify.choices import CLASSIFIER_NAMES
from him.depth.features import KinectFeatureParams
from him.errors import InvalidInputError
from him.recognition.checks import check_number
from him.recognition.choices import MODES
from him.recognition.emg_columns import check_emg_features
from him.recognition.features import check_modality
from him.recognition.thresholds import check_eps
from him.recognition.window_stride import check_train_stride

if TYPE_CHECKING:
    from him.recognition.recognizer import Recognizer

__all__ = ["check_params"]


def check_params(model: Recognizer) -> None:
    """Raise InvalidInputError naming the first bad parameter of ``model`` and what is allowed."""
    check_modality(model.modality)
    if model.mode not in MODES:
        raise InvalidInputError(f"unknown mode {model.mode!r}; expected one of: {format_choices(MODES)}")
    if model.classifier not in CLASSIFIER_NAMES:
        raise InvalidInputError(
            f"unknown classifier {model.classifier!r}; expected one of: {format_choices(CLASSIFIER_NAMES)}"
        )
    check_number(model.C, "C")
    if not (isinstance(model.gamma, str) and model.gamma in ("scale", "auto")):
        if isinstance(model.gamma, str):
            raise InvalidInputError(f"gamma must be a number > 0, 'scale' or 'auto', got {model.gamma!r}")
        check_number(model.gamma, "gamma")
    check_number(model.window_s, "window_s")
    check_number(model.step_s, "step_s")
    check_train_stride(model.train_stride, model.mode)
    check_eps(model.zc_eps_uV, "zc_eps_uV")
    check_eps(model.ssc_eps_uV, "ssc_eps_uV")
    check_emg_features(model.emg_features)  # raises on unknown names
    if model.kinect_params is not None and not isinstance(model.kinect_params, KinectFeatureParams):
        got = type(model.kinect_params).__name__
        raise InvalidInputError(f"kinect_params must be a KinectFeatureParams or None, got {got}")
    if model.classifier_params is not None and not isinstance(model.classifier_params, Mapping):
        raise InvalidInputError(
            f"classifier_params must be a dict or None, got {type(model.classifier_params).__name__}"
        )
    names = model.class_names
    if names is not None and (
        isinstance(names, str)
        or not isinstance(names, Sequence | np.ndarray)
        or not all(isinstance(n, str) for n in names)
    ):
        raise InvalidInputError(
            f"class_names must be a sequence of strings or None, got {model.class_names!r}"
        )
