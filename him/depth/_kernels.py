"""The compiled path of the Kinect v1 sensor model (:mod:`him.depth.noise`): backend choice, numba
kernels (:mod:`him.depth._sensor_kernels`) and their buffers.

numba is imported only by :func:`load_kernels`, on the first simulator that asks for the compiled path.
The kernels are single-threaded (``nogil``, so that threads of their own may run them side by side) and
compiled once per machine: the machine code is cached on disk (``cache=True``, numba's usual cache
directories or ``NUMBA_CACHE_DIR``); where no cache directory is writable they are compiled per process.

A frame, with the same arithmetic as the numpy path on the same random bits:

0. The white deviates from the 16-bit draws (a table), and their tent sums over the window
   (:func:`him.depth.disparity.tent_sum`, the numpy path's OpenCV filter).
1. :func:`him.depth._sensor_kernels.frame_pipeline`, one pass down the frame: per row the noise
   correlated over the window, the projector shadow, cos²θ, Nguyen's σz, the rounding to the disparity
   grid, the reading; then the correlation window's test of the row whose window is complete (too few
   dots, or the pixel on its window's minority surface).
2. :func:`him.depth._sensor_kernels.resample_frame`: the lateral jitter, when there is one.

The one difference from the numpy path: θ = arccos(cos θ) is a polynomial (Abramowitz & Stegun 4.4.46,
absolute error ≤ 2·10⁻⁸ rad, below float32 resolution), which the compiler vectorises; it moves σz by
about one float32 ulp, so a reading rarely lands on the neighbouring disparity level.
"""

from __future__ import annotations

import logging
import os
from functools import lru_cache
from types import SimpleNamespace
from typing import Literal

import numpy as np

from him._validation import format_choices
from him.depth import _noise_kernels as nk
from him.depth import _sensor_kernels as sk
from him.depth import _window_kernels as wk
from him.depth._noise_kernels import resample_frame
from him.depth._numba import compile_kernels
from him.depth._sensor_kernels import quantise_frame
from him.depth._window_kernels import window_filter
from him.depth.disparity import WHITE_BITS, noise_scales
from him.depth.incidence import IncidenceWorkspace
from him.errors import InvalidInputError

__all__ = [
    "BACKENDS",
    "BACKEND_ENV",
    "Backend",
    "CompiledFrame",
    "load_kernels",
    "quantise_frame",
    "resample_frame",
    "resolve_backend",
    "window_filter",
]

log = logging.getLogger(__name__)

Backend = Literal["auto", "numpy", "numba"]
BACKENDS: tuple[str, ...] = ("auto", "numpy", "numba")
"""Implementations of the sensor model: numba when it imports (``auto``), or the one named."""
BACKEND_ENV = "HIM_DEPTH_BACKEND"


def _window_extent(n: int, k: int) -> np.ndarray:
    """(n,) float64 number of the ``k`` rows (or columns) of each pixel's window inside ``n``."""
    i, r = np.arange(n), k // 2
    return (np.minimum(i + r, n - 1) - np.maximum(i - r, 0) + 1).astype(np.float64)


class CompiledFrame:
    """Buffers and constants of the compiled path for one camera; one frame per call (not thread-safe).

    Args:
        kernels: from :func:`load_kernels`.
        incidence: the camera's incidence constants (``uc``, ``vc``, ``q2``, ``fx2``, ``fy2``).
        cols: (W,) float32 column index in disparity steps.
        consts: the 11 per-camera constants of :func:`quantise_frame`.
        right: projector on the camera's right.
        gauss: (65536,) int32 Gaussian table, in units of ``2^-WHITE_BITS``.
        lateral: (dv, du) rounded lateral offsets of each 16-bit draw, or None for no jitter.
        window: the correlation window's side (px), the shape of the white noise drawn, the least
            fraction of the window with a reading and the mixed-depth ratio (:mod:`him.depth.disparity`).
    """

    def __init__(
        self,
        kernels: SimpleNamespace,
        incidence: IncidenceWorkspace,
        cols: np.ndarray,
        consts: np.ndarray,
        right: bool,
        gauss: np.ndarray,
        lateral: tuple[np.ndarray, np.ndarray] | None,
        window: tuple[int, tuple[int, int], float, float],
    ) -> None:
        h, w = incidence.height, incidence.width
        self._k = kernels
        self._gauss = gauss
        self._window = window
        k = window[0]
        self._row = np.empty((3, w + 1), np.float64)
        self._sums = np.empty((k + 1, 3, w), np.float64)
        self._ring = (np.empty((k + 3, w), np.float32), np.empty((k + 3, w), np.float32))
        self._ny, self._nx = _window_extent(h, k), _window_extent(w, k)
        c_tent, c_own = noise_scales(k)
        self._scales = (np.float64(c_tent * 2.0**-WHITE_BITS), c_own, np.float32(2.0**-WHITE_BITS))
        # The noise's rings: white rows, tent sums (used as float64) and the row of noise.
        self._noise_rings = (
            np.empty((k, w + 2 * (k - 1)), np.int32),
            np.empty((2 * k + 3, w), np.int64),
            np.empty(w, np.float32),
        )
        self._args = (
            cols,
            incidence.uc,
            np.ascontiguousarray(incidence.vc.ravel()),
            incidence.q2u,
            incidence.q2v,
            np.ascontiguousarray(consts, np.float32),
        )
        self._right = bool(right)
        self._z = np.empty((h, w), np.float32)
        self._reading = np.empty((h, w), np.float32) if lateral is not None else None
        self._rows = (np.empty(w, bool), np.empty(w, np.float32), np.empty(w, np.float32))
        self._lateral = None
        if lateral is not None:
            dv, du = lateral
            r = int(max(np.abs(dv).max(), np.abs(du).max()))
            self._lateral = ((dv * w + du).astype(np.int32), dv.astype(np.int8), du.astype(np.int8), r)

    def __call__(
        self, z: np.ndarray, bits: np.ndarray, far_eff: float, z_hi: float, k_out: float, out: np.ndarray
    ) -> np.ndarray:
        """One frame into ``out`` ((H, W) uint16 mm or float32 m) from ``z`` ((H, W) float metres)."""
        if not (z.dtype == np.float32 and z.flags.c_contiguous):
            np.copyto(self._z, z, casting="same_kind")
            z = self._z
        n = z.size
        scalars = (
            np.float32(far_eff),
            np.float32(z_hi),
            np.float32(k_out),
            self._right,
            out.dtype == np.uint16,
        )
        k, white_shape, min_fraction, ratio = self._window
        n_white = white_shape[0] * white_shape[1]
        noise = (self._gauss, bits, self._scales)
        window = (k, self._ny, self._nx, min_fraction, ratio)
        rings = (*self._ring, self._row, self._sums)
        dst = out if self._lateral is None else self._reading
        self._k.frame_pipeline(
            z, noise, self._noise_rings, *self._args, *scalars, *window, *rings, *self._rows[:2], dst
        )
        if self._lateral is not None:
            self._k.resample_frame(self._reading, bits[n_white : n_white + n], *self._lateral, out)
        return out


@lru_cache(maxsize=1)
def load_kernels() -> SimpleNamespace | None:
    """The compiled kernels of :mod:`him.depth._sensor_kernels` (``.frame_pipeline``,
    ``.quantise_frame``, ``.window_filter``, ``.resample_frame``, …), or None when numba is missing.

    Compilation happens on the first call of each kernel (seconds), or loads from the disk cache.
    """
    return compile_kernels(
        (
            nk.tent_row,
            nk.noise_start,
            nk.noise_row,
            nk.noise_field,
            sk.disparity_row,
            sk.quantise_row,
            wk.window_row_sums,
            wk.window_row_test,
            wk.tested_row,
            sk.quantise_frame,
            wk.window_filter,
            sk.frame_pipeline,
            nk.resample_frame,
        ),
        error_model="numpy",
    )


def resolve_backend(backend: str | None) -> str:
    """``"numpy"`` or ``"numba"`` for a requested backend (None: ``$HIM_DEPTH_BACKEND``, else auto)."""
    source = "backend"
    if backend is None:
        backend, source = os.environ.get(BACKEND_ENV, "auto"), BACKEND_ENV
    if backend not in BACKENDS:
        raise InvalidInputError(f"unknown {source} {backend!r}; expected one of: {format_choices(BACKENDS)}")
    if backend != "numpy" and load_kernels() is None:
        if backend == "numba":
            raise InvalidInputError(
                "backend 'numba' needs numba, which is not installed; install it with `pip install numba` "
                "(a dependency of him-skill-transfer) or choose backend='auto' or 'numpy'"
            )
        backend = "numpy"
    return "numpy" if backend == "numpy" else "numba"
