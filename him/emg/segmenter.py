"""The streaming segmenter of Eq. 12–15: onsets and offsets of the channel sum's moving RMS.

:class:`Segmenter` is the one implementation, for streams and (through :func:`him.emg.segmentation.segment`)
whole recordings; how the paper's equations are read is documented in :mod:`him.emg.segmentation`.

Each chunk is processed in a few vectorised passes: the exact int64 window sums of Eq. 13
(:class:`~him.emg.envelope.MovingPower`), the comparison with T as the equivalent integer bound on
those sums (the smallest window sum whose RMS exceeds T, so no square root per sample), the runs of
samples above and below T from the places where the comparison changes, and the runs confirmed by
``hold`` samples. Only the confirmed runs that change the state (an onset while idle, an offset while
in a segment) are visited one by one, with the peak and the baseline taken as the maximum and minimum
window sums between them. The state carried between chunks (the window's tail, the current run, the
segment, peak and baseline) makes the events the same however the stream is cut.
"""

from __future__ import annotations

import logging
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from him._validation import (
    MAX_EMG_CHANNELS,
    check_emg_shape,
    check_emg_values,
    check_positive,
    check_real,
    check_sampling_rate,
)
from him.emg.envelope import (
    MAX_SUM_UV,
    MAX_WINDOW_SAMPLES,
    STEPS_PER_UV,
    MovingPower,
    calibrate_threshold,
    check_sum_signal,
    duration_samples,
    sum_channels,
)
from him.errors import InvalidInputError

__all__ = ["MAX_DURATION_S", "Segment", "SegmentEvent", "Segmenter", "check_durations"]

logger = logging.getLogger(__name__)

MAX_DURATION_S = 1e6
"""Longest ``hold_s`` and ``min_duration_s`` accepted, s (11.6 days)."""


class Segment(NamedTuple):
    """One motion segment of a recording or stream.

    Attributes:
        start: first sample of the segment (index in the whole stream).
        stop: one past its last sample (exclusive).
        peak: highest moving RMS of the sum signal while the segment was open, µV.
    """

    start: int
    stop: int
    peak: float


class SegmentEvent(NamedTuple):
    """What :meth:`Segmenter.update` reports.

    Attributes:
        kind: ``"onset"`` (a segment opened; ``segment.stop`` is one past the sample that confirmed it
            and ``segment.peak`` the envelope there), ``"segment"`` (a segment closed and passed the
            tests) or ``"rejected"`` (it closed and failed one; ``reason`` says which).
        segment: the segment.
        reason: why it was rejected; empty otherwise.
    """

    kind: str
    segment: Segment
    reason: str = ""


class Segmenter:
    """Streaming motion segmenter (Eq. 12–15); state is carried between chunks.

    Args:
        fs: sampling rate, Hz (1 Hz – 1 MHz).
        threshold_uV: threshold T on the moving RMS of the channel sum, µV (from
            :func:`calibrate_threshold`, or see :meth:`from_rest`).
        window_s: window ``l`` of the moving power, s (0.05 s = 200 samples at 4 kHz).
        hold_s: run ``s`` of consecutive samples above (below) T that opens (closes) a segment, s
            (0.0125 s = 50 samples at 4 kHz).
        min_duration_s: shorter segments are rejected, s.
        wave_ratio: wave criterion, in (0, 1]; see the module docstring (1 disables it).
        n_channels: the stream's channel count (1–256). Without it the first chunk fixes the count; a
            chunk's shape cannot tell a short chunk of many channels from a transposed one, so passing
            the electrode count is the sure guard against a channels-first chunk.

    Feed chunks of (n, C) µV to :meth:`update`, end the stream with :meth:`finish`. Attributes
    ``window``, ``hold`` and ``min_samples`` are the durations in samples.

    **Stream clock.** Segment indices count samples from the start of the stream: every sample of every
    chunk of the stream's shape, including a chunk that :meth:`update` refuses for its *values* (a
    non-finite sample, one beyond ±1e100, or a channel sum beyond ±1e6 µV). Such a chunk is a gap in the
    signal: :meth:`update` raises :class:`InvalidInputError`, and the segmenter goes on as if the
    chunk had been quiet samples (zeros) — the envelope decays through the gap, so a gap of at least
    ``window + hold`` samples ends an open segment, a shorter one may not — and the events the gap
    brings are returned by the next :meth:`update` or :meth:`finish`. A chunk refused for its shape,
    dtype or channel count is not part of the stream and leaves the clock where it was.
    """

    def __init__(
        self,
        fs: float,
        threshold_uV: float,
        *,
        window_s: float = 0.05,
        hold_s: float = 0.0125,
        min_duration_s: float = 0.3,
        wave_ratio: float = 0.5,
        n_channels: int | None = None,
    ) -> None:
        self.fs = check_sampling_rate(fs)
        self.threshold_uV = check_positive(threshold_uV, "threshold_uV")
        self.window, self.hold, self.min_samples, self.wave_ratio = check_durations(
            self.fs, window_s, hold_s, min_duration_s, wave_ratio
        )
        if n_channels is not None and (
            isinstance(n_channels, bool)
            or not isinstance(n_channels, (int, np.integer))
            or not 1 <= n_channels <= MAX_EMG_CHANNELS
        ):
            raise InvalidInputError(
                f"n_channels must be None or an integer in 1–{MAX_EMG_CHANNELS}, got {n_channels!r}"
            )
        self.n_channels = None if n_channels is None else int(n_channels)
        self._power = MovingPower(self.window)
        self._bound_of: tuple[float, int] | None = None  # (threshold, its bound on the window sums)
        self.reset()

    @classmethod
    def from_rest(cls, rest_sample_uV: npt.ArrayLike, fs: float, **kwargs: float) -> Segmenter:
        """A segmenter whose threshold comes from :func:`calibrate_threshold` on ``rest_sample_uV``.

        ``kwargs`` are those of :class:`Segmenter`; ``n_channels`` defaults to the rest sample's.
        """
        threshold = calibrate_threshold(rest_sample_uV, fs)
        kwargs.setdefault("n_channels", np.shape(rest_sample_uV)[1])
        return cls(fs, threshold, **kwargs)

    def reset(self) -> None:
        """Forget the stream: the next chunk starts a new one at sample 0."""
        self._power.reset()
        self._n_seen = 0
        self._n_channels: int | None = self.n_channels
        self._pending: list[SegmentEvent] = []  # events of a refused chunk, returned by the next call
        self._run_above: bool | None = None
        self._run_start = 0
        self._active = False
        self._seg_start = 0
        self._peak = 0.0
        self._baseline = np.inf  # lowest full-window envelope while idle since the last segment
        self._seg_baseline = np.inf

    def _rms(self, window_sum: int | np.integer) -> float:
        """The moving RMS (µV) of one int64 window sum, computed as :meth:`MovingPower.rms` computes it."""
        return float(np.sqrt(np.float64(window_sum) / self.window) / STEPS_PER_UV)

    def _bound(self) -> int:
        """The smallest window sum whose moving RMS exceeds T: ``r > T`` iff ``sum >= bound``.

        The RMS is a non-decreasing function of the integer sum (each of its float64 steps rounds
        monotonically), so bisection finds the bound; comparing sums with it gives exactly the samples
        whose RMS exceeds T.
        """
        lo, hi = 0, 2**63 - 1
        if not self._rms(hi) > self.threshold_uV:
            return hi  # beyond every window sum that can occur (< 2**62)
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if self._rms(mid) > self.threshold_uV:
                hi = mid
            else:
                lo = mid
        return hi

    def _idle(self, sums: np.ndarray, lo: int, hi: int, t0: int) -> None:
        lo = max(lo, self.window - 1 - t0)
        if hi > lo:
            self._baseline = min(self._baseline, self._rms(sums[lo:hi].min()))

    def _close(self, stop: int) -> SegmentEvent:
        seg = Segment(self._seg_start, stop, self._peak)
        b, t = self._seg_baseline, self.threshold_uV
        reason = ""
        if stop - seg.start < self.min_samples:
            reason = f"shorter than min_duration_s: {stop - seg.start} < {self.min_samples} samples"
        elif np.isfinite(b) and t - b > self.wave_ratio * (seg.peak - b):
            reason = (
                f"fails the wave criterion: peak {seg.peak:.1f} µV does not rise enough above baseline "
                f"{b:.1f} µV for threshold {t:.1f} µV (wave_ratio {self.wave_ratio})"
            )
        self._active = False
        self._baseline = np.inf
        if reason:
            logger.debug("segment %s rejected: %s", seg, reason)
            return SegmentEvent("rejected", seg, reason)
        return SegmentEvent("segment", seg)

    def update(self, chunk_uV: npt.ArrayLike) -> list[SegmentEvent]:
        """Process the next (n, C) samples, µV; return the onsets and closed segments they brought.

        Also returns, first, the events of a chunk refused by the previous call (see the class
        docstring: its samples count as quiet ones).

        Raises:
            InvalidInputError: wrong shape or dtype, more than 256 channels, a channel count that
                differs from the stream's, a non-finite sample (named by sample and channel) or an
                implausible amplitude. In the last two cases the chunk's samples still count on the
                stream's clock.
        """
        x = check_emg_shape(chunk_uV, "chunk_uV", stream=True, stream_channels=self._n_channels)
        self._n_channels = x.shape[1]
        t0 = self._n_seen
        try:
            check_emg_values(x, "chunk_uV", offset=t0)
            u = sum_channels(x) if x.shape[0] else np.zeros(0)
            check_sum_signal(u, t0)
        except InvalidInputError:
            self._pending += self._advance(np.zeros(x.shape[0]))
            raise
        events, self._pending = self._pending + self._advance(u, checked=True), []
        return events

    def update_sum(self, u_uV: npt.ArrayLike) -> list[SegmentEvent]:
        """Process the next samples given as their channel sum (n,) µV, as :meth:`update` would the
        (n, C) samples whose sum it is (the fast path of :func:`him.emg.segmentation.segment_sum`).

        Raises:
            InvalidInputError: not a 1-D real array, or a non-finite sum or one beyond ±1e6 µV (the
                samples then count as quiet ones, as for :meth:`update`).
        """
        u = np.asarray(u_uV)
        if u.ndim != 1 or u.dtype.kind not in "iuf":
            raise InvalidInputError(f"u_uV must be the (n,) channel sum, got {u.dtype} of shape {u.shape}")
        u = u.astype(np.float64, copy=False)
        t0 = self._n_seen
        try:
            if u.size and not -MAX_SUM_UV <= u.min() <= u.max() <= MAX_SUM_UV:  # NaN fails it too
                bad = ~np.isfinite(u)
                if bad.any():
                    i = int(np.flatnonzero(bad)[0])
                    raise InvalidInputError(f"the channel sum is {u[i]} at stream sample {t0 + i}")
                check_sum_signal(u, t0)
        except InvalidInputError:
            self._pending += self._advance(np.zeros(u.shape[0]))
            raise
        events, self._pending = self._pending + self._advance(u, checked=True), []
        return events

    def _advance(self, u: np.ndarray, *, checked: bool = False) -> list[SegmentEvent]:
        """Run the state machine over the next samples ``u`` (n,) µV of the channel sum (``checked``:
        already within ±1e6 µV)."""
        n, t0 = u.shape[0], self._n_seen
        if n == 0:
            return []
        sums = self._power.sums(u, t0, checked=checked)
        if self._bound_of is None or self._bound_of[0] != self.threshold_uV:
            self._bound_of = (self.threshold_uV, self._bound())
        above = sums >= self._bound_of[1]
        # runs of samples on one side of T that lie (partly) in this chunk: local first sample, end, start
        begin = np.flatnonzero(above[1:] != above[:-1]) + 1
        end = np.append(begin, n)
        begin = np.concatenate([[0], begin])
        start = begin + t0
        if self._run_above is not None and bool(above[0]) == self._run_above:
            start[0] = self._run_start  # the run carried over from the previous chunk
        confirm = start + (self.hold - 1 - t0)  # local index of each run's confirming sample
        ok = (confirm >= 0) & (confirm < end)
        confirm, kind, start_ok = confirm[ok], above[begin[ok]], start[ok]
        # only a confirmation of the other side than the state's changes it
        toggles = np.flatnonzero(kind != np.concatenate([[self._active], kind[:-1]]))
        events: list[SegmentEvent] = []
        pos = 0  # first sample of this chunk not yet folded into the peak or the baseline
        for k in toggles:
            p, rs = int(confirm[k]), int(start_ok[k])
            if kind[k]:
                self._idle(sums, pos, p, t0)
                self._active, self._seg_start = True, rs
                self._peak, self._seg_baseline = self._rms(sums[p]), self._baseline
                events.append(SegmentEvent("onset", Segment(self._seg_start, t0 + p + 1, self._peak)))
                pos = p + 1
            else:
                if p > pos:
                    self._peak = max(self._peak, self._rms(sums[pos:p].max()))
                events.append(self._close(max(rs - self.window + 1, self._seg_start + 1)))
                pos = p
        if self._active:
            if pos < n:
                self._peak = max(self._peak, self._rms(sums[pos:].max()))
        else:
            self._idle(sums, pos, n, t0)
        self._run_above, self._run_start = bool(above[-1]), int(start[-1])
        self._n_seen += n
        return events

    def finish(self) -> list[SegmentEvent]:
        """End the stream: close an open segment (at the start of a pending sub-threshold run, or at
        the last sample) and reset, ready for a new stream; returns the events of a refused last chunk too."""
        events = self._pending
        if self._active:
            if self._run_above is False:
                stop = max(self._run_start - self.window + 1, self._seg_start + 1)
            else:
                stop = self._n_seen
            events.append(self._close(stop))
        self.reset()
        return events


def check_durations(
    fs: float, window_s: object, hold_s: object, min_duration_s: object, wave_ratio: object
) -> tuple[int, int, int, float]:
    """The segmenter's window, hold and minimum duration in samples, and its wave ratio; or raise."""
    window = duration_samples(check_positive(window_s, "window_s"), fs)
    if window > MAX_WINDOW_SAMPLES:
        raise InvalidInputError(f"window_s is {window} samples; at most {MAX_WINDOW_SAMPLES} are supported")
    hold_s = check_real(hold_s, "hold_s", low=0.0, low_open=True, high=MAX_DURATION_S, unit="s")
    min_duration_s = check_real(min_duration_s, "min_duration_s", low=0.0, high=MAX_DURATION_S, unit="s")
    try:
        ratio = check_real(wave_ratio, "wave_ratio", low=0.0, low_open=True, high=1.0)
    except InvalidInputError:
        raise InvalidInputError(f"wave_ratio must be in (0, 1], got {wave_ratio!r}") from None
    return window, duration_samples(hold_s, fs), int(min_duration_s * fs + 0.5), ratio
