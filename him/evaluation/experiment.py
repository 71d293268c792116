"""The paper's evaluation (Section 5) on a data set, a harder cross-subject test and a cross-session test.

Protocols (:data:`PROTOCOLS`, folds over trials in :mod:`him.evaluation.protocols`): ``within`` (the
paper's within-subject stratified k-fold CV), ``loso`` (leave one subject out) and ``cross-session``
(train on a subject's first session, test on each later one; or every ordered pair of sessions). The
fold counts and the sessions are checked once the trials are read, before any feature is computed.

Modes: ``trial`` (the paper's) decides once per trial, from its whole-trial features; ``window``
decides once per sliding window of each test trial (``window_s``, ``step_s``), after a causal majority
vote over the last ``vote`` windows of the same trial (:mod:`him.evaluation.windows`). A window longer
than the shortest trial is refused, naming that trial.

Per fold and modality (``hybrid``, ``semg``, ``kinect``) the features of the training trials (windows)
are standardised and each classifier is fitted; cross-session, ``adapt`` may re-standardise the test
session on its own windows or recalibrate on its first repetitions, for every classifier alike
(:mod:`him.evaluation.adaptation`). OvO, DAG and ADAG share **one** RBF SVC fit per fold:
OvO is its own ``predict`` (libsvm voting), DAG and ADAG evaluate their graphs on its pairwise decision
values (:meth:`~him.classify.ADAGClassifier.from_svc`); the training time of that SVC is charged to each
of the three. OvR, KNN (k = 5), FCM (the paper's, unsupervised), ``fcm_seeded`` (one cluster per class,
seeded at its mean) and LDA are fitted separately. Folds with the same training trials share one fit
(cross-session ``first``: a subject's model of session 1 tests each later session); its training time is
charged to the first of them.

Hyper-parameters: ``C = 1`` and ``gamma = "scale"`` (1 / n_features on standardised features) unless
``grid_search=True``, which runs :func:`him.classify.grid_search` (the paper's C = 2^-5…2^5 grid and its
refinement, five-fold CV, fewer folds when a motion has fewer training trials) on each training fold of
the SVM methods — inside the fold, so the test trials never influence (C, γ). In window mode the inner
folds are grouped by trial (the trial of each window is its group): overlapping windows of one trial on
both sides of an inner split would reward the kernel that memorises trials; and the search sees only
every ``search_stride``-th window of each training trial (default: non-overlapping windows,
``round(window_s / step_s)``; :mod:`him.evaluation.windows`), the final fit every window. The search is
off by default because it multiplies the run time by about a hundred.

Features do not depend on the training data (only the scaler does), so every trial's (window's) sEMG
and Kinect features are computed once, timed, and sliced per fold. Reading, segmentation and features
run on ``n_jobs`` threads (every core by default; :mod:`him.recognition.parallel`), with the serial
results. Node-order sensitivity (DAG vs ADAG
over ``n_orders`` random node orders, :func:`him.classify.order_sensitivity`) is measured on the hybrid
(else the first) modality's shared SVC of every fold, per window without the vote in window mode; the
accuracies of one order are pooled over folds.

:class:`ExperimentResult` keeps every fold's decisions; confusion matrices, per-motion, per-subject and
per-method rates and their confidence intervals are derived from them.
"""

from __future__ import annotations

import dataclasses
import logging
import os
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from joblib import Parallel, delayed
from tqdm.auto import tqdm

from him.classify import ADAGClassifier, DAGClassifier, grid_search, make_ovo, order_sensitivity
from him.data import Dataset, Recording, open_dataset
from him.errors import InvalidInputError
from him.evaluation.adaptation import adapted_matrices
from him.evaluation.protocols import (
    Fold,
    check_grid_search,
    check_tuning_folds,
    protocol_folds,
    within_splits,
)
from him.evaluation.results import (
    PROTOCOLS,
    ExperimentConfig,
    ExperimentResult,
    FoldRecord,
    Timing,
    TrialTable,
)
from him.evaluation.windows import causal_vote, check_windows_fit, search_stride, search_windows
from him.recognition.classifiers import classifier_for
from him.recognition.features import (
    TrialData,
    emg_trial_features,
    kinect_trial_features,
    window_matrix,
)
from him.recognition.parallel import busy_seconds
from him.recognition.trials import read_trials

__all__ = [
    "PROTOCOLS",
    "ExperimentConfig",
    "ExperimentResult",
    "FoldRecord",
    "Timing",
    "TrialTable",
    "run_experiment",
    "within_splits",
]

logger = logging.getLogger(__name__)

_SHARED = ("adag", "dag", "ovo")
_SVM = (*_SHARED, "ovr")  # the classifiers the grid search tunes


class _Recordings:
    """Recordings held in memory, read as a :class:`~him.data.Dataset` reads its files."""

    def __init__(self, recordings: Sequence[Recording]) -> None:
        bad = [i for i, r in enumerate(recordings) if not isinstance(r, Recording)]
        if bad:
            got = type(recordings[bad[0]]).__name__
            raise InvalidInputError(f"recordings[{bad[0]}] is a {got}, expected a him.data.Recording")
        self._recordings = list(recordings)

    def __len__(self) -> int:
        return len(self._recordings)

    def read(self, i: int, *, load_frames: bool = True) -> Recording:
        rec = self._recordings[i]
        return rec if load_frames or rec.depth is None else dataclasses.replace(rec, depth=None, rgb=None)


def _load(dataset: Dataset, cfg: ExperimentConfig) -> tuple[list[TrialData], TrialTable, float]:
    """Every recording's trials (read, segmented and cut on ``cfg.n_jobs`` threads, in order), their
    table, and the wall-clock time during which a recording was being segmented, s."""
    need_frames = any(m != "semg" for m in cfg.modalities)
    # segmented whichever the source: timed as the paper's workload
    recs = read_trials(
        dataset, source=cfg.source, segment=True, load_frames=need_frames, n_jobs=cfg.n_jobs, progress=True
    )
    trials: list[TrialData] = [t for r in recs for t in r.trials.trials]
    subj = [r.subject_id for r in recs for _ in r.trials.trials]
    session = [int(r.attrs.get("session", 1)) for r in recs for _ in r.trials.trials]
    motion = [m for r in recs for m in r.trials.labels.tolist()]
    rep = [k for r in recs for k in r.trials.repetitions.tolist()]
    names = next((r.attrs["class_names"] for r in recs if r.attrs.get("class_names")), None)
    table = TrialTable(np.asarray(subj, np.int64), np.asarray(motion, np.int64), np.asarray(rep, np.int64))
    table = table._replace(session=np.asarray(session, np.int64), class_names=tuple(names) if names else None)
    return trials, table, busy_seconds(r.segmentation for r in recs if r.segmentation is not None)


def _describe(table: TrialTable, i: int) -> str:
    """A trial for a message: subject, session, class name and id, repetition."""
    name = table.names([table.motion[i]])[0]
    return (
        f"subject {table.subject[i]}, session {table.sessions[i]}, {name!r} (motion {table.motion[i]}), "
        f"repetition {table.repetition[i]}"
    )


def _features(
    trials: list[TrialData], cfg: ExperimentConfig
) -> tuple[dict[str, np.ndarray], np.ndarray | None, float, float]:
    """Features per modality (one row per trial, or per window), the trial of each window (None in
    trial mode), and the sEMG and Kinect feature times in s (wall-clock, blocks of trials on
    ``cfg.n_jobs`` threads)."""
    kw = {"zc_eps_uV": cfg.zc_eps_uV, "ssc_eps_uV": cfg.ssc_eps_uV, "n_jobs": cfg.n_jobs}
    windowed = cfg.mode == "window"
    t0 = time.perf_counter()
    if windowed:
        emg, owner = window_matrix(trials, cfg.window_s, cfg.step_s, cfg.emg_features, **kw)
    else:
        emg, owner = emg_trial_features(trials, cfg.emg_features, **kw), None
    emg_s = time.perf_counter() - t0
    kin, kin_s = None, 0.0
    if any(m != "semg" for m in cfg.modalities):
        t0 = time.perf_counter()
        kin_kw = {"n_jobs": cfg.n_jobs, "progress": True}
        if windowed:
            kin_kw.update(modality="kinect", kinect_params=cfg.kinect_params)
            kin, _ = window_matrix(trials, cfg.window_s, cfg.step_s, **kin_kw)
        else:
            kin = kinect_trial_features(trials, cfg.kinect_params, **kin_kw)
        kin_s = time.perf_counter() - t0
    features = {"semg": emg}
    if kin is not None:
        features["kinect"], features["hybrid"] = kin, np.hstack([emg, kin])
    return features, owner, emg_s, kin_s


def _rows(owner: np.ndarray | None, trials: np.ndarray) -> np.ndarray:
    """Feature rows of ``trials``: the trials themselves, or their windows in order."""
    return trials if owner is None else np.flatnonzero(np.isin(owner, trials))


def _share_training(folds: list[Fold]) -> list[list[Fold]]:
    """The folds grouped by their training trials (cross-session "first": one model per subject
    serves each later session), in order."""
    groups: dict[bytes, list[Fold]] = {}
    for f in folds:
        groups.setdefault(np.sort(f.train).tobytes(), []).append(f)
    return list(groups.values())


def _run_fold(
    features: dict[str, np.ndarray],
    owner: np.ndarray | None,
    motion: np.ndarray,
    protocol: str,
    folds: list[Fold],
    cfg: ExperimentConfig,
) -> tuple[list[FoldRecord], list[tuple[np.ndarray, np.ndarray, int]]]:
    """Fit every method once on the training trials the ``folds`` share, and test it on each fold's
    test trials; the training time is charged to the first fold's record (0 on the others)."""
    tr = _rows(owner, folds[0].train)
    y = motion if owner is None else motion[owner]
    groups = None if owner is None else owner[tr]
    tests = [_rows(owner, f.test) for f in folds]
    stride = search_stride(cfg.window_s, cfg.step_s, cfg.search_stride)
    records: list[FoldRecord] = []
    orders = []
    order_modality = "hybrid" if "hybrid" in cfg.modalities else cfg.modalities[0]
    for modality in cfg.modalities:
        Xtr, Xtes = adapted_matrices(features[modality], lambda t: _rows(owner, t), folds, cfg.adapt)
        C, gamma = cfg.C, cfg.gamma
        if cfg.grid_search and any(c in _SVM for c in cfg.classifiers):
            k = int(np.unique(motion[folds[0].train], return_counts=True)[1].min())  # training trials
            sub = slice(None) if owner is None else search_windows(groups, stride)
            ys, gs = y[tr][sub], None if groups is None else groups[sub]
            res = grid_search(Xtr[sub], ys, groups=gs, n_splits=min(5, k), random_state=cfg.random_state)
            C, gamma = res.best_C, res.best_gamma
        g = float(gamma) if not isinstance(gamma, str) else 1.0 / Xtr.shape[1]

        def test(name: str, est: Any, train_s: float, svm: bool = True) -> None:
            cg = (C, g) if svm else (np.nan, np.nan)  # noqa: B023 - called within this iteration only
            for i, (fold, te, Xte) in enumerate(zip(folds, tests, Xtes, strict=True)):  # noqa: B023
                t0 = time.perf_counter()
                trial = fold.test if owner is None else owner[te]
                pred = est.predict(Xte)
                pred = pred if owner is None else causal_vote(pred, trial, cfg.vote)
                predict_s = time.perf_counter() - t0
                row = (protocol, modality, name, fold.index, fold.subject, trial, pred, *cg)  # noqa: B023
                fit_s = train_s if i == 0 else 0.0
                records.append(FoldRecord(*row, fit_s, predict_s, fold.train_session, fold.test_session))

        shared = [c for c in cfg.classifiers if c in _SHARED]
        if shared:
            t0 = time.perf_counter()
            svc = make_ovo(C=C, gamma=gamma).fit(Xtr, y[tr])
            train_s = time.perf_counter() - t0
            graphs = {"adag": ADAGClassifier.from_svc(svc), "dag": DAGClassifier.from_svc(svc), "ovo": svc}
            for name in shared:
                test(name, graphs[name], train_s)
            if modality == order_modality and cfg.n_orders:
                for te, Xte in zip(tests, Xtes, strict=True):
                    o = order_sensitivity(svc, Xte, y[te], cfg.n_orders, random_state=cfg.random_state)
                    orders.append((o.dag.accuracies, o.adag.accuracies, te.size))
        for name in (c for c in cfg.classifiers if c not in _SHARED):
            params = {"random_state": cfg.random_state} if name == "fcm" else {}
            est = classifier_for(name, C, gamma, **params)
            t0 = time.perf_counter()
            est.fit(Xtr, y[tr])
            test(name, est, time.perf_counter() - t0, svm=name == "ovr")
    return records, orders


def run_experiment(
    dataset: str | os.PathLike[str] | Dataset | Sequence[Recording], config: ExperimentConfig | None = None
) -> ExperimentResult:
    """Run the protocols of ``config`` on a data set.

    Args:
        dataset: a data set directory, an open :class:`~him.data.Dataset`, or a sequence of
            :class:`~him.data.Recording` (e.g. real recordings loaded in memory). A recording's session
            is ``attrs["session"]`` (default 1), its class names ``attrs["class_names"]`` (default the
            ten motions of :mod:`him.motions`).
        config: what to run (default :class:`ExperimentConfig()`).

    Returns:
        An :class:`~him.evaluation.results.ExperimentResult` with every fold's decisions; its config
        holds the within-subject fold count actually used (:func:`within_splits`).

    Raises:
        InvalidInputError: no trials in the data set, too few trials per motion for the within-subject
            folds (:func:`within_splits`) or for a grid search inside a training fold (fewer than 2
            training trials of a motion), a single subject for leave-one-subject-out, no subject with
            two sessions for cross-session, or (window mode) a window longer than the shortest trial;
            raised once the recordings are read, before any feature is computed.
    """
    cfg = ExperimentConfig() if config is None else config
    if isinstance(dataset, Dataset):
        ds = dataset
    elif isinstance(dataset, str | os.PathLike):
        ds = open_dataset(dataset)
    else:
        ds = _Recordings(dataset)
    trials, table, seg_s = _load(ds, cfg)
    if not trials:
        raise InvalidInputError(f"the data set has {len(ds)} recording(s) but no motion trials to evaluate")
    if "within" in cfg.protocols:
        cfg = dataclasses.replace(cfg, n_splits=within_splits(table, cfg.n_splits))
        check_grid_search(table, cfg, _SVM)
    folds = {p: protocol_folds(table, cfg, p) for p in cfg.protocols}
    if cfg.grid_search and any(c in _SVM for c in cfg.classifiers):
        for p in cfg.protocols:
            check_tuning_folds(folds[p], table, p)
    if cfg.mode == "window":
        check_windows_fit(trials, cfg.window_s, lambda i: _describe(table, i))
    tasks = [(p, shared) for p in cfg.protocols for shared in _share_training(folds[p])]
    features, owner, emg_s, kin_s = _features(trials, cfg)
    jobs = Parallel(n_jobs=cfg.n_jobs, return_as="generator")(
        delayed(_run_fold)(features, owner, table.motion, p, shared, cfg) for p, shared in tasks
    )
    records: list[FoldRecord] = []
    orders: dict[str, list] = {p: [] for p in cfg.protocols}
    with tqdm(zip(tasks, jobs, strict=True), total=len(tasks), desc="folds", unit="model") as bar:
        for (p, _), (recs, order) in bar:
            records += recs
            orders[p] += order
    return ExperimentResult.build(cfg, table, records, Timing(seg_s, emg_s, kin_s), orders)
