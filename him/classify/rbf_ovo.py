"""The one-vs-one decision values of a fitted RBF ``SVC`` for a few rows, without scikit-learn's checks.

``SVC.decision_function`` spends most of a one-row call validating its input (about 0.5 ms here, for a
16-channel window's feature vector); a stream asks for one row every few milliseconds. For pair
``(i, j)``, ``i < j``, libsvm's value is

    d_ij(x) = Σ_{s ∈ SV_i} α_{j−1,s} K(x, s) + Σ_{s ∈ SV_j} α_{i,s} K(x, s) + b_ij,
    K(x, s) = exp(−γ ‖x − s‖²),

with ``α = dual_coef_``, ``b = intercept_`` (scikit-learn's layout for k ≥ 3 classes). Here the pairs'
coefficients sit in one (pairs × support vectors) matrix, so a row costs one kernel row and one
matrix-vector product.

The values agree with libsvm's to rounding, not bit for bit, and only a value's sign reaches a decision
graph. :func:`ovo_decision` therefore also bounds each value's rounding error (a few units in the last
place of every kernel term, scaled by the squared norms the distance is formed from, with a safety
factor of about 10⁵) and returns None when a value lies within its bound of zero; the caller then asks
the ``SVC`` itself. Labels are the same as ``SVC.decision_function`` gives.
"""

from __future__ import annotations

import weakref
from typing import NamedTuple

import numpy as np
from sklearn.svm import SVC

__all__ = ["MAX_ROWS", "ovo_decision"]

MAX_ROWS = 8
"""More rows go through ``SVC.decision_function``, whose checks then cost little per row."""

_REL_TOL = 1e-10  # ≈ 5·10⁵ units in the last place of float64


class _Layout(NamedTuple):
    sv: np.ndarray  # (S, D) the SVC's support vectors (the same object, to notice a refit)
    sv_sq: np.ndarray  # (S,) their squared norms
    coef: np.ndarray  # (P, S) each pair's coefficients over all support vectors (zero elsewhere)
    abs_coef: np.ndarray  # (P, S) |coef|
    intercept: np.ndarray  # (P,)
    gamma: float


_LAYOUTS: weakref.WeakKeyDictionary[SVC, _Layout] = weakref.WeakKeyDictionary()


def _layout(svc: SVC) -> _Layout | None:
    """The pair matrix of a fitted multi-class RBF ``svc``, built once per fit; None if not applicable."""
    sv = getattr(svc, "support_vectors_", None)
    entry = _LAYOUTS.get(svc)
    if entry is not None and entry.sv is sv:
        return entry
    gamma = getattr(svc, "_gamma", None)
    if (
        svc.kernel != "rbf"
        or not isinstance(sv, np.ndarray)
        or sv.dtype != np.float64
        or len(svc.classes_) < 3
        or not isinstance(gamma, float | np.floating)
    ):
        return None
    k, n_sv = len(svc.classes_), sv.shape[0]
    start = np.concatenate([[0], np.cumsum(svc.n_support_)])
    alpha = svc.dual_coef_  # (k − 1, S)
    coef = np.zeros((k * (k - 1) // 2, n_sv))
    p = 0
    for i in range(k):
        for j in range(i + 1, k):
            si, sj = slice(start[i], start[i + 1]), slice(start[j], start[j + 1])
            coef[p, si] = alpha[j - 1, si]
            coef[p, sj] = alpha[i, sj]
            p += 1
    entry = _Layout(
        sv, np.einsum("sd,sd->s", sv, sv), coef, np.abs(coef), np.asarray(svc.intercept_, float), float(gamma)
    )
    _LAYOUTS[svc] = entry
    return entry


def ovo_decision(svc: SVC, X: np.ndarray) -> np.ndarray | None:
    """(n, k(k−1)/2) libsvm one-vs-one decision values of ``X`` (n ≤ :data:`MAX_ROWS` finite float64
    rows of the fitted ``svc``'s feature count), or None: another kernel, two classes, other rows, or a
    value too close to zero for its sign to be certain (the caller then asks ``svc``)."""
    if not (isinstance(X, np.ndarray) and X.ndim == 2 and X.dtype == np.float64 and 0 < len(X) <= MAX_ROWS):
        return None
    lay = _layout(svc)
    if lay is None or X.shape[1] != lay.sv.shape[1] or not np.isfinite(X).all():
        return None
    x_sq = np.einsum("nd,nd->n", X, X)[:, None]
    scale = lay.gamma * (x_sq + lay.sv_sq)  # (n, S): the size of the terms the exponent is formed from
    kernel = np.exp(-lay.gamma * np.maximum(x_sq + lay.sv_sq - 2.0 * (X @ lay.sv.T), 0.0))
    d = kernel @ lay.coef.T + lay.intercept
    bound = _REL_TOL * ((kernel * (1.0 + scale)) @ lay.abs_coef.T + np.abs(lay.intercept))
    if (np.abs(d) <= bound).any():
        return None
    return d
