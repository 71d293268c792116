"""Compiled kernels of the Kinect v1 sensor model's noise (:mod:`him.depth.noise`), compiled with numba by
:func:`him.depth._kernels.load_kernels`.

* :func:`noise_field`: the unit noise correlated over the correlation window, exactly as
  :func:`him.depth.disparity.correlated_noise_int` computes it: integer white deviates from the 16-bit
  draws, their tent sums in int64 (each row's horizontal tent, :func:`tent_row`, then two running
  ``k``-row sums), scaled once to float32.
* :func:`resample_frame`: the lateral jitter (each output pixel takes the reading at its jittered
  position, borders replicate).
"""

from __future__ import annotations

import numpy as np

__all__ = ["noise_field", "resample_frame", "tent_row"]


def tent_row(white: np.ndarray, k: int, box: np.ndarray, out: np.ndarray) -> None:
    """A row of ``W + 2(k − 1)`` integer white deviates summed under the ``2k − 1``-px tent: ``out`` (W,)
    int64, exact (two running ``k``-px box sums).

    ``box``: (W + k − 1,) int64 scratch.
    """
    s = np.int64(0)
    for i in range(k):
        s += white[i]
    box[0] = s
    for u in range(1, box.size):
        s += white[u + k - 1] - white[u - 1]
        box[u] = s
    s = np.int64(0)
    for i in range(k):
        s += box[i]
    out[0] = s
    for u in range(1, out.size):
        s += box[u + k - 1] - box[u - 1]
        out[u] = s


def noise_field(
    gauss: np.ndarray,
    bits: np.ndarray,
    k: int,
    scales: tuple[np.float64, np.float32, np.float32],
    whites: np.ndarray,
    tents: np.ndarray,
    work: np.ndarray,
    field: np.ndarray,
) -> None:
    """The unit noise correlated over the window, as :func:`him.depth.disparity.correlated_noise_int`.

    The white deviates ``gauss[bits]`` of (H + 2e) × (W + 2e) pixels (e = k − 1), row by row: each row's
    horizontal tent (:func:`tent_row`), then two running ``k``-row sums (exact integers) give the tent
    sums of field row ``j − 2e``; with ``scales = (c, c_own, unit)`` the field is
    ``float32(tent · c) + c_own · float32(deviate) · unit``.

    Args:
        gauss: (65536,) int32 deviates; bits: the uint16 draws (row-major, the first (H + 2e)(W + 2e)).
        whites: (e + 1, W + 2e) int32 ring of white rows; tents: (2k + 2, W) int64 rings of the rows'
            tents and of their k-row sums, then the two running sums; work: (W + k − 1,) int64.
        field: (H, W) float32, filled.
    """
    h, w = field.shape
    e = k - 1
    ww = w + 2 * e
    nw = whites.shape[0]
    c_tent, c_own, unit = scales
    hs, bs, s1, s2 = tents[:k], tents[k : 2 * k], tents[2 * k], tents[2 * k + 1]
    tents[:] = 0
    for j in range(h + 2 * e):
        wr = whites[j % nw]
        for i in range(ww):
            wr[i] = gauss[bits[j * ww + i]]
        hj = hs[j % k]
        for u in range(w):  # the row leaving the first k-row sum (0 while filling)
            s1[u] -= hj[u]
        tent_row(wr, k, work, hj)
        for u in range(w):
            s1[u] += hj[u]
        if j < k - 1:
            continue
        bj = bs[(j - k + 1) % k]
        for u in range(w):
            s2[u] += s1[u] - bj[u]
            bj[u] = s1[u]
        t = j - 2 * e
        if t < 0:
            continue
        own, f = whites[(t + e) % nw], field[t]
        for u in range(w):
            f[u] = np.float32(np.float64(s2[u]) * c_tent) + c_own * (np.float32(own[u + e]) * unit)


def resample_frame(
    reading: np.ndarray,
    bits: np.ndarray,
    offsets: np.ndarray,
    dv: np.ndarray,
    du: np.ndarray,
    r: int,
    out: np.ndarray,
) -> None:
    """Lateral jitter: each output pixel takes the reading at its jittered position (borders replicate).

    Args:
        reading: (H, W) float32 C-contiguous readings before the jitter.
        bits: (H·W,) uint16 random draws, one per pixel in row-major order.
        offsets: (65536,) int32 ``dv·W + du`` of each draw, for pixels far enough from the border.
        dv, du: (65536,) int8 row and column offsets of each draw, for the others (clamped).
        r: the largest offset, ``max(|dv|, |du|)``.
        out: (H, W) uint16 or float32, receives the jittered readings.
    """
    h, w = reading.shape
    flat = reading.ravel()
    for v in range(h):
        row = v * w
        if r <= v < h - r and w > 2 * r:
            for u in range(r):
                b = bits[row + u]
                out[v, u] = reading[v + dv[b], min(max(u + du[b], 0), w - 1)]
            for u in range(r, w - r):
                out[v, u] = flat[row + u + offsets[bits[row + u]]]
            for u in range(w - r, w):
                b = bits[row + u]
                out[v, u] = reading[v + dv[b], min(max(u + du[b], 0), w - 1)]
        else:
            for u in range(w):
                b = bits[row + u]
                out[v, u] = reading[min(max(v + dv[b], 0), h - 1), min(max(u + du[b], 0), w - 1)]
