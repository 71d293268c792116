"""The experiment's window mode: a decision per sliding window, and the causal majority vote.

Windows. Every trial is cut into the windows of :func:`him.recognition.features.window_matrix`
(``window_s`` long, one every ``step_s`` from the trial's first sample, a trailing partial window
dropped); each window is one decision, labelled with its trial's motion. The folds of every protocol are
folds of *trials*: all windows of a trial are on the same side, so no test window overlaps a training
window, and the grid search inside a training fold takes the trial of each window as its group
(:func:`him.classify.search_folds`).

Search subsample. The windows of a trial overlap, so every window is nearly a copy of its neighbours;
cross-validating the (C, γ) search on all of them costs many times more than on distinct windows and
adds little information. The search (only the search; the final fit uses every window) therefore sees
every ``stride``-th window of each trial, from its first (:func:`search_windows`); by default
``stride = max(1, round(window_s / step_s))`` (:func:`search_stride`), the windows the search uses then
do not overlap (0.2 s windows every 0.05 s: every 4th window). ``stride = 1`` keeps every window. The
subsample is taken per trial, so a trial's kept windows stay one group of the grouped folds.

Vote. With ``vote = n`` the decision at window ``i`` is the majority of the classifier's outputs for
windows ``i − n + 1 … i`` of the same trial — fewer at the trial's start: the vote is causal (it never
looks at a later window, as an online recogniser could not) and never crosses a trial boundary (a trial
is one stream of windows here). A tie goes to the tied label output most recently. ``n = 1``: no vote,
every window decides alone. Voting over n windows of step s delays a change of decision by up to
``(n − 1) · s`` seconds.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

from him.errors import InvalidInputError
from him.recognition.features import TrialData
from him.recognition.window_stride import every_kth_window, is_stride

__all__ = [
    "causal_vote",
    "check_search_stride",
    "check_windows_fit",
    "search_stride",
    "search_windows",
    "window_size",
]


def window_size(fs: float, window_s: float) -> int:
    """Samples in one window, ``round(window_s · fs)`` (as :func:`him.recognition.features.window_matrix`)."""
    return int(window_s * fs + 0.5)


def search_stride(window_s: float, step_s: float, stride: int | None = None) -> int:
    """The stride of the search subsample (module docstring, "Search subsample").

    Args:
        window_s, step_s: window length and hop, s (> 0).
        stride: an integer >= 1, or None for ``max(1, round(window_s / step_s))`` (non-overlapping).

    Returns:
        The stride, >= 1.

    Raises:
        InvalidInputError: ``stride`` neither None nor an integer >= 1.
    """
    if stride is None:
        return max(1, round(window_s / step_s))
    return _check_stride(stride)


def _check_stride(stride: object) -> int:
    if not is_stride(stride):
        raise InvalidInputError(
            f"search_stride must be None (non-overlapping windows) or an integer >= 1 "
            f"(every k-th window of a trial; 1: every window), got {stride!r}"
        )
    return int(stride)


def check_search_stride(stride: object, mode: str) -> int:
    """Check an explicit ``search_stride`` of :class:`~him.evaluation.ExperimentConfig`.

    Returns:
        ``stride`` as an int.

    Raises:
        InvalidInputError: ``stride`` not an integer >= 1, or ``mode`` not ``"window"`` (the stride
            subsamples windows).
    """
    k = _check_stride(stride)
    if mode != "window":
        raise InvalidInputError(
            f"search_stride={stride!r} subsamples the windows of the search; it needs mode='window' "
            f"(--mode window), got mode={mode!r}"
        )
    return k


def search_windows(stream: npt.ArrayLike, stride: int) -> np.ndarray:
    """Every ``stride``-th window of each stream (trial), from its first
    (:func:`him.recognition.window_stride.every_kth_window`).

    Raises:
        InvalidInputError: ``stream`` not 1-D, or ``stride`` not an integer >= 1.
    """
    return every_kth_window(stream, _check_stride(stride))


def check_windows_fit(
    trials: Sequence[TrialData], window_s: float, describe: Callable[[int], str] | None = None
) -> None:
    """Refuse a window longer than the shortest trial, naming that trial.

    Args:
        trials: the trials.
        window_s: window length, s.
        describe: the description of trial ``i`` for the message (e.g. "subject 3, session 1,
            'fist' (motion 7), repetition 2"), or None for "trial i".

    Raises:
        InvalidInputError: some trial has fewer samples than one window.
    """
    if not trials:
        return
    spare = np.array([np.shape(t.emg_uV)[0] - window_size(t.fs, window_s) for t in trials])
    i = int(np.argmin(spare))
    if spare[i] >= 0:
        return
    t = trials[i]
    n = int(np.shape(t.emg_uV)[0])
    name = describe(i) if describe is not None else f"trial {i}"
    raise InvalidInputError(
        f"window mode: a window of {window_s:g} s ({window_size(t.fs, window_s)} samples at {t.fs:g} Hz) "
        f"is longer than the shortest trial, {name}: {n} samples ({n / t.fs:.3f} s); "
        f"choose a window of at most {n / t.fs:.3f} s (--window-s)"
    )


def causal_vote(pred: npt.ArrayLike, stream: npt.ArrayLike, n: int) -> np.ndarray:
    """Majority vote over the last ``n`` outputs of each stream (module docstring).

    Args:
        pred: (N,) the classifier's output for each window, in time order within each stream.
        stream: (N,) stream (trial) of each window; the windows of one stream are contiguous.
        n: windows voted over, >= 1 (1 returns ``pred``).

    Returns:
        (N,) the voted decisions, of ``pred``'s dtype.

    Raises:
        InvalidInputError: ``n`` < 1 or not an integer, or ``pred`` and ``stream`` of other shapes.
    """
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise InvalidInputError(f"vote must be an integer >= 1 (windows voted over), got {n!r}")
    p = np.asarray(pred)
    s = np.asarray(stream)
    if p.ndim != 1 or s.shape != p.shape:
        raise InvalidInputError(
            f"pred and stream must be two (N,) arrays, got shapes {p.shape} and {s.shape}"
        )
    if n == 1 or p.size == 0:
        return p.copy()
    classes, idx = np.unique(p, return_inverse=True)
    N, k = p.size, classes.size
    rows = np.arange(N)
    onehot = np.zeros((N, k), dtype=np.int64)
    onehot[rows, idx] = 1
    total = np.cumsum(onehot, axis=0)
    first = np.flatnonzero(np.r_[True, s[1:] != s[:-1]])  # first window of each stream
    start = first[np.searchsorted(first, rows, side="right") - 1]
    before = np.maximum(rows - n, start - 1)  # the window just before the vote's span, or start - 1
    counts = total - np.where(before[:, None] >= 0, total[np.maximum(before, 0)], 0)
    last = np.maximum.accumulate(np.where(onehot > 0, rows[:, None], -1), axis=0)  # latest output of each
    score = counts * (N + 1) + last  # more votes first, then the most recent (last < N + 1)
    return classes[np.argmax(score, axis=1)]
