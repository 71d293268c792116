"""Compiled kernels of the Kinect v1 sensor model's noise (:mod:`him.depth.noise`), compiled with numba by
:func:`him.depth._kernels.load_kernels`.

* :func:`noise_field`: the unit noise correlated over the correlation window, exactly as
  :func:`him.depth.disparity.correlated_noise_int` computes it: integer white deviates from the 16-bit
  draws, their tent sums as exact integers (each row's horizontal tent, :func:`tent_row`, then two
  running ``k``-row sums in float64), scaled once to float32.
* :func:`resample_frame`: the lateral jitter (each output pixel takes the reading at its jittered
  position, borders replicate).
"""

from __future__ import annotations

import numpy as np

__all__ = ["noise_field", "noise_row", "noise_start", "resample_frame", "tent_row"]


def tent_row(white: np.ndarray, k: int, out: np.ndarray) -> None:
    """A row of ``W + 2(k − 1)`` integer white deviates summed under the ``2k − 1``-px tent, exact.

    One serial pass of two running int64 sums: the tent's second difference is that of the deviates
    under the 3-tap ``1, −2, 1`` at 0, k and 2k px, so ``T[u + 1] = T[u] + D[u]`` and ``D[u + 1] =
    D[u] + w[u] − 2 w[u + k] + w[u + 2k]``, from the first tent ``T[0]`` and its step ``D[0]``.

    Args:
        white: (W + 2(k − 1),) int32 deviates (units of ``2^-WHITE_BITS``).
        k: window side.
        out: (W,) float64, receives the tent sums (whole numbers below 2^53: exact).
    """
    w = out.size
    t = np.int64(0)
    for i in range(2 * k - 1):
        t += np.int64(min(i + 1, 2 * k - 1 - i)) * white[i]
    d = np.int64(0)
    for i in range(k):
        d += np.int64(white[k + i]) - np.int64(white[i])
    out[0] = t
    # Slices, so that no index needs a bounds or sign check.
    a, b, c, o = white[: w - 1], white[k : k + w - 1], white[2 * k : 2 * k + w - 1], out[1:]
    for u in range(w - 1):
        t += d
        d += (np.int64(a[u]) + np.int64(c[u])) - 2 * np.int64(b[u])
        o[u] = t


def noise_start(gauss: np.ndarray, bits: np.ndarray, k: int, whites: np.ndarray, tents: np.ndarray) -> None:
    """The first ``2e`` rows of white deviates (e = k − 1) into the rings of :func:`noise_row`.

    Args:
        gauss: (65536,) int32 deviates; bits: the uint16 draws (row-major, (H + 2e) × (W + 2e) of them).
        k: window side.
        whites: (e + 1, W + 2e) int32 ring of white rows; tents: (2k + 3, W) 8-byte scratch, used as
            float64: rings of the rows' tents and of their k-row sums, the two running sums and the row's
            tent. Both are initialised here.
    """
    w = tents.shape[1]
    e = k - 1
    ww = w + 2 * e
    nw = whites.shape[0]
    sums = tents.view(np.float64)
    hs, bs, s1, s2, row = sums[:k], sums[k : 2 * k], sums[2 * k], sums[2 * k + 1], sums[2 * k + 2]
    sums[:] = 0.0
    for j in range(2 * e):
        wr, draws = whites[j % nw], bits[j * ww : (j + 1) * ww]
        for i in range(ww):
            wr[i] = gauss[draws[i]]
        tent_row(wr, k, row)
        hj = hs[j % k]
        for u in range(w):  # the row entering the first sum and the one leaving it (0 while filling)
            s1[u] += row[u] - hj[u]
            hj[u] = row[u]
        if j >= k - 1:
            bj = bs[(j - k + 1) % k]
            for u in range(w):
                s2[u] += s1[u] - bj[u]
                bj[u] = s1[u]


def noise_row(
    gauss: np.ndarray,
    bits: np.ndarray,
    k: int,
    t: int,
    scales: tuple[np.float64, np.float32, np.float32],
    whites: np.ndarray,
    tents: np.ndarray,
    f: np.ndarray,
) -> None:
    """Row ``t`` of the unit noise correlated over the window, after :func:`noise_start` and rows
    ``0 … t − 1`` (white row ``t + 2e`` enters the rings).

    With ``scales = (c, c_own, unit)`` the row is ``float32(tent · c) + c_own · float32(deviate) · unit``.

    Args:
        gauss, bits, k, whites, tents: as :func:`noise_start`.
        t: the field row.
        f: (W,) float32, receives the row.
    """
    w = f.size
    e = k - 1
    ww = w + 2 * e
    nw = whites.shape[0]
    c_tent, c_own, unit = scales
    sums = tents.view(np.float64)
    hs, bs, s1, s2, row = sums[:k], sums[k : 2 * k], sums[2 * k], sums[2 * k + 1], sums[2 * k + 2]
    j = t + 2 * e
    wr, draws = whites[j % nw], bits[j * ww : (j + 1) * ww]
    for i in range(ww):
        wr[i] = gauss[draws[i]]
    tent_row(wr, k, row)
    hj, bj, own = hs[j % k], bs[(j - k + 1) % k], whites[(t + e) % nw][e : e + w]
    for u in range(w):
        x = s1[u] + (row[u] - hj[u])
        hj[u] = row[u]
        s1[u] = x
        y = s2[u] + (x - bj[u])
        bj[u] = x
        s2[u] = y
        f[u] = np.float32(y * c_tent) + c_own * (np.float32(own[u]) * unit)


def noise_field(
    gauss: np.ndarray,
    bits: np.ndarray,
    k: int,
    scales: tuple[np.float64, np.float32, np.float32],
    whites: np.ndarray,
    tents: np.ndarray,
    field: np.ndarray,
) -> None:
    """The unit noise correlated over the window, as :func:`him.depth.disparity.correlated_noise_int`:
    :func:`noise_start`, then :func:`noise_row` down the frame.

    The white deviates ``gauss[bits]`` of (H + 2e) × (W + 2e) pixels (e = k − 1), row by row: each row's
    horizontal tent (:func:`tent_row`), then two running ``k``-row sums give the tent sums of field row
    ``j − 2e``. The sums are whole numbers below 2^53 held in float64, so they are exact whatever the
    order of the additions (the numpy path's int64 sums, to the last bit).

    Args:
        gauss, bits, k, scales, whites, tents: as :func:`noise_start` and :func:`noise_row`.
        field: (H, W) float32, filled.
    """
    noise_start(gauss, bits, k, whites, tents)
    for t in range(field.shape[0]):
        noise_row(gauss, bits, k, t, scales, whites, tents, field[t])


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
