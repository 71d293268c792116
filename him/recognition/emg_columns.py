"""Which sEMG features a recogniser computes: the paper's Table 2 names, or a named feature set.

``emg_features`` of :class:`~him.recognition.recognizer.Recognizer`, of
:class:`~him.recognition.features.TrialFeatures` and of the experiment is one of:

* a sequence of Table 2 names (``("MAV", "RMS")``; default the paper's six,
  :data:`him.emg.features.DEFAULT_FEATURES`), computed by :func:`him.emg.features.segment_features`
  and :func:`~him.emg.features.window_features`;
* a feature-set string of :mod:`him.emg.feature_sets`: one of :data:`~him.emg.feature_sets.FEATURE_SETS`
  (``"paper"``, ``"hudgins"``, ``"logvar"``, ``"hjorth"``, ``"tdpsd"``, ``"ar4"``) or several joined by
  ``+`` (``"tdpsd+logvar"``). ``"paper"`` gives the same columns as the default sequence.

The ZC/SSC thresholds (µV, or (C,) per channel) apply wherever a set has ZC and SSC columns.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from him.emg.feature_sets import feature_set_names, parse_feature_set, segment_feature_set, window_feature_set
from him.emg.features import FEATURES, segment_features, window_features
from him.emg.features import feature_names as table2_names
from him.errors import InvalidInputError
from him.recognition.checks import EMG_LIMIT_UV

__all__ = ["EmgFeatures", "check_emg_features", "emg_columns", "emg_segment_vector", "emg_window_matrix"]

EmgFeatures = str | Sequence[str]
"""Table 2 names (a sequence) or a feature-set string (module docstring)."""


def check_emg_features(features: object) -> str | tuple[str, ...]:
    """``features`` as a validated feature-set string or tuple of Table 2 names.

    Raises:
        InvalidInputError: an unknown set or name (the message lists the valid ones), a set named twice,
            an empty sequence, or a value that is neither a string nor a sequence of strings.
    """
    if isinstance(features, str):
        if features in FEATURES:
            raise InvalidInputError(
                f"emg_features must be a feature-set name or a sequence of Table 2 names; {features!r} is a "
                f"Table 2 name: pass ({features!r},) for it alone, or a set such as 'paper'"
            )
        parse_feature_set(features)
        return features
    if not isinstance(features, Sequence | np.ndarray) or not all(isinstance(n, str) for n in features):
        raise InvalidInputError(
            "emg_features must be a feature-set name such as 'paper' or 'tdpsd+logvar', or a sequence of "
            f"Table 2 names such as ('MAV', 'RMS'); got {features!r}"
        )
    names = tuple(features)
    table2_names(names, 1)  # raises on unknown names
    return names


def emg_columns(features: EmgFeatures, n_channels: int) -> list[str]:
    """Column names of the sEMG features on ``n_channels`` channels, in column order."""
    f = check_emg_features(features)
    return feature_set_names(f, n_channels) if isinstance(f, str) else table2_names(f, n_channels)


def emg_segment_vector(
    emg_uV: np.ndarray, features: EmgFeatures, *, zc_eps_uV: object, ssc_eps_uV: object
) -> np.ndarray:
    """Features of one segment or window (n, C) µV → (D,), as :func:`emg_columns` names them."""
    f = check_emg_features(features)
    eps = {"zc_eps_uV": zc_eps_uV, "ssc_eps_uV": ssc_eps_uV}
    if isinstance(f, str):
        return segment_feature_set(emg_uV, f, **eps)
    return segment_features(emg_uV, f, max_abs=EMG_LIMIT_UV, **eps)


def emg_window_matrix(
    emg_uV: np.ndarray,
    fs: float,
    window_s: float,
    step_s: float,
    features: EmgFeatures,
    *,
    zc_eps_uV: object,
    ssc_eps_uV: object,
) -> np.ndarray:
    """Features of every sliding window of ``emg_uV`` (n, C) µV → (n_windows, D)."""
    f = check_emg_features(features)
    eps = {"zc_eps_uV": zc_eps_uV, "ssc_eps_uV": ssc_eps_uV}
    if isinstance(f, str):
        return window_feature_set(emg_uV, fs, window_s, step_s, f, **eps)
    return window_features(emg_uV, fs, window_s, step_s, f, **eps)
