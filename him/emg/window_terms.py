"""Sums over sliding windows of a signal and of its first and second differences.

:class:`Windows` holds one (n, C) float64 signal and the windows of equal length cut from it; it sums any
per-sample term over every window at once with :func:`him.emg.feature_sums.window_sums`, whose windows
hold their own samples only (no running sum over the whole signal), in O(n · C) whatever the overlap.
The feature sets of :mod:`him.emg.spectral_moments` and :mod:`him.emg.autoregressive` are built on it; a
whole segment is one window that starts at 0 and spans all its samples.

Sums of squares about a per-channel *centre* (:attr:`Windows.centre`) keep the variance of a window
exact when the signal rides on a large offset: a window's variance is ``Σy²/L − (Σy/L)²`` with
``y = x − centre``, and the centre, the median of about 4 096 evenly spaced samples of each channel, lies
within the signal's range whatever its offset, and is not moved by a few spikes.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from him.emg.feature_sums import window_sums

__all__ = ["Windows"]

_CENTRE_SAMPLES = 4096
"""About this many evenly spaced samples per channel give the centre of :class:`Windows`."""


class Windows:
    """Windows of ``size`` samples starting at ``starts`` in one (n, C) float64 signal ``x``.

    Args:
        x: (n, C) float64 signal.
        starts: (n_windows,) int64 first sample of each window, every ``start + size ≤ n``.
        size: samples per window, ≥ 1.
    """

    def __init__(self, x: np.ndarray, starts: np.ndarray, size: int) -> None:
        self.x = x
        self.starts = starts
        self.size = size
        self._whole = starts.size == 1 and int(starts[0]) == 0 and size == x.shape[0]

    @classmethod
    def whole(cls, x: np.ndarray) -> Windows:
        """The one window that is the whole of ``x``."""
        return cls(x, np.zeros(1, dtype=np.int64), x.shape[0])

    @cached_property
    def diff(self) -> np.ndarray:
        """First difference ``x_{i+1} − x_i``: (n − 1, C)."""
        return self.x[1:] - self.x[:-1]

    @cached_property
    def diff2(self) -> np.ndarray:
        """Second difference ``x_{i+2} − 2 x_{i+1} + x_i``: (n − 2, C)."""
        d = self.diff
        return d[1:] - d[:-1]

    @cached_property
    def centre(self) -> np.ndarray:
        """Per-channel median of about 4 096 evenly spaced samples: (C,)."""
        step = max(1, self.x.shape[0] // _CENTRE_SAMPLES)
        return np.median(self.x[::step], axis=0)

    @cached_property
    def centred(self) -> np.ndarray:
        """``x − centre``: (n, C)."""
        return self.x - self.centre

    def total(self, term: np.ndarray, lag: int = 0) -> np.ndarray:
        """Sum of ``term`` over each window: (n_windows, C).

        ``term`` is (n − lag, C), one value per pair (``lag = 1``) or triple (``lag = 2``) of samples
        starting at its row, or per product of samples ``lag`` apart; a window sums the ``size − lag``
        rows whose samples all lie inside it. The one window of :meth:`whole` is a plain column sum.
        """
        if self._whole:
            return term.sum(axis=0, dtype=np.float64)[None]
        return window_sums(term, self.starts, self.size - lag).astype(np.float64, copy=False)

    def at(self, a: np.ndarray, offset: int) -> np.ndarray:
        """Row ``start + offset`` of ``a`` for every window: (n_windows, C)."""
        return a[self.starts + offset]

    def variance(self, a: np.ndarray, lag: int, total: np.ndarray) -> np.ndarray:
        """Variance about the window mean (divided by the count) of a term ``a`` (n − lag, C).

        ``total`` is the window sum of ``a`` (n_windows, C), given by the caller who may know it in
        closed form; rounding below 0 is clipped to 0.
        """
        n = self.size - lag
        mean = total / n
        return np.maximum(self.total(a * a, lag) / n - mean * mean, 0.0)
