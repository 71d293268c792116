"""The experiment's window mode: a decision per sliding window, and the causal majority vote.

Windows. Every trial is cut into the windows of :func:`him.recognition.features.window_matrix`
(``window_s`` long, one every ``step_s`` from the trial's first sample, a trailing partial window
dropped); each window is one decision, labelled with its trial's motion. The folds of every protocol are
folds of *trials*: all windows of a trial are on the same side, so no test window overlaps a training
window, and the grid search inside a training fold takes the trial of each window as its group
(:func:`him.classify.search_folds`).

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

__all__ = ["causal_vote", "check_windows_fit", "window_size"]


def window_size(fs: float, window_s: float) -> int:
    """Samples in one window, ``round(window_s · fs)`` (as :func:`him.recognition.features.window_matrix`)."""
    return int(window_s * fs + 0.5)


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
