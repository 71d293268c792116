"""Causal, stateful sEMG pre-filtering: Butterworth band-pass plus mains notch, for streams and files.

One :class:`EMGFilter` serves both paths: online it filters chunk after chunk, carrying the filter state;
:func:`filter_emg` runs the same object over a whole recording, so a model trained offline sees the
signal it will see online. The filter is causal (``scipy.signal.sosfilt`` with state), never the
zero-phase ``filtfilt``, which needs the future.

Design (:func:`design_emg_filter`):

* Band-pass 20–450 Hz, Butterworth of order 4 per edge (scipy's band-pass of ``N = 4`` has 8 poles).
  An edge at or above the Nyquist frequency ``fs/2`` is dropped: at 1 kHz the band-pass stays, at
  200 Hz (Myo armband) only the 20 Hz high-pass remains (the acquisition's own anti-alias filter bounds
  the top of the band). A low edge at or above Nyquist is an error. Either edge may be ``None``.
* Mains notch (``scipy.signal.iirnotch``) at 50 Hz (``notch_hz=60.0`` for 60 Hz grids, ``None`` for
  none), quality factor 30 (−3 dB width ``f0/Q`` ≈ 1.7 Hz); skipped when at or above Nyquist.
* Initial state ``"first_sample"`` (default): the steady state of a constant input equal to the first
  sample of each channel (``sosfilt_zi`` scaled by it), so a DC offset causes no start-up transient;
  ``"zeros"``: the filter starts at rest, as if preceded by zeros.
* A design whose poles are not strictly inside the unit circle (an edge or notch far below what
  float64 can resolve at ``fs``, a notch of extreme quality factor) is refused.

Input passes :func:`him._validation.check_emg`: (n_samples, n_channels) of integers or reals, at most
256 channels, every sample finite with ``|x| ≤ 1e100``; a whole recording (:func:`filter_emg`) must also
have at least as many samples as channels, so a channels-first array is refused with a message saying
so. A stream chunk refused for its values leaves the filter state as it was (the chunk is dropped),
but its samples count on the stream's clock, so later messages keep naming stream samples correctly.
"""

from __future__ import annotations

import logging
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
from scipy import signal

from him._validation import (
    MAX_EMG_CHANNELS,
    check_emg,
    check_emg_shape,
    check_emg_values,
    check_positive,
    check_sampling_rate,
    format_choices,
)
from him.errors import InvalidInputError

__all__ = ["EMGFilter", "FilterDesign", "design_emg_filter", "filter_emg"]

logger = logging.getLogger(__name__)

_INITIAL = ("first_sample", "zeros")
MAX_ORDER = 20
"""Highest Butterworth order accepted per edge."""


class FilterDesign(NamedTuple):
    """A designed pre-filter.

    Attributes:
        sos: (n_sections, 6) second-order sections, band-pass first, then the notch.
        low_hz: high-pass edge in use, Hz, or None.
        high_hz: low-pass edge in use, Hz, or None (dropped at or above Nyquist).
        notch_hz: notch frequency in use, Hz, or None (skipped at or above Nyquist).
    """

    sos: np.ndarray
    low_hz: float | None
    high_hz: float | None
    notch_hz: float | None


def design_emg_filter(
    fs: float,
    band_hz: tuple[float | None, float | None] = (20.0, 450.0),
    *,
    order: int = 4,
    notch_hz: float | None = 50.0,
    notch_q: float = 30.0,
) -> FilterDesign:
    """Second-order sections of the band-pass and notch for sampling rate ``fs`` (see module docstring).

    Raises:
        InvalidInputError: ``fs`` outside 1 Hz – 1 MHz; ``order`` not an integer in 1–20; a
            non-positive ``notch_q``; ``band_hz`` not a pair; a low edge at or above Nyquist or not
            below the high edge; a non-positive edge or notch frequency; a design that is not stable.
    """
    fs = check_sampling_rate(fs)
    nyquist = fs / 2.0
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or not 1 <= order <= MAX_ORDER:
        raise InvalidInputError(f"order must be an integer ≥ 1, got {order!r}; expected one in 1–{MAX_ORDER}")
    if isinstance(band_hz, (str, bytes)) or not hasattr(band_hz, "__len__") or len(band_hz) != 2:
        raise InvalidInputError(
            f"band_hz must be a pair (low_hz, high_hz), each a number or None; got {band_hz!r}"
        )
    low, high = band_hz
    low = None if low is None else check_positive(low, "band_hz low edge")
    high = None if high is None else check_positive(high, "band_hz high edge")
    if low is not None and high is not None and low >= high:
        raise InvalidInputError(f"band_hz must have low < high, got {band_hz!r}")
    if low is not None and low >= nyquist:
        raise InvalidInputError(f"band_hz low edge {low} Hz is not below the Nyquist frequency {nyquist} Hz")
    if high is not None and high >= nyquist:
        logger.info("low-pass edge %.1f Hz ≥ Nyquist %.1f Hz: high-pass only", high, nyquist)
        high = None
    sections = []
    if low is not None and high is not None:
        sections.append(signal.butter(int(order), [low, high], btype="bandpass", fs=fs, output="sos"))
    elif low is not None:
        sections.append(signal.butter(int(order), low, btype="highpass", fs=fs, output="sos"))
    elif high is not None:
        sections.append(signal.butter(int(order), high, btype="lowpass", fs=fs, output="sos"))
    if notch_hz is not None:
        notch_hz = check_positive(notch_hz, "notch_hz")
        q = check_positive(notch_q, "notch_q")
        if notch_hz >= nyquist:
            logger.info("notch %.1f Hz ≥ Nyquist %.1f Hz: skipped", notch_hz, nyquist)
            notch_hz = None
        else:
            b, a = signal.iirnotch(notch_hz, q, fs=fs)
            sections.append(signal.tf2sos(b, a))
    sos = np.vstack(sections) if sections else np.zeros((0, 6))
    radius = max((float(np.abs(np.roots(a)).max()) for a in sos[:, 3:]), default=0.0)
    if not (np.all(np.isfinite(sos)) and radius < 1.0):
        raise InvalidInputError(
            f"the filter for band_hz={band_hz!r}, order={order}, notch_hz={notch_hz!r}, notch_q={notch_q!r} "
            f"at fs={fs:g} Hz is not stable (pole radius {radius:.17g}): an edge or notch is too low for "
            "this sampling rate, or the notch too sharp"
        )
    return FilterDesign(sos, low, high, notch_hz)


class EMGFilter:
    """Causal band-pass + notch filter with per-channel state carried between chunks.

    Args:
        fs: sampling rate, Hz.
        band_hz, order, notch_hz, notch_q: as in :func:`design_emg_filter`.
        initial: ``"first_sample"`` or ``"zeros"``, the state before the first sample.
        n_channels: the stream's channel count (1–256); without it the first chunk after construction
            or :meth:`reset` fixes it (passing it guards against a channels-first chunk).

    Attributes:
        design: the :class:`FilterDesign` in use.
    """

    def __init__(
        self,
        fs: float,
        band_hz: tuple[float | None, float | None] = (20.0, 450.0),
        *,
        order: int = 4,
        notch_hz: float | None = 50.0,
        notch_q: float = 30.0,
        initial: str = "first_sample",
        n_channels: int | None = None,
    ) -> None:
        if not isinstance(initial, str) or initial not in _INITIAL:
            raise InvalidInputError(
                f"unknown initial {initial!r}; expected one of: {format_choices(_INITIAL)}"
            )
        self.fs = check_sampling_rate(fs)
        self.initial = initial
        self.design = design_emg_filter(fs, band_hz, order=order, notch_hz=notch_hz, notch_q=notch_q)
        if n_channels is not None and (
            isinstance(n_channels, bool)
            or not isinstance(n_channels, (int, np.integer))
            or not 1 <= n_channels <= MAX_EMG_CHANNELS
        ):
            raise InvalidInputError(
                f"n_channels must be None or an integer in 1–{MAX_EMG_CHANNELS}, got {n_channels!r}"
            )
        self.n_channels = None if n_channels is None else int(n_channels)
        self.reset()

    def reset(self) -> None:
        """Forget the state; the next chunk starts a new stream."""
        self._zi: np.ndarray | None = None
        self._n_channels: int | None = self.n_channels
        self._n_seen = 0

    def process(self, chunk: npt.ArrayLike) -> np.ndarray:
        """Filter the next samples: (n, C) → (n, C) float64, same unit as the input.

        Raises:
            InvalidInputError: not 2-D, a dtype other than integer or real, more than 256 channels, a
                channel count that differs from the stream's, or a non-finite sample or one beyond
                ±1e100 (named by sample and channel; the chunk is dropped but counts on the clock).
        """
        x = check_emg_shape(chunk, "chunk", stream=True, stream_channels=self._n_channels)
        self._n_channels = x.shape[1]
        try:
            check_emg_values(x, "chunk", offset=self._n_seen)
        except InvalidInputError:
            self._n_seen += x.shape[0]
            raise
        x = x.astype(np.float64, copy=False)  # sosfilt writes a new array
        sos = self.design.sos
        if x.shape[0] == 0 or sos.shape[0] == 0:
            self._n_seen += x.shape[0]
            return x
        if self._zi is None:
            zi = np.zeros((sos.shape[0], 2, x.shape[1]))
            if self.initial == "first_sample":
                zi = signal.sosfilt_zi(sos)[:, :, None] * x[0][None, None, :]
            self._zi = zi
        y, self._zi = signal.sosfilt(sos, x, axis=0, zi=self._zi)
        self._n_seen += x.shape[0]
        return y


def filter_emg(
    emg: npt.ArrayLike,
    fs: float,
    band_hz: tuple[float | None, float | None] = (20.0, 450.0),
    *,
    order: int = 4,
    notch_hz: float | None = 50.0,
    notch_q: float = 30.0,
    initial: str = "first_sample",
) -> np.ndarray:
    """Filter a whole recording (n, C) with a fresh :class:`EMGFilter`; (n, C) float64, input unit.

    Raises:
        InvalidInputError: as :func:`design_emg_filter` and :meth:`EMGFilter.process` (the arguments are
            checked first), and for more channels than samples (a channels-first array).
    """
    filt = EMGFilter(fs, band_hz, order=order, notch_hz=notch_hz, notch_q=notch_q, initial=initial)
    x = check_emg(emg, "emg")
    return filt.process(x)
