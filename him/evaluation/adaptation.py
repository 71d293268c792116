"""Session adaptation of the cross-session protocol: what a model of one session may learn of a new one.

A model trained on one session meets a shifted signal in the next (electrode placement, skin, fatigue):
its feature standardisation no longer centres the new session. ``adapt`` (:data:`ADAPT_MODES`) says what
of the test session is used, and the same adaptation is applied to every classifier of the run:

* ``none`` — the scaler and the model come from the training session alone.
* ``rescale`` — unsupervised: each session is standardised with its own mean and standard deviation
  (per feature column). The training session's windows (trials) with the training session's statistics,
  as without adaptation; the test session's with the statistics of its own unlabelled windows: all of
  them (``calibration_reps=0``, the default: an offline, transductive use of the whole session), or
  only those of its calibration trials (``calibration_reps=K >= 1``, see below). No label of the test
  session is used; the model is the one of the training session.
* ``recalibrate`` — supervised short recalibration: the calibration trials of the test session are
  labelled and added to the training trials (each window weighted as a training window); the scaler
  is re-fitted on the pooled windows and every classifier is fitted on them: one model per test
  session.
* ``rescale+recalibrate`` — both: the training session standardised with its own statistics, the test
  session (its calibration and test trials) with those of its calibration trials; the model fitted on
  the pooled standardised windows of the training and calibration trials.

Calibration trials. With ``calibration_reps = K >= 1`` the calibration trials of a test session are the
first K repetitions (lowest repetition numbers) of every motion in that session — a short clinical
recalibration, one performance of each gesture with K = 1. They are **left out of that session's
test**, whatever ``adapt`` is, so two runs with the same K score every method on the same test windows
(``adapt="none"`` with K = 1 is the baseline of ``recalibrate``). ``recalibrate`` needs K >= 1 (default
1); ``none`` and ``rescale`` default to K = 0 (every trial tested). A test session needs more than K
repetitions of each of its motions.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np
from sklearn.preprocessing import StandardScaler

from him._validation import format_choices
from him.errors import InvalidInputError
from him.evaluation.choices import ADAPT_MODES

if TYPE_CHECKING:
    from him.evaluation.protocols import Fold
    from him.evaluation.records import TrialTable

__all__ = [
    "ADAPT_MODES",
    "adapted_matrices",
    "calibration_folds",
    "calibration_reps",
    "check_adapt",
    "describe_adaptation",
    "split_calibration",
]


def _supervised(adapt: str) -> bool:
    return adapt in ("recalibrate", "rescale+recalibrate")


def calibration_reps(adapt: str, reps: int | None) -> int:
    """The calibration repetitions K in effect: ``reps``, or for None 1 with a recalibration, else 0."""
    if reps is None:
        return 1 if _supervised(adapt) else 0
    return int(reps)


def check_adapt(adapt: object, reps: object, protocols: Sequence[str]) -> None:
    """Check ``adapt`` and ``calibration_reps`` of an :class:`~him.evaluation.ExperimentConfig`.

    Args:
        adapt: one of :data:`ADAPT_MODES`.
        reps: calibration repetitions per motion, None or an integer >= 0.
        protocols: the protocols of the run.

    Raises:
        InvalidInputError: an unknown ``adapt``; ``reps`` not None or an integer >= 0; a recalibration
            with ``reps=0`` (nothing to recalibrate on); an adaptation or calibration trials with a
            protocol other than ``cross-session``.
    """
    if not isinstance(adapt, str) or adapt not in ADAPT_MODES:
        raise InvalidInputError(f"unknown adapt {adapt!r}; expected one of: {format_choices(ADAPT_MODES)}")
    if reps is not None and (not isinstance(reps, numbers.Integral) or isinstance(reps, bool) or reps < 0):
        raise InvalidInputError(
            f"calibration_reps must be None or an integer >= 0 (first repetitions of each motion per test "
            f"session), got {reps!r}"
        )
    if _supervised(adapt) and reps == 0:
        raise InvalidInputError(
            f"adapt={adapt!r} fits on the calibration trials of each test session; it needs "
            f"calibration_reps >= 1 (--calibration-reps), got 0"
        )
    k = calibration_reps(adapt, reps)  # type: ignore[arg-type]
    others = [p for p in protocols if p != "cross-session"]
    if (adapt != "none" or k) and others:
        what = f"adapt={adapt!r}" if adapt != "none" else f"calibration_reps={k}"
        raise InvalidInputError(
            f"{what} adapts to a new session of the cross-session protocol; run protocols=('cross-session',) "
            f"(--protocol cross-session) alone, got protocols {', '.join(protocols)}"
        )


def split_calibration(table: TrialTable, test: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The calibration trials among ``test`` (the first ``k`` repetitions of each motion) and the rest.

    Args:
        table: every trial.
        test: (n,) int trial indices of one test session.
        k: calibration repetitions per motion, >= 0.

    Returns:
        (calibration, remaining) sorted int trial indices.

    Raises:
        InvalidInputError: a motion with at most ``k`` trials in ``test`` (none would be left to test).
    """
    test = np.sort(np.asarray(test, dtype=np.int64))
    if k == 0:
        return test[:0], test
    motion, rep = table.motion[test], table.repetition[test]
    order = np.lexsort((test, rep, motion))  # by motion, then repetition
    m = motion[order]
    first = np.flatnonzero(np.r_[True, m[1:] != m[:-1]])
    rank = np.arange(m.size) - np.repeat(first, np.diff(np.r_[first, m.size]))
    counts = np.diff(np.r_[first, m.size])
    if counts.size and counts.min() <= k:
        i = int(np.argmin(counts))
        t = test[order[first[i]]]
        raise InvalidInputError(
            f"calibration_reps={k} sets aside the first {k} repetition(s) of each motion of a test session, "
            f"but subject {table.subject[t]}, session {table.sessions[t]} has {int(counts[i])} trial(s) of "
            f"motion {int(m[first[i]])}, leaving none to test; choose calibration_reps < {int(counts.min())}"
        )
    cal = np.sort(test[order[rank < k]])
    return cal, np.setdiff1d(test, cal)


def calibration_folds(folds: list[Fold], table: TrialTable, adapt: str, reps: int | None) -> list[Fold]:
    """The cross-session folds with their calibration trials (module docstring).

    Every fold's ``calibration`` is set: the first K repetitions of each motion of its test session
    (left out of ``test``), or for ``rescale`` with K = 0 its test trials themselves (unlabelled). A
    recalibration adds the calibration trials to ``train``.

    Raises:
        InvalidInputError: a test session with at most K trials of a motion (:func:`split_calibration`).
    """
    k = calibration_reps(adapt, reps)
    out = []
    for f in folds:
        cal, test = split_calibration(table, f.test, k)
        if adapt == "rescale" and k == 0:
            cal = test
        train = np.union1d(f.train, cal) if _supervised(adapt) else f.train
        out.append(f._replace(train=train, test=test, calibration=cal))
    return out


def _standardise(X: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """``X`` in z-scores of the rows ``ref`` (:class:`~sklearn.preprocessing.StandardScaler`: a constant
    column is centred only)."""
    return StandardScaler().fit(ref).transform(X)


def adapted_matrices(
    X: np.ndarray,
    rows: Callable[[np.ndarray], np.ndarray],
    folds: Sequence[Fold],
    adapt: str,
) -> tuple[np.ndarray, list[np.ndarray]]:
    """The standardised training matrix and each fold's standardised test matrix.

    Args:
        X: (n_rows, n_features) features of every trial (trial mode) or window (window mode).
        rows: the rows of ``X`` of an array of trial indices, in order.
        folds: folds sharing one training set (their ``train`` is equal); ``calibration`` set by
            :func:`calibration_folds` unless ``adapt == "none"``.
        adapt: one of :data:`ADAPT_MODES`.

    Returns:
        (n_train, n_features) training matrix, rows in the order of ``rows(folds[0].train)``, and per
        fold its (n_test, n_features) test matrix in the order of ``rows(fold.test)``.
    """
    train = rows(folds[0].train)
    if adapt in ("none", "recalibrate"):
        ref = X[train]
        return _standardise(ref, ref), [_standardise(X[rows(f.test)], ref) for f in folds]
    cal = folds[0].calibration
    if adapt == "rescale+recalibrate":
        own = np.isin(folds[0].train, cal)
        old = rows(folds[0].train[~own])
        ref = X[rows(cal)]
        Xtr = np.empty((train.size, X.shape[1]))
        mask = np.isin(train, old)
        Xtr[mask] = _standardise(X[train[mask]], X[old])
        Xtr[~mask] = _standardise(X[train[~mask]], ref)
        return Xtr, [_standardise(X[rows(f.test)], X[rows(f.calibration)]) for f in folds]
    ref = X[train]
    return _standardise(ref, ref), [_standardise(X[rows(f.test)], X[rows(f.calibration)]) for f in folds]


def describe_adaptation(adapt: str, reps: int | None) -> str:
    """The adaptation and its calibration trials in words, for a report's protocol title ('' for none)."""
    k = calibration_reps(adapt, reps)
    if adapt == "none" and not k:
        return ""
    how = {
        "none": "no adaptation",
        "rescale": "each test session standardised on its own unlabelled windows"
        + (" of its calibration trials" if k else ""),
        "recalibrate": "the calibration trials labelled and added to the training set",
        "rescale+recalibrate": "the calibration trials labelled and added to the training set, each session "
        "standardised on its own (calibration) windows",
    }[adapt]
    cal = f"; the first {k} repetition(s) of each motion of a test session are calibration trials, not tested"
    return f" (adaptation {adapt}: {how}{cal if k else ''})"
