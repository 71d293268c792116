"""ZC and SSC thresholds of the recogniser: numbers in µV, per-channel arrays, or ``"auto"``.

``"auto"`` (:data:`AUTO_EPS`) is relative to the rest noise where the unit of the sEMG is not known:
``ε = EPS_REST_FACTOR · σ_rest`` per channel (:func:`him.emg.features.eps_from_rest`), from the
``rest_rms_uV`` that :func:`him.recognition.trials.trials_from_recording` gives the trials of a
recording in counts; for sEMG in µV (no ``rest_rms_uV``) it is the fixed 2 µV of
:data:`him.emg.features.ZC_EPS_UV`, so that the features of µV data do not change.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np

from him.emg.features import eps_from_rest
from him.errors import InvalidInputError
from him.recognition.trials import TrialData

__all__ = ["AUTO_EPS", "Eps", "check_eps", "fit_eps", "trial_eps"]

logger = logging.getLogger(__name__)

AUTO_EPS = "auto"
"""ZC/SSC threshold relative to the rest noise where the unit is unknown, else the µV default."""

Eps = float | np.ndarray | str


def check_eps(value: object, name: str) -> Eps:
    """``value`` if it is a ZC/SSC threshold: ``"auto"``, a number ≥ 0 µV or a 1-D array of them."""
    if isinstance(value, str):
        if value != AUTO_EPS:
            raise InvalidInputError(f"{name} must be a number >= 0, got {value!r} (or {AUTO_EPS!r})")
        return value
    if np.ndim(value) == 0:
        if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
            raise InvalidInputError(f"{name} must be a number >= 0, got {value!r} (or {AUTO_EPS!r})")
        if not (np.isfinite(value) and value >= 0):
            raise InvalidInputError(f"{name} must be finite and >= 0, got {value!r}")
        return float(value)
    a = np.asarray(value)
    if a.ndim != 1 or a.dtype.kind not in "iuf" or not np.isfinite(a).all() or (a < 0).any():
        raise InvalidInputError(f"{name} must be a number >= 0, {AUTO_EPS!r} or (C,) finite values >= 0")
    return a.astype(np.float64)


def trial_eps(value: Eps, trial: TrialData, default: float) -> float | np.ndarray:
    """The threshold for one trial: ``"auto"`` becomes :func:`~him.emg.features.eps_from_rest` of its
    ``rest_rms_uV`` when it has one, else ``default`` (µV); numbers and arrays stay as they are."""
    if isinstance(value, str):
        return default if trial.rest_rms_uV is None else eps_from_rest(trial.rest_rms_uV)
    return value


def fit_eps(
    value: object, name: str, trials: Sequence[TrialData], n_channels: int, default: float
) -> float | np.ndarray:
    """A model's threshold: ``value`` as given, or for ``"auto"`` relative to the median rest RMS per
    channel of the training ``trials`` that have one (``default`` µV when none has).

    Raises:
        InvalidInputError: a bad ``value``, or a trial's ``rest_rms_uV`` not (n_channels,).
    """
    eps = check_eps(value, name)
    if not isinstance(eps, str):
        return eps
    rms = [np.asarray(t.rest_rms_uV, dtype=np.float64) for t in trials if t.rest_rms_uV is not None]
    if not rms:
        return default
    bad = [r.shape for r in rms if r.shape != (n_channels,)]
    if bad:
        raise InvalidInputError(
            f"{len(bad)} training trial(s) have a rest_rms_uV of shape {bad[0]}; expected ({n_channels},), "
            "one RMS per channel"
        )
    if len(rms) < len(trials):
        logger.info("%s='auto': %d of %d trials have a rest RMS", name, len(rms), len(trials))
    return eps_from_rest(np.median(np.stack(rms), axis=0))
