"""The (C, γ) search over grouped folds: no group is split, and shuffled windows reward overfitting."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.svm import SVC

from him.classify import grid_search, grid_search_per_pair, search_folds
from him.errors import InvalidInputError


def _trial_windows(
    trials_per_class: int, seed: int, windows: int = 12, dim: int = 6
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Windows of trials: a weak class signal, a strong signature of each trial, and a slow drift
    from window to window (overlapping windows of one trial are near copies)."""
    rng = np.random.default_rng(seed)
    means = np.random.default_rng(99).normal(0, 0.6, (2, dim))
    X, y, groups = [], [], []
    for c in range(2):
        for _ in range(trials_per_class):
            signature = means[c] + rng.normal(0, 1.0, dim)
            X.append(signature + np.cumsum(rng.normal(0, 0.08, (windows, dim)), axis=0))
            y += [c] * windows
            groups += [len(groups) // windows] * windows
    return np.vstack(X), np.array(y), np.array(groups)


def test_grouped_folds_never_split_a_group_and_validate_every_sample_once() -> None:
    _, y, groups = _trial_windows(8, seed=0)
    folds = search_folds(y, groups, n_splits=4, random_state=0)
    assert len(folds) == 4
    for train, valid in folds:
        assert not set(groups[train]) & set(groups[valid])
        assert set(y[valid]) == {0, 1}  # stratified over whole groups
    assert np.array_equal(np.sort(np.concatenate([v for _, v in folds])), np.arange(y.size))
    # without groups the same windows are shuffled apart: most trials straddle a split
    split = [set(groups[t]) & set(groups[v]) for t, v in search_folds(y, n_splits=4, random_state=0)]
    assert all(len(s) > 10 for s in split)


def test_shuffled_windows_pick_a_worse_kernel_than_grouped_folds_on_new_trials() -> None:
    X, y, groups = _trial_windows(8, seed=4)
    X_new, y_new, _ = _trial_windows(40, seed=1004)  # trials never seen
    kw = {
        "estimator": SVC(),
        "C_exponents": [-3, 1, 5],
        "gamma_exponents": [-9, -5, -1, 3],
        "refine_rounds": 0,
        "n_splits": 4,
    }
    shuffled = grid_search(X, y, **kw)
    grouped = grid_search(X, y, groups=groups, **kw)
    # shuffled CV recognises the held-out windows by their trial: a perfect score for a narrow kernel
    assert shuffled.best_score == 1.0 and shuffled.best_gamma > grouped.best_gamma
    assert grouped.best_score < 0.95
    on_new = {
        name: SVC(C=r.best_C, gamma=r.best_gamma).fit(X, y).score(X_new, y_new)
        for name, r in (("shuffled", shuffled), ("grouped", grouped))
    }
    assert on_new["grouped"] > on_new["shuffled"] + 0.2, on_new


def test_groups_of_another_length_are_refused() -> None:
    X, y, groups = _trial_windows(4, seed=0)
    with pytest.raises(
        InvalidInputError,
        match=r"groups must hold one group id per sample, \(n_samples,\) = \(96,\); got shape \(95,\)",
    ):
        grid_search(X, y, groups=groups[:-1])
    with pytest.raises(InvalidInputError, match=r"got shape \(96, 1\)"):
        grid_search_per_pair(X, y, groups=groups[:, None])


def test_a_class_in_fewer_groups_than_folds_is_refused() -> None:
    _, y, groups = _trial_windows(3, seed=0)  # 3 trials (groups) per class
    with pytest.raises(
        InvalidInputError,
        match="4-fold stratified cross-validation needs at least 4 groups holding each class; class 0 has 3",
    ):
        search_folds(y, groups, n_splits=4)
    assert len(search_folds(y, groups, n_splits=3)) == 3


def test_per_pair_search_takes_the_groups_of_each_pair() -> None:
    X, y, groups = _trial_windows(4, seed=0)
    res = grid_search_per_pair(
        X, y, groups=groups, C_exponents=[0], gamma_exponents=[-3, -1], refine_rounds=0, n_splits=2
    )
    assert list(res.pair_params) == [(0, 1)]
    assert res.results[(0, 1)].grid_scores.shape == (1, 2)
