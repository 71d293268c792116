"""Autoregressive coefficients of sEMG windows (Yule–Walker, Levinson–Durbin), vectorised.

Each channel of a window is modelled as an autoregressive process of order ``p``,
``x_t = Σ_{k=1..p} a_k x_{t−k} + e_t`` (predictor sign convention: a white-noise window has all
``a_k ≈ 0``), and ``AR1 … ARp`` are its coefficients ``a_1 … a_p``. AR coefficients as sEMG features
go back to D. Graupe and W. K. Cline, "Functional separation of EMG signals via ARMA identification
methods for prosthesis control purposes", IEEE Trans. Syst. Man Cybern. 5(2):252–259, 1975; the
4th-order set beside Hudgins' time-domain features is the one of L. J. Hargrove, K. Englehart and
B. Hudgins, "A comparison of surface and intramuscular myoelectric signal classification", IEEE Trans.
Biomed. Eng. 54(5):847–853, 2007.

The estimate is Yule–Walker's (the autocorrelation method): the window's mean is removed, the biased
autocovariances ``r_k = Σ_{i=0..L−1−k} (x_i − x̄)(x_{i+k} − x̄)``, k = 0 … p, are formed from lagged
window sums (:class:`him.emg.window_terms.Windows`, O(n · C · p) whatever the window overlap, no loop
over windows), and the Toeplitz normal equations ``Σ_j a_j r_{|k−j|} = r_k`` are solved by the
Levinson–Durbin recursion over all windows and channels at once. Biased autocovariances make the
model stable (every reflection coefficient within [−1, 1]); Burg's method, which would need a
recursion over the samples of every window, is not used. Where the prediction error falls below 1e-12
of ``r_0`` the recursion stops and the window keeps the coefficients of that order, the higher ones 0:
a constant window has all coefficients 0.
"""

from __future__ import annotations

import numpy as np

from him.emg.window_terms import Windows

__all__ = ["AR_ORDER", "ar_coefficients", "autocovariances", "levinson_durbin"]

AR_ORDER = 4
"""Order of the ``ar4`` feature set."""
_REL_TOL = 1e-12
"""The recursion stops where its prediction error falls below this fraction of ``r_0``."""


def autocovariances(w: Windows, order: int) -> np.ndarray:
    """Biased autocovariances about the window mean, lags 0 … ``order``: (order + 1, n_windows, C).

    With ``y`` the signal about its centre (:attr:`Windows.centred`), ``S`` a window's sum and
    ``μ = S / L``, lag ``k`` is ``Σ y_i y_{i+k} − μ (A_k + B_k) + (L − k) μ²``, where ``A_k`` and
    ``B_k`` are the window's sums without its last and first ``k`` samples.
    """
    y, size = w.centred, w.size
    total = w.total(y)
    mean = total / size
    head = np.zeros_like(total)
    tail = np.zeros_like(total)
    out = np.empty((order + 1, *total.shape))
    for k in range(order + 1):
        if k:
            head += w.at(y, k - 1)
            tail += w.at(y, size - k)
        lagged = w.total(y * y if k == 0 else y[:-k] * y[k:], k)
        out[k] = lagged - mean * ((total - tail) + (total - head)) + (size - k) * mean * mean
    return out


def levinson_durbin(r: np.ndarray) -> np.ndarray:
    """Solve the Yule–Walker equations for autocovariances ``r`` (p + 1, …): coefficients (p, …).

    Vectorised over the trailing axes. ``a`` (predictor convention) satisfies
    ``Σ_{j=1..p} a_j r_{|k−j|} = r_k`` for k = 1 … p; see the module docstring for a vanishing
    prediction error.
    """
    order = r.shape[0] - 1
    a = np.zeros((order, *r.shape[1:]))
    err = r[0].astype(np.float64, copy=True)
    tol = _REL_TOL * np.maximum(r[0], 0.0)
    for m in range(1, order + 1):
        acc = r[m] - np.einsum("j...,j...->...", a[: m - 1], r[m - 1 : 0 : -1])
        k = np.divide(acc, err, out=np.zeros_like(err), where=err > tol)
        np.clip(k, -1.0, 1.0, out=k)
        prev = a[: m - 1].copy()
        a[: m - 1] = prev - k * prev[::-1]
        a[m - 1] = k
        err = err * (1.0 - k * k)
    return a


def ar_coefficients(w: Windows, order: int = AR_ORDER) -> tuple[np.ndarray, ...]:
    """``(AR1, …, AR<order>)``: Yule–Walker coefficients of every window, each (n_windows, C).

    Needs windows of ≥ ``order + 1`` samples.
    """
    return tuple(levinson_durbin(autocovariances(w, order)))
