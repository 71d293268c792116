"""Compiled loops of the sEMG synthesiser (:mod:`him.emg.synth`), with its numpy arithmetic to the last bit.

The generator's per-sample work is a few recursions and element-wise products over (24 + 16) rows of
a block; as numpy and scipy calls each is a pass over memory and a temporary of its own. Here they are
three loops over a block, compiled with numba (single-threaded, ``nogil``, no ``fastmath``, its machine
code cached on disk where numba finds a writable cache folder), plus the activation dynamics:

- :func:`shape_sources`: the uniform draws centred, through each muscle's spectral shaper (second-order
  sections, as :func:`scipy.signal.sosfilt` computes them), times the interpolated source amplitude;
- :func:`add_noise`: the thermal noise and the interpolated motion artefacts added to the channels;
- :func:`band_quantise`: the sensor's band-pass (second-order sections), the mains and wander added,
  the scaling to counts, rounding half to even and clipping to int16;
- :func:`activation_loop`: the first-order activation recursion of
  :func:`him.emg.synth.activation_dynamics`.

Every operation is the one numpy or scipy performs, in the same order and precision (float32 for the
signal, float64 for the activation and the interpolation positions), and without ``fastmath`` numba
neither fuses a multiply and an add nor reorders sums, so the counts are identical to the numpy path's
bit for bit (the tests compare both). :func:`compiled` returns the compiled functions, or None without
numba (the synthesiser then takes its numpy path).
"""

from __future__ import annotations

import functools
import logging
from types import SimpleNamespace

import numpy as np

from him.depth._numba import compile_kernels

__all__ = ["activation_loop", "add_noise", "band_quantise", "compiled", "shape_sources"]

logger = logging.getLogger(__name__)


def shape_sources(
    u: np.ndarray,
    sos: np.ndarray,
    zi: np.ndarray,
    amp_t: np.ndarray,
    slope_t: np.ndarray,
    i0: np.ndarray,
    w: np.ndarray,
) -> None:
    """Muscle sources of one block, in place: ``u[j] = sosfilt(sos[j], u[j] - 0.5) · envelope_j``.

    Args:
        u: (M, m) float32 uniform draws in [0, 1), overwritten with the sources, µV.
        sos: (M, S, 6) float32 second-order sections of each muscle's shaper (``a0 = 1``).
        zi: (M, S, 2) float32 filter states, carried in and out.
        amp_t, slope_t: (≥ M, k) float32 envelope at the joint ticks and its slope per tick.
        i0: (m,) int64 tick before each sample; ``w``: (m,) float32 fraction of a tick past it. The
            envelope of a sample is ``slope_t[j, i0] · w + amp_t[j, i0]``.
    """
    half = np.float32(0.5)
    n_m, m = u.shape
    n_s = sos.shape[1]
    for j in range(n_m):
        for i in range(m):
            x = u[j, i] - half
            for s in range(n_s):  # scipy's _sosfilt_float, operation by operation
                y = sos[j, s, 0] * x + zi[j, s, 0]
                zi[j, s, 0] = sos[j, s, 1] * x - sos[j, s, 4] * y + zi[j, s, 1]
                zi[j, s, 1] = sos[j, s, 2] * x - sos[j, s, 5] * y
                x = y
            t = i0[i]
            u[j, i] = x * (slope_t[j, t] * w[i] + amp_t[j, t])


def add_noise(
    x: np.ndarray,
    noise: np.ndarray,
    sd: np.float32,
    amp_t: np.ndarray,
    slope_t: np.ndarray,
    i0: np.ndarray,
    w: np.ndarray,
    first: int,
) -> None:
    """``x[c] += (noise[c] - 0.5) · sd``, then ``x[c] +=`` the interpolated artefact row ``first + c``.

    Args:
        x: (C, m) float32 channels of a block, µV, in place.
        noise: (C, m) float32 uniform draws in [0, 1).
        sd: float32 scale of the centred draws, µV.
        amp_t, slope_t, i0, w: as :func:`shape_sources`'s; the artefacts are rows ``first …``.
        first: the first artefact row of ``amp_t`` and ``slope_t``.
    """
    half = np.float32(0.5)
    n_c, m = x.shape
    for c in range(n_c):
        r = first + c
        for i in range(m):
            t = i0[i]
            x[c, i] = (x[c, i] + (noise[c, i] - half) * sd) + (slope_t[r, t] * w[i] + amp_t[r, t])


def band_quantise(
    x: np.ndarray,
    sos: np.ndarray,
    zi: np.ndarray,
    mains: np.ndarray,
    scale: np.float32,
    out: np.ndarray,
    start: int,
) -> None:
    """Band-pass, mains, scaling and quantisation of a block: ``out[start + i, c]`` from ``x[c, i]``.

    Args:
        x: (C, m) float32 channels, µV (unchanged).
        sos: (S, 6) float32 sections of the sensor band-pass; ``zi``: (S, C, 2) float32 states, in/out.
        mains: (C, m) float32 mains and wander, µV, added after the band-pass.
        scale: float32 counts per µV.
        out: (n, C) int16, rows ``start … start + m`` written: ``rint((y + mains) · scale)`` clipped
            to −32768 … 32767.
    """
    n_c, m = x.shape
    n_s = sos.shape[0]
    lo, hi = np.float32(-32768.0), np.float32(32767.0)
    for c in range(n_c):
        for i in range(m):
            v = x[c, i]
            for s in range(n_s):
                y = sos[s, 0] * v + zi[s, c, 0]
                zi[s, c, 0] = sos[s, 1] * v - sos[s, 4] * y + zi[s, c, 1]
                zi[s, c, 1] = sos[s, 2] * v - sos[s, 5] * y
                v = y
            v = np.rint((v + mains[c, i]) * scale)
            v = v if v >= lo else lo  # np.clip: maximum, then minimum
            v = v if v <= hi else hi
            out[start + i, c] = np.int16(v)


def activation_loop(u: np.ndarray, c_up: float, c_down: float, out: np.ndarray) -> None:
    """``out[i] = state += (u[i] - state) · (c_up if u[i] > state else c_down)``, from ``state = u[0]``.

    Args:
        u: (k, M) float64 demand, k ≥ 1; ``out``: (k, M) float64 activation, written.
        c_up, c_down: per-sample rise and fall coefficients, ``1 - exp(-dt / τ)``.
    """
    k, n_m = u.shape
    for j in range(n_m):
        state = u[0, j]
        for i in range(k):
            d = u[i, j] - state
            state += d * (c_up if d > 0.0 else c_down)
            out[i, j] = state


@functools.lru_cache(maxsize=1)
def compiled() -> SimpleNamespace | None:
    """The functions of this module by name, compiled with numba (:func:`him.depth._numba.compile_kernels`),
    or None without numba. Each compiles at its first call with new argument types, or loads its machine
    code from numba's disk cache; a plain function stays reachable as the dispatcher's ``py_func``.
    """
    k = compile_kernels((shape_sources, add_noise, band_quantise, activation_loop))
    if k is None:  # pragma: no cover - numba is a dependency; the numpy path still works
        logger.debug("numba is not installed: the sEMG synthesiser takes its numpy path")
    return k
