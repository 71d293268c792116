"""The data of an experiment run (:mod:`him.evaluation.experiment`) and everything derived from it; its
configuration is :class:`~him.evaluation.experiment_config.ExperimentConfig` (re-exported here, with the
protocol names).

:class:`ExperimentResult` keeps the configuration, the table of trials (subject, motion, repetition,
session, and the class names the motion ids index) and, for every protocol × modality × classifier ×
fold, its *decisions* (:class:`FoldRecord`): the trial each decision is about and the predicted label.
In trial mode a decision is a trial; in window mode a window of a trial (after the vote), so a trial
has many. ``within`` and ``loso`` decide every trial once (per window in window mode);
``cross-session`` decides the trials of the test sessions only, once per model that tests them (with
``session_pairs="all"`` a session is tested by a model of each other session).

Rates, over the decisions: ``accuracy`` is the fraction recognised (in trial mode with equal trials
per motion, the mean of the per-motion rates, the paper's "average recognition rate"); ``per_motion``
the recall of each motion (the diagonal of the row-normalised confusion matrix); ``per_subject`` each
subject's accuracy (NaN for a subject not tested); ``per_subject_motion`` the (subject × motion) rates
whose spread over subjects gives the error bars of Figures 9, 11 and 12; ``interval`` the 95 %
confidence interval (:mod:`him.evaluation.intervals`): Wilson's over the decisions, and a bootstrap
over trials (clusters), the one to read when a trial has several decisions (windows, or tests by
several models), whose correlation Wilson's ignores.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from him._validation import format_choices
from him.classify.order import OrderSummary
from him.errors import InvalidInputError
from him.evaluation.experiment_config import (
    DEFAULT_PROTOCOLS,
    PAPER_SPLITS,
    PROTOCOLS,
    SESSION_PAIRS,
    ExperimentConfig,
)
from him.evaluation.intervals import cluster_bootstrap_interval, wilson_interval
from him.evaluation.records import (
    AccuracyInterval,
    Decisions,
    FoldRecord,
    OrderResult,
    Timing,
    TrialTable,
)
from him.recognition.recognizer import MODES

__all__ = [
    "DEFAULT_PROTOCOLS",
    "MODES",
    "PAPER_SPLITS",
    "PROTOCOLS",
    "SESSION_PAIRS",
    "AccuracyInterval",
    "Decisions",
    "ExperimentConfig",
    "ExperimentResult",
    "FoldRecord",
    "OrderResult",
    "Timing",
    "TrialTable",
]

_Key = tuple[str, str, str]


@dataclass(frozen=True, eq=False)
class ExperimentResult:
    """Outcome of :func:`him.evaluation.experiment.run_experiment` (see the module docstring).

    Attributes:
        config: what was run. trials: every trial. records: one per protocol × modality × classifier
        × fold. timing: segmentation and feature times. order: per protocol, the pooled node-order
        sensitivity (absent when not measured).
    """

    config: ExperimentConfig
    trials: TrialTable
    records: tuple[FoldRecord, ...]
    timing: Timing
    order: dict[str, OrderResult] = field(default_factory=dict)
    _intervals: dict[_Key, AccuracyInterval] = field(default_factory=dict, init=False, repr=False)

    @classmethod
    def build(
        cls,
        config: ExperimentConfig,
        trials: TrialTable,
        records: Iterable[FoldRecord],
        timing: Timing,
        orders: dict[str, list[tuple[np.ndarray, np.ndarray, int]]],
    ) -> ExperimentResult:
        """Assemble a result; ``orders[protocol]`` lists (dag accuracies, adag accuracies, n_test) of
        each fold."""
        pooled = {}
        for p, folds in orders.items():
            if folds:
                n = float(sum(f[2] for f in folds))
                dag = np.sum([f[0] * f[2] for f in folds], axis=0) / n
                adag = np.sum([f[1] * f[2] for f in folds], axis=0) / n
                pooled[p] = OrderResult(OrderSummary.of(dag), OrderSummary.of(adag))
        return cls(config, trials, tuple(records), timing, pooled)

    # -- selection -------------------------------------------------------------------------------
    @property
    def labels(self) -> np.ndarray:
        """(k,) sorted motion ids present."""
        return np.unique(self.trials.motion)

    @property
    def label_names(self) -> list[str]:
        """(k,) the class name of each of :attr:`labels` (:meth:`TrialTable.names`)."""
        return self.trials.names(self.labels)

    @property
    def subjects(self) -> np.ndarray:
        """(S,) sorted subject ids."""
        return np.unique(self.trials.subject)

    def _select(self, protocol: str, modality: str, classifier: str) -> list[FoldRecord]:
        for value, valid, what in (
            (protocol, self.config.protocols, "protocol"),
            (modality, self.config.modalities, "modality"),
            (classifier, self.config.classifiers, "classifier"),
        ):
            if value not in valid:
                raise InvalidInputError(
                    f"{what} {value!r} was not run; this result has: {format_choices(valid)}"
                )
        key = (protocol, modality, classifier)
        return [r for r in self.records if (r.protocol, r.modality, r.classifier) == key]

    def decisions(self, protocol: str, modality: str, classifier: str) -> Decisions:
        """Every decision of a method, over all its folds (see the module docstring)."""
        recs = self._select(protocol, modality, classifier)
        trial = np.concatenate([r.test_index for r in recs]).astype(np.int64) if recs else np.zeros(0, int)
        pred = np.concatenate([r.y_pred for r in recs]) if recs else np.zeros(0, np.int64)
        return Decisions(trial, self.trials.motion[trial], pred)

    def predictions(self, protocol: str, modality: str, classifier: str) -> np.ndarray:
        """(n_trials,) the prediction of every trial, -1 for a trial not tested (cross-session: the
        training sessions).

        Raises:
            InvalidInputError: some trial has several decisions (window mode, or cross-session with
                ``session_pairs="all"``); use :meth:`decisions`.
        """
        d = self.decisions(protocol, modality, classifier)
        if np.unique(d.trial).size != d.trial.size:
            raise InvalidInputError(
                f"{protocol}/{modality}/{classifier} has {d.trial.size} decisions about "
                f"{np.unique(d.trial).size} trials (mode {self.config.mode!r}); a trial has several, "
                "so there is no one prediction per trial: use decisions()"
            )
        out = np.full(self.trials.motion.size, -1, dtype=np.int64)
        out[d.trial] = d.y_pred
        return out

    # -- derived rates ---------------------------------------------------------------------------
    def accuracy(self, protocol: str, modality: str, classifier: str) -> float:
        """Fraction of the decisions that are right (NaN without any)."""
        d = self.decisions(protocol, modality, classifier)
        return float(np.mean(d.y_pred == d.y_true)) if d.trial.size else float("nan")

    def interval(self, protocol: str, modality: str, classifier: str) -> AccuracyInterval:
        """The accuracy, its decision and trial counts and 95 % intervals (module docstring).

        Raises:
            InvalidInputError: the method has no decisions.
        """
        key = (protocol, modality, classifier)
        if key not in self._intervals:
            d = self.decisions(*key)
            ok = d.y_pred == d.y_true
            if not ok.size:
                raise InvalidInputError(f"{'/'.join(key)} has no decisions to put an interval on")
            seed = 0 if self.config.random_state is None else self.config.random_state
            self._intervals[key] = AccuracyInterval(
                float(ok.mean()),
                int(ok.size),
                int(np.unique(d.trial).size),
                wilson_interval(int(ok.sum()), int(ok.size)),
                cluster_bootstrap_interval(ok, d.trial, random_state=seed),
            )
        return self._intervals[key]

    def confusion(self, protocol: str, modality: str, classifier: str) -> np.ndarray:
        """(k, k) decision counts; row = true motion, column = predicted, in the order of :attr:`labels`."""
        labels = self.labels
        d = self.decisions(protocol, modality, classifier)
        pred = np.clip(np.searchsorted(labels, d.y_pred), 0, labels.size - 1)
        cm = np.zeros((labels.size, labels.size), dtype=np.int64)
        np.add.at(cm, (np.searchsorted(labels, d.y_true), pred), 1)
        return cm

    def per_motion(self, protocol: str, modality: str, classifier: str) -> np.ndarray:
        """(k,) recognition rate of each motion (0 for a motion never tested)."""
        cm = self.confusion(protocol, modality, classifier)
        return np.diag(cm) / np.maximum(cm.sum(axis=1), 1)

    def _rates(self, protocol: str, modality: str, classifier: str, *by: np.ndarray) -> np.ndarray:
        """Accuracy of the decisions in each cell of the per-trial codes ``by`` (NaN for empty cells)."""
        d = self.decisions(protocol, modality, classifier)
        shape = tuple(int(b.max()) + 1 for b in by)
        cell = np.ravel_multi_index(tuple(b[d.trial] for b in by), shape)
        size = int(np.prod(shape))
        n = np.bincount(cell, minlength=size)
        hit = np.bincount(cell, weights=(d.y_pred == d.y_true).astype(float), minlength=size)
        with np.errstate(invalid="ignore", divide="ignore"):
            return (hit / np.where(n > 0, n, np.nan)).reshape(shape)

    def per_subject(self, protocol: str, modality: str, classifier: str) -> np.ndarray:
        """(S,) accuracy of each subject (order of :attr:`subjects`; NaN for a subject not tested)."""
        subj = np.searchsorted(self.subjects, self.trials.subject)
        return self._rates(protocol, modality, classifier, subj)

    def per_subject_motion(self, protocol: str, modality: str, classifier: str) -> np.ndarray:
        """(S, k) rate of each motion for each subject (NaN where a subject lacks a motion)."""
        subj = np.searchsorted(self.subjects, self.trials.subject)
        motion = np.searchsorted(self.labels, self.trials.motion)
        out = np.full((self.subjects.size, self.labels.size), np.nan)
        rates = self._rates(protocol, modality, classifier, subj, motion)
        out[: rates.shape[0], : rates.shape[1]] = rates
        return out

    def by_session_pair(
        self, protocol: str, modality: str, classifier: str
    ) -> list[tuple[int, int, float, int]]:
        """(train session, test session, accuracy, decisions) pooled over subjects, sorted; the sessions
        are -1 ("several") outside the cross-session protocol."""
        pairs: dict[tuple[int, int], list[int]] = {}
        for r in self._select(protocol, modality, classifier):
            ok = r.y_pred == self.trials.motion[r.test_index]
            acc = pairs.setdefault((r.train_session, r.test_session), [0, 0])
            acc[0] += int(ok.sum())
            acc[1] += int(ok.size)
        return [(a, b, hit / n if n else float("nan"), n) for (a, b), (hit, n) in sorted(pairs.items())]

    def train_s(self, protocol: str, modality: str, classifier: str) -> float:
        """Training time summed over the folds, s (OvO/DAG/ADAG: the shared SVC's)."""
        return float(sum(r.train_s for r in self._select(protocol, modality, classifier)))

    def predict_s(self, protocol: str, modality: str, classifier: str) -> float:
        """Prediction time of all test decisions summed over the folds, s."""
        return float(sum(r.predict_s for r in self._select(protocol, modality, classifier)))

    def processing_s(self, protocol: str, modality: str, classifier: str) -> float:
        """The paper's processing time: segmentation + features of the modality + prediction of every
        decision once trained, s."""
        t = self.timing
        feat = {"semg": t.emg_features_s, "kinect": t.kinect_features_s}.get(
            modality, t.emg_features_s + t.kinect_features_s
        )
        return t.segmentation_s + feat + self.predict_s(protocol, modality, classifier)

    def keys(self) -> list[_Key]:
        """Every (protocol, modality, classifier) that was run."""
        c = self.config
        return [(p, m, k) for p in c.protocols for m in c.modalities for k in c.classifiers]
