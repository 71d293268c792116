"""The plain records of an experiment (:mod:`him.evaluation.results`): the table of trials, a fold's
decisions, timings, the pooled node-order sensitivity, and an accuracy with its intervals."""

from __future__ import annotations

from collections.abc import Iterable
from typing import NamedTuple

import numpy as np

from him.classify.order import OrderSummary
from him.evaluation.intervals import Interval
from him.motions import MOTION_NAMES

__all__ = ["AccuracyInterval", "Decisions", "FoldRecord", "OrderResult", "Timing", "TrialTable"]


class TrialTable(NamedTuple):
    """Every trial of the data set.

    Attributes:
        subject, motion, repetition: (n_trials,) int64 subject id, motion id, repetition.
        session: (n_trials,) int64 session of each trial's recording (``attrs["session"]``), or None
            for session 1 throughout.
        class_names: the names the motion ids index (a recording's ``attrs["class_names"]``), or None
            for the ten motions of :mod:`him.motions`.
    """

    subject: np.ndarray
    motion: np.ndarray
    repetition: np.ndarray
    session: np.ndarray | None = None
    class_names: tuple[str, ...] | None = None

    @property
    def sessions(self) -> np.ndarray:
        """(n_trials,) int64 session of each trial (1 where the table holds none)."""
        if self.session is None:
            return np.ones(self.motion.size, dtype=np.int64)
        return np.asarray(self.session, dtype=np.int64)

    def names(self, labels: Iterable[int]) -> list[str]:
        """The class name of each motion id of ``labels`` (its number where no name is known)."""
        names = MOTION_NAMES if self.class_names is None else tuple(self.class_names)
        return [names[int(i)] if 0 <= int(i) < len(names) else str(int(i)) for i in labels]


class FoldRecord(NamedTuple):
    """One classifier on one fold: ``test_index`` (n_decisions,) the trial (into the
    :class:`TrialTable`) of each decision — one per test trial in trial mode, one per window in window
    mode —, ``y_pred`` the decisions, the (C, γ) used (NaN for the methods without), the wall-clock
    training and prediction times in seconds, and the sessions trained and tested on (cross-session;
    -1 for "several")."""

    protocol: str
    modality: str
    classifier: str
    fold: int
    test_subject: int
    test_index: np.ndarray
    y_pred: np.ndarray
    C: float
    gamma: float
    train_s: float
    predict_s: float
    train_session: int = -1
    test_session: int = -1


class Decisions(NamedTuple):
    """The decisions behind a figure: (n,) trial of each, true label (its trial's motion), prediction."""

    trial: np.ndarray
    y_true: np.ndarray
    y_pred: np.ndarray


class AccuracyInterval(NamedTuple):
    """An accuracy, how many decisions (and distinct trials) it is over, and its 95 % intervals:
    Wilson's over the decisions as if independent, and the bootstrap over trials. ``shown`` is the one
    the report gives: Wilson's when each trial is one decision, else the bootstrap over trials."""

    accuracy: float
    n_decisions: int
    n_trials: int
    wilson: Interval
    cluster: Interval

    @property
    def shown(self) -> Interval:
        """The interval to report (see the class docstring)."""
        return self.wilson if self.n_decisions == self.n_trials else self.cluster


class Timing(NamedTuple):
    """Wall-clock seconds: segmentation of every recording, sEMG and Kinect features of every trial."""

    segmentation_s: float
    emg_features_s: float
    kinect_features_s: float


class OrderResult(NamedTuple):
    """Node-order sensitivity pooled over the folds of one protocol: accuracy of DAG and ADAG for each of
    the same random orders (the accuracy of an order is over all test trials of all folds)."""

    dag: OrderSummary
    adag: OrderSummary
