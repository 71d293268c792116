"""The folds of each protocol (:data:`~him.evaluation.experiment_config.PROTOCOLS`), over trials.

* ``within`` — the paper's: for each subject, stratified k-fold cross-validation over that subject's
  trials (all its sessions; shuffled with ``random_state``; k = ``n_splits``, the paper's 5). Each fold
  needs a trial of every motion, so k is at most the fewest trials any subject has of any motion
  (:func:`within_splits`).
* ``loso`` — leave one subject out: train on all other subjects, test on the held-out one.
* ``cross-session`` — per subject, train on one session and test on another of the same subject:
  ``session_pairs="first"`` trains on the subject's first (lowest-numbered) session and tests on each
  later one, one fold per later session (the usual design: a model calibrated once, used on later
  days); ``"all"`` takes every ordered pair (a, b), a ≠ b. Subjects with a single session take no part;
  a data set where no subject has two is refused, naming the sessions found per subject. With a
  session adaptation or calibration trials (``adapt``, ``calibration_reps``) each fold also holds its
  test session's calibration trials, left out of its test
  (:func:`~him.evaluation.adaptation.calibration_folds`).

A fold holds trial indices; in window mode every window follows its trial, so no fold splits a trial.
"""

from __future__ import annotations

import logging
from typing import NamedTuple

import numpy as np
from sklearn.model_selection import StratifiedKFold

from him.errors import InvalidInputError
from him.evaluation.adaptation import calibration_folds, calibration_reps
from him.evaluation.experiment_config import PAPER_SPLITS, ExperimentConfig
from him.evaluation.records import TrialTable

__all__ = ["Fold", "check_grid_search", "check_tuning_folds", "protocol_folds", "within_splits"]

logger = logging.getLogger(__name__)


class Fold(NamedTuple):
    """One fold: its number, the test subject, (n,) int trial indices to train and test on, the
    sessions trained and tested on (cross-session; -1 for "several"), and the test session's
    calibration trials of a session adaptation (:mod:`him.evaluation.adaptation`; None without)."""

    index: int
    subject: int
    train: np.ndarray
    test: np.ndarray
    train_session: int = -1
    test_session: int = -1
    calibration: np.ndarray | None = None


def _rarest(table: TrialTable) -> tuple[int, int, int]:
    """(count, subject, motion) of the motion any subject has the fewest trials of."""
    fewest = None
    for s in np.unique(table.subject):
        motions, counts = np.unique(table.motion[table.subject == s], return_counts=True)
        i = int(np.argmin(counts))
        if fewest is None or counts[i] < fewest[0]:
            fewest = (int(counts[i]), int(s), int(motions[i]))
    if fewest is None:
        raise InvalidInputError("the data set has no trials for the within-subject cross-validation")
    return fewest


def check_grid_search(table: TrialTable, cfg: ExperimentConfig, svm: tuple[str, ...]) -> None:
    """Refuse a grid search whose inner CV cannot run inside the within-subject training folds.

    Args:
        table: the trials.
        cfg: the configuration (with the fold count to be used).
        svm: the classifiers the search tunes.

    Raises:
        InvalidInputError: some within-subject training fold holds fewer than 2 trials of a motion.
    """
    if not (cfg.grid_search and "within" in cfg.protocols and any(c in svm for c in cfg.classifiers)):
        return
    count, subject, motion = _rarest(table)
    train = count - -(-count // cfg.n_splits)  # the fewest training trials of that motion in a fold
    if train < 2:
        raise InvalidInputError(
            f"the grid search cross-validates (C, gamma) inside each training fold and needs at least 2 "
            f"training trials of each motion, but with {cfg.n_splits} within-subject folds subject "
            f"{subject}'s training folds hold {train} trial of motion {motion}; leave out grid_search "
            f"(--grid-search), or evaluate leave-one-subject-out only (protocols=('loso',), --protocols loso)"
        )


def check_tuning_folds(folds: list[Fold], table: TrialTable, protocol: str) -> None:
    """Refuse a grid search on a fold whose training trials hold fewer than 2 trials of a motion.

    Raises:
        InvalidInputError: naming the protocol, the fold's subject and sessions, the motion and count.
    """
    for f in folds:
        motions, counts = np.unique(table.motion[f.train], return_counts=True)
        if counts.size and counts.min() < 2:
            m = int(motions[np.argmin(counts)])
            where = f" (training session {f.train_session})" if f.train_session >= 0 else ""
            raise InvalidInputError(
                f"the grid search cross-validates (C, gamma) inside each training fold and needs at least "
                f"2 training trials of each motion, but the {protocol} fold of subject {f.subject}{where} "
                f"holds {int(counts.min())} trial of motion {m}; leave out grid_search (--grid-search)"
            )


def within_splits(table: TrialTable, n_splits: int | None) -> int:
    """The fold count of the within-subject CV on ``table`` (see the module docstring).

    Args:
        table: every trial's subject, motion and repetition.
        n_splits: the folds asked for (an integer >= 2), or None for min(5, the fewest trials any
            subject has of any motion).

    Returns:
        ``n_splits`` when every subject has at least that many trials of each of its motions; for
        None, the paper's 5 or the fewest trials when smaller.

    Raises:
        InvalidInputError: some subject has fewer trials of some motion than ``n_splits`` (the message
            names them and the largest fold count that fits), or only one (no within-subject CV is
            possible; use leave-one-subject-out).
    """
    count, subject, motion = _rarest(table)
    need = 2 if n_splits is None else n_splits
    if count < need:
        has = f"subject {subject} has {count} trial(s) of motion {motion}"
        if count < 2:
            raise InvalidInputError(
                f"within-subject cross-validation needs at least 2 trials of each motion per subject, "
                f"but {has}; evaluate leave-one-subject-out only (protocols=('loso',), --protocols loso)"
            )
        raise InvalidInputError(
            f"within-subject {n_splits}-fold CV needs at least {n_splits} trials of each motion per "
            f"subject, but {has}; at most {count} folds fit this data set: pass n_splits={count} "
            f"(--folds {count})"
        )
    if n_splits is None:
        n_splits = min(PAPER_SPLITS, count)
        if n_splits < PAPER_SPLITS:
            logger.info(
                "within-subject CV with %d folds, not the paper's %d: subject %d has %d trials of motion %d",
                n_splits,
                PAPER_SPLITS,
                subject,
                count,
                motion,
            )
    return n_splits


def _session_list(table: TrialTable) -> dict[int, list[int]]:
    sessions = table.sessions
    return {int(s): sorted({int(v) for v in sessions[table.subject == s]}) for s in np.unique(table.subject)}


def _cross_session(table: TrialTable, pairs: str) -> list[Fold]:
    found = _session_list(table)
    if all(len(v) < 2 for v in found.values()):
        listed = "; ".join(
            f"subject {s}: session{'s' if len(v) > 1 else ''} {', '.join(map(str, v))}"
            for s, v in found.items()
        )
        raise InvalidInputError(
            f"cross-session needs a subject recorded in at least 2 sessions; sessions found per "
            f"subject: {listed or 'none'} (a recording's session is its attrs['session'], default 1)"
        )
    single = [s for s, v in found.items() if len(v) < 2]
    if single:
        logger.info("cross-session: subjects %s have one session and are not evaluated", single)
    sessions = table.sessions
    out = []
    for s, values in found.items():
        if len(values) < 2:
            continue
        firsts = values[:1] if pairs == "first" else values
        for a in firsts:
            for b in values:
                if b == a or (pairs == "first" and b < a):
                    continue
                mine = table.subject == s
                train = np.flatnonzero(mine & (sessions == a))
                test = np.flatnonzero(mine & (sessions == b))
                out.append(Fold(len(out), s, train, test, a, b))
    return out


def protocol_folds(table: TrialTable, cfg: ExperimentConfig, protocol: str) -> list[Fold]:
    """The folds of ``protocol`` on ``table`` (module docstring).

    Raises:
        InvalidInputError: ``loso`` with one subject; ``within`` with too few trials per motion
            (:func:`within_splits`); ``cross-session`` without a subject of two sessions, or with a
            test session of too few repetitions for its calibration trials.
    """
    subjects = np.unique(table.subject)
    if protocol == "loso":
        if subjects.size < 2:
            raise InvalidInputError(
                f"leave-one-subject-out needs >= 2 subjects, the data set has {subjects.size}"
            )
        return [
            Fold(f, int(s), np.flatnonzero(table.subject != s), np.flatnonzero(table.subject == s))
            for f, s in enumerate(subjects)
        ]
    if protocol == "cross-session":
        folds = _cross_session(table, cfg.session_pairs)
        if cfg.adapt == "none" and not calibration_reps(cfg.adapt, cfg.calibration_reps):
            return folds
        return calibration_folds(folds, table, cfg.adapt, cfg.calibration_reps)
    n_splits = within_splits(table, cfg.n_splits)
    out = []
    for s in subjects:
        idx = np.flatnonzero(table.subject == s)
        cv = StratifiedKFold(n_splits, shuffle=True, random_state=cfg.random_state)
        for f, (tr, te) in enumerate(cv.split(idx, table.motion[idx])):
            out.append(Fold(f, int(s), idx[tr], idx[te]))
    return out
