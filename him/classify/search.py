"""The (C, γ) search of §2.4: an exponential grid, five-fold stratified cross-validation, the smallest C
among equal best accuracies, then a step-by-step refinement around the winner.

Grid. C = 2^-5 … 2^5 (Eq. 11, :data:`C_EXPONENTS`). The paper gives no γ grid; the default
:data:`GAMMA_EXPONENTS` is γ = 2^-15, 2^-13, …, 2^3, the grid of the LIBSVM guide (Hsu, Chang & Lin),
which suits standardised features. Both grids are arguments, as exponents of 2.

Selection. The score is the mean accuracy over ``n_splits`` stratified folds (shuffled with
``random_state``; :func:`search_folds`). Among scores equal to the best (within 1e-12) the smallest C
wins (the paper's rule); if several γ remain, the smallest γ wins — the smoothest kernel, the same
preference for the simpler model.

Refinement. Starting from the grid winner, each round evaluates the 3 × 3 neighbourhood at half the
previous step in log2 C and log2 γ (the first round: half the grid spacing), clipped to the grid's range,
and moves to the best point by the same rule (the centre competes too). ``refine_rounds`` rounds.

Groups. Samples that are not independent — the overlapping windows of one trial, the trials of one
repetition cycle or session — must not be split between a training and a validation fold: a window
whose neighbour (sharing most of its samples) was trained on is recognised by memory, and the search then
rewards the narrowest kernel, which generalises worst to a new trial or session. With ``groups`` (one
id per sample) the folds are :class:`~sklearn.model_selection.StratifiedGroupKFold`: whole groups, class
proportions kept as far as whole groups allow; each class must occur in at least ``n_splits`` groups.
Without ``groups`` every sample is its own group (:class:`~sklearn.model_selection.StratifiedKFold`).

Modes. :func:`grid_search` finds one (C, γ) for all pairs (any estimator with ``C`` and ``gamma``
parameters; default :class:`ADAGClassifier`). :func:`grid_search_per_pair` tunes each pairwise binary
SVM on its own two classes and returns ``{(class_a, class_b): (C, γ)}``, the ``pair_params`` of
:class:`ADAGClassifier` / :class:`DAGClassifier` (the paper quotes such a per-motion optimum, (1, 0.0237)).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt
from joblib import Parallel, delayed
from sklearn.base import BaseEstimator, clone
from sklearn.model_selection import StratifiedGroupKFold, StratifiedKFold, cross_val_score
from sklearn.svm import SVC
from sklearn.utils.multiclass import check_classification_targets

from him.classify.graphs import pair_list
from him.classify.pairwise import ADAGClassifier, python_label
from him.errors import InvalidInputError

__all__ = [
    "C_EXPONENTS",
    "GAMMA_EXPONENTS",
    "PairSearchResult",
    "RefinementStep",
    "SearchResult",
    "grid_search",
    "grid_search_per_pair",
    "search_folds",
]

logger = logging.getLogger(__name__)

C_EXPONENTS: tuple[int, ...] = tuple(range(-5, 6))
GAMMA_EXPONENTS: tuple[int, ...] = tuple(range(-15, 4, 2))
_TIE = 1e-12


class RefinementStep(NamedTuple):
    """The centre after one refinement round (round 0: the grid winner) and the log2 steps used."""

    round: int
    log2_C_step: float
    log2_gamma_step: float
    C: float
    gamma: float
    score: float


class SearchResult(NamedTuple):
    """Outcome of a (C, γ) search. ``grid_scores[i, j]`` is the mean CV accuracy at
    (``C_values[i]``, ``gamma_values[j]``); ``path`` starts at the grid winner; ``n_evaluated`` counts the
    (C, γ) points cross-validated, grid and refinement together."""

    best_C: float
    best_gamma: float
    best_score: float
    C_values: np.ndarray
    gamma_values: np.ndarray
    grid_scores: np.ndarray
    path: tuple[RefinementStep, ...]
    n_evaluated: int


class PairSearchResult(NamedTuple):
    """Per-pair search: ``pair_params[(a, b)] = (C, γ)`` for the sorted labels a < b, and the full
    :class:`SearchResult` of each pair."""

    pair_params: dict[tuple[Any, Any], tuple[float, float]]
    results: dict[tuple[Any, Any], SearchResult]


def _check_folds(y: np.ndarray, n_splits: int, groups: np.ndarray | None = None) -> None:
    if not (isinstance(n_splits, int | np.integer) and n_splits >= 2):
        raise InvalidInputError(f"n_splits must be an integer >= 2, got {n_splits!r}")
    classes, counts = np.unique(y, return_counts=True)
    if classes.size < 2:
        raise InvalidInputError(f"the search needs at least 2 classes; got 1 class ({classes[0]!r})")
    if groups is not None:
        pairs = np.unique(np.column_stack([np.unique(y, return_inverse=True)[1], groups]), axis=0)
        counts = np.bincount(pairs[:, 0], minlength=classes.size)
    if counts.min() < n_splits:
        worst = python_label(classes[np.argmin(counts)])
        what = "groups holding each class" if groups is not None else "samples per class"
        raise InvalidInputError(
            f"{n_splits}-fold stratified cross-validation needs at least {n_splits} {what}; "
            f"class {worst!r} has {counts.min()}"
        )


def _check_groups(groups: npt.ArrayLike | None, n_samples: int) -> np.ndarray | None:
    """``groups`` as (n_samples,) integer codes, or None."""
    if groups is None:
        return None
    g = np.asarray(groups)
    if g.ndim != 1 or g.shape[0] != n_samples:
        raise InvalidInputError(
            f"groups must hold one group id per sample, (n_samples,) = ({n_samples},); got shape {g.shape}"
        )
    return np.unique(g, return_inverse=True)[1]


def search_folds(
    y: npt.ArrayLike,
    groups: npt.ArrayLike | None = None,
    *,
    n_splits: int = 5,
    random_state: int | None = 0,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """The (train index, validation index) folds of the search (module docstring, "Groups").

    Args:
        y: (n_samples,) class labels.
        groups: (n_samples,) group id of each sample (a trial, a repetition cycle, a session), or None
            for one group per sample.
        n_splits: folds, >= 2.
        random_state: seed of the shuffle.

    Returns:
        ``n_splits`` pairs of int index arrays; with ``groups``, no group is in both parts of a pair.

    Raises:
        InvalidInputError: ``n_splits`` < 2, a single class, a class with fewer samples (or groups)
            than ``n_splits``, or ``groups`` of another length than ``y``.
    """
    y = np.asarray(y)
    check_classification_targets(y)
    g = _check_groups(groups, y.shape[0])
    _check_folds(y, n_splits, g)
    if g is None:
        cv = StratifiedKFold(n_splits=n_splits, shuffle=True, random_state=random_state)
        return list(cv.split(np.zeros((y.size, 1)), y))
    cv = StratifiedGroupKFold(n_splits=n_splits, shuffle=True, random_state=random_state)
    return list(cv.split(np.zeros((y.size, 1)), y, g))


def _exponents(values: Sequence[float], name: str) -> np.ndarray:
    e = np.asarray(values, dtype=float)
    if e.ndim != 1 or e.size == 0 or not np.all(np.isfinite(e)) or np.any(np.diff(e) <= 0):
        raise InvalidInputError(
            f"{name} must be a non-empty increasing sequence of finite exponents, got {values!r}"
        )
    return e


def _cv_score(estimator: BaseEstimator, X, y, log2_C: float, log2_gamma: float, cv) -> float:
    est = clone(estimator).set_params(C=2.0**log2_C, gamma=2.0**log2_gamma)
    return float(np.mean(cross_val_score(est, X, y, cv=cv, scoring="accuracy")))


def _best(points: dict[tuple[float, float], float], keys) -> tuple[float, float]:
    """Highest score; among ties the smallest log2 C, then the smallest log2 γ."""
    top = max(points[k] for k in keys)
    return min(k for k in keys if points[k] >= top - _TIE)


def grid_search(
    X: npt.ArrayLike,
    y: npt.ArrayLike,
    *,
    groups: npt.ArrayLike | None = None,
    estimator: BaseEstimator | None = None,
    C_exponents: Sequence[float] = C_EXPONENTS,
    gamma_exponents: Sequence[float] = GAMMA_EXPONENTS,
    n_splits: int = 5,
    refine_rounds: int = 3,
    random_state: int | None = 0,
    n_jobs: int | None = None,
) -> SearchResult:
    """Search one (C, γ) for ``estimator`` (see the module docstring for the rules).

    Args:
        X: (n_samples, n_features) features (standardised).
        y: (n_samples,) labels.
        groups: (n_samples,) group of each sample (e.g. the trial of each window), or None: folds of
            whole groups (:func:`search_folds`).
        estimator: any estimator with ``C`` and ``gamma`` parameters; default :class:`ADAGClassifier`.
        C_exponents, gamma_exponents: log2 grids.
        n_splits: cross-validation folds.
        refine_rounds: rounds of the 3 × 3 refinement.
        random_state: seed of the fold shuffle.
        n_jobs: joblib workers over grid points.

    Returns:
        The :class:`SearchResult`.

    Raises:
        InvalidInputError: bad grids, ``n_splits`` or ``refine_rounds``; too few samples (groups) of a
            class for the folds; ``groups`` of another length than ``y``.
    """
    X = np.asarray(X, dtype=float)
    y = np.asarray(y)
    if not (isinstance(refine_rounds, int | np.integer) and refine_rounds >= 0):
        raise InvalidInputError(f"refine_rounds must be an integer >= 0, got {refine_rounds!r}")
    cv = search_folds(y, groups, n_splits=n_splits, random_state=random_state)
    ce, ge = _exponents(C_exponents, "C_exponents"), _exponents(gamma_exponents, "gamma_exponents")
    est = ADAGClassifier() if estimator is None else estimator
    parallel = Parallel(n_jobs=n_jobs)
    scores: dict[tuple[float, float], float] = {}

    def evaluate(keys: list[tuple[float, float]]) -> None:
        new = [k for k in dict.fromkeys(keys) if k not in scores]
        values = parallel(delayed(_cv_score)(est, X, y, c, g, cv) for c, g in new)
        scores.update(zip(new, values, strict=True))

    grid = [(float(c), float(g)) for c in ce for g in ge]
    evaluate(grid)
    centre = _best(scores, grid)
    step_c = float(np.min(np.diff(ce)) if ce.size > 1 else 1.0) / 2
    step_g = float(np.min(np.diff(ge)) if ge.size > 1 else 1.0) / 2
    path = [RefinementStep(0, 0.0, 0.0, 2.0 ** centre[0], 2.0 ** centre[1], scores[centre])]
    for r in range(1, refine_rounds + 1):
        hood = [
            (
                float(np.clip(centre[0] + dc * step_c, ce[0], ce[-1])),
                float(np.clip(centre[1] + dg * step_g, ge[0], ge[-1])),
            )
            for dc in (-1, 0, 1)
            for dg in (-1, 0, 1)
        ]
        evaluate(hood)
        centre = _best(scores, hood)
        path.append(RefinementStep(r, step_c, step_g, 2.0 ** centre[0], 2.0 ** centre[1], scores[centre]))
        step_c, step_g = step_c / 2, step_g / 2
    logger.info("best C=%g gamma=%g, CV accuracy %.4f (%d points)", *path[-1][3:], len(scores))
    table = np.array([[scores[(float(c), float(g))] for g in ge] for c in ce])
    return SearchResult(
        best_C=path[-1].C,
        best_gamma=path[-1].gamma,
        best_score=path[-1].score,
        C_values=2.0**ce,
        gamma_values=2.0**ge,
        grid_scores=table,
        path=tuple(path),
        n_evaluated=len(scores),
    )


def grid_search_per_pair(
    X: npt.ArrayLike,
    y: npt.ArrayLike,
    *,
    groups: npt.ArrayLike | None = None,
    C_exponents: Sequence[float] = C_EXPONENTS,
    gamma_exponents: Sequence[float] = GAMMA_EXPONENTS,
    n_splits: int = 5,
    refine_rounds: int = 3,
    random_state: int | None = 0,
    n_jobs: int | None = None,
) -> PairSearchResult:
    """Tune each pairwise binary RBF SVM on its own two classes; ``n_jobs`` joblib workers over pairs,
    ``groups`` as in :func:`grid_search` (the other arguments too).

    Returns ``pair_params`` for every pair of the sorted classes, for ``ADAGClassifier(pair_params=…)``."""
    X = np.asarray(X, dtype=float)
    y = np.asarray(y)
    check_classification_targets(y)
    g = _check_groups(groups, y.shape[0])
    _check_folds(y, n_splits, g)
    classes = np.unique(y)
    keys = [(python_label(classes[a]), python_label(classes[b])) for a, b in pair_list(classes.size)]
    masks = [(y == a) | (y == b) for a, b in keys]
    kwargs = dict(
        estimator=SVC(kernel="rbf"),
        C_exponents=C_exponents,
        gamma_exponents=gamma_exponents,
        n_splits=n_splits,
        refine_rounds=refine_rounds,
        random_state=random_state,
    )
    results = Parallel(n_jobs=n_jobs)(
        delayed(grid_search)(X[mk], y[mk], groups=None if g is None else g[mk], **kwargs) for mk in masks
    )
    by_pair = dict(zip(keys, results, strict=True))
    return PairSearchResult({k: (r.best_C, r.best_gamma) for k, r in by_pair.items()}, by_pair)
