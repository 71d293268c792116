"""The statistics :mod:`bench_realism` prints, as pure functions of recordings and depth frames.

* sEMG: :func:`to_device` brings a signal to the real armband (:data:`DEVICE_CHANNELS` channels at
  :data:`DEVICE_FS`), :func:`emg_stats` measures a set of recordings (correlation between channels,
  median frequency, kurtosis, RMS during activity against rest) into an :class:`EmgStats`.
* Depth: :func:`depth_stats` measures one Kinect frame (plane residual, equal neighbours, mask
  raggedness, holes, projector shadow) on the :data:`DEPTH_CROP_PX` crop around the hand.

``bench_realism.py``'s docstring defines each statistic.
"""

from __future__ import annotations

from collections.abc import Iterable
from fractions import Fraction
from typing import NamedTuple

import numpy as np
from scipy import signal, stats

__all__ = [
    "DEPTH_CROP_PX",
    "DEVICE_CHANNELS",
    "DEVICE_FS",
    "HAND_DEPTH_MM",
    "KINECT_FB_PX_M",
    "EmgStats",
    "depth_stats",
    "emg_stats",
    "mask_to",
    "median_frequency",
    "to_device",
    "true_runs",
]

DEVICE_FS = 200.0
"""Rate of the real armband, Hz."""
DEVICE_CHANNELS = 8
"""Channels of the real armband."""


class EmgStats(NamedTuple):
    """sEMG statistics of a set of recordings (defined in ``bench_realism.py``'s docstring)."""

    adjacent: float
    opposite: float
    adjacent_iqr: tuple[float, float]
    opposite_iqr: tuple[float, float]
    mdf_device_hz: float
    mdf_native_hz: float | None
    kurtosis: float
    active_rest_ratio: float
    n_recordings: int
    n_channels: int
    fs: float


def to_device(
    x: np.ndarray, fs: float, n_channels: int = DEVICE_CHANNELS, fs_out: float = DEVICE_FS
) -> np.ndarray:
    """Every ``C / n_channels``-th channel of ``x`` ((n, C) float), resampled from ``fs`` to ``fs_out``."""
    step = x.shape[1] // n_channels
    if step < 1 or x.shape[1] % n_channels:
        raise ValueError(f"{x.shape[1]} channels cannot be thinned to {n_channels}")
    y = x[:, ::step].astype(np.float64)
    if fs == fs_out:
        return y
    r = Fraction(fs_out / fs).limit_denominator(1000)
    return signal.resample_poly(y, r.numerator, r.denominator, axis=0)


def mask_to(mask: np.ndarray, fs: float, n_out: int, fs_out: float) -> np.ndarray:
    """The (n,) ``mask`` at ``fs`` Hz at the ``n_out`` instants of ``fs_out`` Hz (the sample at or before)."""
    idx = np.minimum((np.arange(n_out) * (fs / fs_out)).astype(np.int64), mask.size - 1)
    return mask[idx]


def true_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """The ``(start, stop)`` index of every run of True in the (n,) ``mask``, stop exclusive."""
    d = np.diff(np.r_[0, mask.astype(np.int8), 0])
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


def median_frequency(x: np.ndarray, fs: float) -> np.ndarray:
    """The (C,) median frequency (Hz, Welch) of each channel of the (n, C) signal ``x`` at ``fs`` Hz."""
    f, p = signal.welch(x, fs=fs, nperseg=min(256 if fs <= 500 else 1024, x.shape[0]), axis=0)
    c = np.cumsum(p, axis=0)
    return f[np.argmax(c >= c[-1] / 2, axis=0)]


def emg_stats(
    signals: Iterable[tuple[np.ndarray, np.ndarray, float]], native_fs: float | None = None
) -> EmgStats:
    """Statistics of ``(x, active, fs)`` recordings: (n, C) signal, (n,) bool active mask, rate in Hz.

    The ring's channels are in order around the forearm; opposite means ``C / 2`` apart.
    """
    adj, opp, mdf, kurt, ratio = [], [], [], [], []
    n_rec, n_c, fs_seen = 0, 0, 0.0
    for x, active, fs in signals:
        n_rec, n_c, fs_seen = n_rec + 1, x.shape[1], fs
        c = np.corrcoef(x[active].T)
        adj += [c[i, (i + 1) % n_c] for i in range(n_c)]
        opp += [c[i, i + n_c // 2] for i in range(n_c // 2)]
        for a, b in true_runs(active):
            seg = x[a:b]
            if seg.shape[0] >= round(0.5 * fs):  # half a second at least
                mdf.append(np.median(median_frequency(seg, fs)))
                kurt.append(np.median(stats.kurtosis(seg, axis=0)))
        rest = x[~active]
        ratio.append(np.median(np.sqrt(np.mean(x[active] ** 2, axis=0) / np.mean(rest**2, axis=0))))
    q = lambda v: (float(np.percentile(v, 25)), float(np.percentile(v, 75)))  # noqa: E731
    return EmgStats(
        float(np.median(adj)),
        float(np.median(opp)),
        q(adj),
        q(opp),
        float(np.median(mdf)),
        native_fs,
        float(np.median(kurt)),
        float(np.median(ratio)),
        n_rec,
        n_c,
        fs_seen,
    )


DEPTH_CROP_PX = 72
"""Side of the tight square crop around the hand, for real and synthetic frames alike (px)."""
HAND_DEPTH_MM = 120.0
"""The hand mask: readings within this distance of the nearest reading (mm)."""
KINECT_FB_PX_M = 580.0 * 0.075
"""f·b of the Kinect v1 (px·m): the parallax of the projector shadow is f·b (1/z_near − 1/z_far)."""


def _hand_mask(d: np.ndarray) -> np.ndarray | None:
    from scipy import ndimage

    valid = d > 0
    if valid.sum() < 200:
        return None
    near = np.percentile(d[valid], 2)
    mask = valid & (d < near + HAND_DEPTH_MM)
    lab, n = ndimage.label(mask)
    if n == 0:
        return None
    sizes = ndimage.sum(mask, lab, range(1, n + 1))
    return lab == 1 + int(np.argmax(sizes))


def _tight(d: np.ndarray) -> np.ndarray | None:
    """The :data:`DEPTH_CROP_PX` square around the hand mask's centroid (None if it does not fit)."""
    mask = _hand_mask(d)
    if mask is None:
        return None
    rows, cols = np.nonzero(mask)
    s = DEPTH_CROP_PX
    if min(d.shape) < s:
        return None
    r0 = int(np.clip(round(rows.mean()) - s // 2, 0, d.shape[0] - s))
    c0 = int(np.clip(round(cols.mean()) - s // 2, 0, d.shape[1] - s))
    return d[r0 : r0 + s, c0 : c0 + s]


def depth_stats(d: np.ndarray) -> dict[str, float] | None:
    """The statistics of one (H, W) uint16 mm frame (see ``bench_realism.py``), or None without a hand."""
    from scipy import ndimage

    crop = _tight(d)
    mask = None if crop is None else _hand_mask(crop)
    whole = _hand_mask(d)
    if mask is None or whole is None or mask.sum() < 100:
        return None
    z = crop.astype(np.float64)
    k3 = np.ones((3, 3))
    full = ndimage.correlate(mask.astype(float), k3, mode="constant") == 9
    xs = np.array([[-1, 0, 1]] * 3, float)
    s0 = ndimage.correlate(z, k3, mode="constant")
    s2 = ndimage.correlate(z * z, k3, mode="constant")
    sx = ndimage.correlate(z, xs, mode="constant")
    sy = ndimage.correlate(z, xs.T, mode="constant")
    ssr = s2 - s0 * s0 / 9 - sx * sx / 6 - sy * sy / 6
    resid = np.sqrt(np.maximum(ssr[full], 0) / 6)
    nb = ndimage.correlate(mask.astype(float), np.array([[0, 1, 0], [1, 0, 1], [0, 1, 0]]), mode="constant")
    interior = mask & (nb == 4)
    eq = np.ones_like(mask)
    for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        eq &= z == np.roll(z, (dr, dc), axis=(0, 1))
    majority = ndimage.correlate(mask.astype(float), k3, mode="constant") >= 5
    boundary = mask & ~ndimage.binary_erosion(mask)
    sil = ndimage.binary_fill_holes(mask)
    holes = sil & (crop == 0)
    shadow = {"left": [], "right": []}
    pred, behind = [], []
    # The shadow on the whole frame: a tight crop cuts it off.
    z_hand = float(np.median(d[whole]))
    for r in np.flatnonzero(whole.any(axis=1)):
        cols = np.flatnonzero(whole[r])
        for side, start, step in (("left", cols[0] - 1, -1), ("right", cols[-1] + 1, 1)):
            c, n = start, 0
            while 0 <= c < d.shape[1] and d[r, c] == 0:
                c, n = c + step, n + 1
            if 0 <= c < d.shape[1] and d[r, c] > z_hand + HAND_DEPTH_MM:
                shadow[side].append(n)
                zb = float(d[r, c])
                behind.append(zb - z_hand)
                if n > 0:
                    pred.append((side, KINECT_FB_PX_M * (1e3 / z_hand - 1e3 / zb)))
    mean = {k: float(np.mean(v)) if v else 0.0 for k, v in shadow.items()}
    side = "right" if mean["right"] > mean["left"] else "left"
    runs = [n for n in shadow[side] if n > 0]
    return {
        "resid_mm": float(np.median(resid)) if resid.size else float("nan"),
        "equal4": float(np.mean(eq[interior])) if interior.any() else float("nan"),
        "ragged": float(np.sum(majority != mask) / max(boundary.sum(), 1)),
        "holes": float(holes.sum() / sil.sum()),
        "shadow_right": 1.0 if side == "right" else 0.0,
        "shadow_px": float(np.median(runs)) if runs else 0.0,
        "shadow_pred_px": float(np.median([p for k, p in pred if k == side])) if runs else float("nan"),
        "behind_m": float(np.median(behind)) / 1e3 if behind else float("nan"),
        "z_hand_m": z_hand / 1e3,
    }
