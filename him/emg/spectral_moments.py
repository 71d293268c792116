"""Features from the moments of a window's power spectrum, computed in the time domain.

Log-variance, Hjorth's parameters and Khushaba's TD-PSD set.

By Parseval's theorem the spectral moments of a window follow from the window itself: the zeroth moment
``m0 = Σ_f P(f)`` is its energy ``Σ x_i²``, and the second and fourth, ``Σ f² P(f)`` and ``Σ f⁴ P(f)``,
are the energies of its first and second derivatives (differences ``Δx_i = x_{i+1} − x_i`` and ``Δ²x_i``,
frequencies in cycles per sample). Each function takes a :class:`him.emg.window_terms.Windows` of one
signal and returns one (n_windows, C) array per feature, all windows and channels at once. ``L`` is the
window's length in samples; a variance is taken about the window's mean and divided by its count
(``np.var``).

Log-variance
    ``LOGVAR = ln max(var(x), 1e-6 µV²)``. The floor (:data:`LOGVAR_FLOOR_UV2`, the variance of 1 nV rms
    noise, three orders below an electrode's own) keeps a flat window finite: ln 1e-6 = −13.8.

Hjorth parameters (B. Hjorth, "EEG analysis based on time domain properties", Electroencephalogr. Clin.
Neurophysiol. 29:306–310, 1970)
    ``ACT = var(x)`` (µV²), ``MOB = sqrt(var(Δx) / var(x))``, ``CPX = MOB(Δx) / MOB(x) =
    sqrt(var(Δ²x) var(x)) / var(Δx)``, derivatives per sample (mobility in cycles per sample × 2π, so
    independent of the sampling rate). MOB is 0 where ``var(x) = 0`` and CPX where ``var(Δx) = 0``.

TD-PSD (R. N. Khushaba, S. Kodagoda, M. Takruri, G. Dissanayake, "Toward improved control of prosthetic
fingers using surface electromyogram (EMG) signals", Expert Syst. Appl. 39:10731–10738, 2012 — the
time-domain moments; R. N. Khushaba, M. Takruri, J. Valls Miro, S. Kodagoda, "Towards limb position
invariant myoelectric pattern recognition using time-dependent spectral features", Neural Networks
55:42–58, 2014, and A. H. Al-Timemy, R. N. Khushaba, G. Bugmann, J. Escudero, "Improving the
performance against force variation of EMG controlled multifunctional upper-limb prostheses for
transradial amputees", IEEE Trans. Neural Syst. Rehabil. Eng. 24(6):650–661, 2016 — the set of six and
its orientation step), as in the authors' published ``getTDPSDfeat``, within each channel:
    1. root-squared moments ``m0 = sqrt(Σ x²)``, ``m2 = sqrt(Σ (Δx)² / (L−1))``,
       ``m4 = sqrt(Σ (Δ²x)² / (L−1))``, each power-transformed ``m ← m^λ / λ`` with λ = 0.1;
    2. six values ``f = ln |·|`` of ``m0``, ``m0 − m2``, ``m0 − m4``, the sparseness
       ``m0 / sqrt(|m0 − m2| |m0 − m4|)``, the irregularity factor ``m2 / sqrt(m0 m4)`` and the
       waveform-length ratio ``Σ |Δx| / Σ |Δ²x|``;
    3. the same six ``g`` of the log-power signal ``ln(x² + ε)`` (ε = 2.2e-16, float64's epsilon, as
       the authors' code), and as features their orientation ``−2 f g / (f² + g²)`` ∈ [−1, 1], the
       cosine similarity of the pair as the paper defines it, meant to lessen the effect of the
       contraction's force on the features.
    A logarithm of 0 (a flat window) is floored at ln 2.2e-308 = −708 so that every value is finite,
    and the orientation of ``f = g = 0`` is 0. Columns: ``M0, M0_M2, M0_M4, SPARS, IRF, WLR``.
"""

from __future__ import annotations

import numpy as np

from him.emg.window_terms import Windows

__all__ = [
    "LOGVAR_FLOOR_UV2",
    "TDPSD_LAMBDA",
    "hjorth",
    "log_variance",
    "tdpsd",
    "tdpsd_descriptors",
]

LOGVAR_FLOOR_UV2 = 1e-6
"""Smallest variance taken by :func:`log_variance`, µV² (1 nV rms)."""
TDPSD_LAMBDA = 0.1
"""Exponent λ of the power transform ``m^λ / λ`` of the TD-PSD moments."""
_TINY = np.finfo(np.float64).tiny
_LOG_EPS = np.finfo(np.float64).eps


def _variance(w: Windows) -> np.ndarray:
    """``var(x)`` of every window (about its mean, divided by ``L``): (n_windows, C)."""
    y = w.centred
    return w.variance(y, 0, w.total(y))


def log_variance(w: Windows) -> tuple[np.ndarray]:
    """``(LOGVAR,)``: ln of each window's variance, floored at :data:`LOGVAR_FLOOR_UV2`; (n_windows, C)."""
    return (np.log(np.maximum(_variance(w), LOGVAR_FLOOR_UV2)),)


def hjorth(w: Windows) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(ACT, MOB, CPX)``, Hjorth's activity, mobility and complexity: each (n_windows, C).

    Needs windows of ≥ 3 samples. The sums of the differences over a window are taken in closed form
    (``Σ Δx = x_last − x_first``), the sums of their squares by :meth:`Windows.total`.
    """
    size = w.size
    var0 = _variance(w)
    var1 = w.variance(w.diff, 1, w.at(w.x, size - 1) - w.at(w.x, 0))
    var2 = w.variance(w.diff2, 2, w.at(w.diff, size - 2) - w.at(w.diff, 0))
    mobility = np.sqrt(np.divide(var1, var0, out=np.zeros_like(var0), where=var0 > 0))
    complexity = np.sqrt(np.divide(var2 * var0, var1 * var1, out=np.zeros_like(var0), where=var1 > 0))
    return var0, mobility, complexity


def _log(v: np.ndarray) -> np.ndarray:
    return np.log(np.maximum(np.abs(v), _TINY))


def tdpsd_descriptors(w: Windows) -> np.ndarray:
    """The six log descriptors ``f`` of step 2 (module docstring) per window: (6, n_windows, C).

    Needs windows of ≥ 3 samples.
    """
    size, lam = w.size, TDPSD_LAMBDA
    d1, d2 = w.diff, w.diff2
    m0 = w.total(w.x * w.x) ** (lam / 2) / lam
    m2 = (w.total(d1 * d1, 1) / (size - 1)) ** (lam / 2) / lam
    m4 = (w.total(d2 * d2, 2) / (size - 1)) ** (lam / 2) / lam
    log_m0, log_m2, log_m4 = _log(m0), _log(m2), _log(m4)
    f2, f3 = _log(m0 - m2), _log(m0 - m4)
    sparseness = log_m0 - 0.5 * (f2 + f3)
    irregularity = log_m2 - 0.5 * (log_m0 + log_m4)
    wl_ratio = _log(w.total(np.abs(d1), 1)) - _log(w.total(np.abs(d2), 2))
    return np.stack([log_m0, f2, f3, sparseness, irregularity, wl_ratio])


def tdpsd(w: Windows) -> tuple[np.ndarray, ...]:
    """``(M0, M0_M2, M0_M4, SPARS, IRF, WLR)``: TD-PSD orientations in [−1, 1], each (n_windows, C).

    Needs windows of ≥ 3 samples.
    """
    x = w.x
    f = tdpsd_descriptors(w)
    g = tdpsd_descriptors(Windows(np.log(x * x + _LOG_EPS), w.starts, w.size))
    num = -2.0 * f * g
    den = f * f + g * g
    return tuple(np.divide(num, den, out=np.zeros_like(num), where=den > 0))
