"""Every k-th window of each trial: the windows a window-mode fit takes with ``Recognizer(train_stride=k)``
(and the experiment's (C, γ) search, :func:`him.evaluation.windows.search_windows`).

The windows of a trial overlap (0.2 s windows every 0.05 s share three quarters of their samples), so
a window is nearly a copy of its neighbours; an SVM's fit costs about the square of its windows. Taking
every k-th window of each trial, from its first, keeps every trial (at least one window each) and, with
``k = window_s / step_s``, all of its signal in windows that just do not overlap.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from him.emg.features import window_starts
from him.errors import InvalidInputError

if TYPE_CHECKING:
    from him.recognition.trials import TrialData

__all__ = [
    "AUTO_MAX_WINDOWS",
    "auto_train_stride",
    "check_train_stride",
    "every_kth_window",
    "is_stride",
    "kept_windows",
    "window_counts",
]


def is_stride(value: object) -> bool:
    """Whether ``value`` is an integer >= 1 (not a bool)."""
    return not isinstance(value, bool) and isinstance(value, int | np.integer) and value >= 1


def every_kth_window(stream: npt.ArrayLike, stride: int) -> np.ndarray:
    """Every ``stride``-th window of each stream (trial), from its first.

    Args:
        stream: (N,) trial of each window; the windows of one trial are contiguous.
        stride: an integer >= 1.

    Returns:
        (M,) increasing int indices into ``stream``; every trial keeps ``ceil(n_windows / stride)``
        windows (at least one).

    Raises:
        InvalidInputError: ``stream`` not 1-D, or ``stride`` not an integer >= 1.
    """
    if not is_stride(stride):
        raise InvalidInputError(f"stride must be an integer >= 1, got {stride!r}")
    s = np.asarray(stream)
    if s.ndim != 1:
        raise InvalidInputError(f"stream must be an (N,) array, got shape {s.shape}")
    rows = np.arange(s.size)
    first = np.flatnonzero(np.r_[True, s[1:] != s[:-1]]) if s.size else rows
    start = first[np.searchsorted(first, rows, side="right") - 1]
    return np.flatnonzero((rows - start) % int(stride) == 0)


def check_train_stride(stride: object, mode: str) -> int:
    """Check ``Recognizer.train_stride``: an integer >= 1, and 1 unless ``mode`` is ``"window"``.

    Raises:
        InvalidInputError: naming the value and what is allowed.
    """
    if not is_stride(stride):
        raise InvalidInputError(
            f"train_stride must be an integer >= 1 (every k-th window of a trial; 1: every window), "
            f"got {stride!r}"
        )
    if stride != 1 and mode != "window":
        raise InvalidInputError(
            f"train_stride={stride!r} subsamples the training windows; it needs mode='window' "
            f"(--mode window), got mode={mode!r}"
        )
    return int(stride)


AUTO_MAX_WINDOWS = 20_000
"""The training windows ``him train --train-stride auto`` keeps at most: an ADAG-SVM on the paper's six
features of eight real Myo channels fits about 20 000 windows in 12–21 s, 39 000 in about 75 s."""


def window_counts(trials: Sequence[TrialData], window_s: float, step_s: float) -> np.ndarray:
    """(n_trials,) int64: the windows of each trial (:func:`him.emg.features.window_starts`); a trial
    shorter than one window counts none (``fit`` refuses it, naming it)."""
    counts = np.zeros(len(trials), dtype=np.int64)
    for i, t in enumerate(trials):
        try:
            counts[i] = len(window_starts(int(np.shape(t.emg_uV)[0]), t.fs, window_s, step_s))
        except InvalidInputError:
            pass
    return counts


def kept_windows(counts: npt.ArrayLike, stride: int) -> int:
    """The windows :func:`every_kth_window` keeps of trials of ``counts`` windows."""
    return int(-(-np.asarray(counts, dtype=np.int64) // int(stride)).sum())


def auto_train_stride(counts: npt.ArrayLike, max_windows: int = AUTO_MAX_WINDOWS) -> int:
    """The smallest stride that keeps at most ``max_windows`` of trials of ``counts`` windows (1 when
    every window fits; at most the longest trial's windows, which keeps one window a trial)."""
    n = np.asarray(counts, dtype=np.int64)
    stride = 1
    while kept_windows(n, stride) > max_windows and stride < int(n.max(initial=1)):
        stride += 1
    return stride
