"""The vectorised Segmenter against a sample-by-sample reading of its rules; the channel-sum fast path."""

from __future__ import annotations

import numpy as np
import pytest

from him.emg.envelope import MovingPower, moving_rms
from him.emg.filters import filter_emg
from him.emg.segmentation import Segment, Segmenter, segment, segment_sum, sum_counts
from him.errors import InvalidInputError

FS = 200.0  # window 10, hold 3, min duration 60 samples


def _reference(r: np.ndarray, t: float, window: int, hold: int, min_samples: int, ratio: float) -> list:
    """Accepted segments of envelope ``r`` by the documented rules, one sample at a time."""
    out, active, run_above, run_start = [], False, None, 0
    baseline, seg_baseline, peak, seg_start = np.inf, np.inf, 0.0, 0
    for i, v in enumerate(r):
        above = v > t
        if above != run_above:
            run_above, run_start = above, i
        confirmed = i - run_start + 1 == hold
        if confirmed and above and not active:
            active, seg_start, peak, seg_baseline = True, run_start, v, baseline
            continue
        if confirmed and not above and active:
            stop = max(run_start - window + 1, seg_start + 1)
            b = seg_baseline
            long_enough = stop - seg_start >= min_samples
            wave = not np.isfinite(b) or t - b <= ratio * (peak - b)
            if long_enough and wave:
                out.append(Segment(seg_start, stop, peak))
            active, baseline = False, np.inf
        if active:
            peak = max(peak, v)
        elif i >= window - 1:
            baseline = min(baseline, v)
    if active:
        stop = max(run_start - window + 1, seg_start + 1) if not run_above else r.size
        b = seg_baseline
        if stop - seg_start >= min_samples and (not np.isfinite(b) or t - b <= ratio * (peak - b)):
            out.append(Segment(seg_start, stop, peak))
    return out


@pytest.mark.parametrize("seed", range(6))
def test_segmenter_matches_the_rules_sample_by_sample(seed):
    rng = np.random.default_rng(seed)
    x = rng.normal(0.0, 4.0, (6000, 3))
    for _ in range(8):
        a = int(rng.integers(0, 5800))
        x[a : a + int(rng.integers(5, 400))] *= rng.uniform(2.0, 12.0)
    r = moving_rms(x, FS)
    t = float(np.percentile(r, 70))
    seg = Segmenter(FS, t, wave_ratio=0.5)
    want = _reference(r, t, seg.window, seg.hold, seg.min_samples, 0.5)
    assert segment(x, FS, threshold_uV=t) == want
    cuts = np.sort(rng.integers(0, x.shape[0], 40))
    events = [e for chunk in np.split(x, cuts) for e in seg.update(chunk)] + seg.finish()
    assert [e.segment for e in events if e.kind == "segment"] == want


def test_threshold_as_a_bound_on_the_integer_window_sums():
    seg = Segmenter(FS, 7.3)
    power = MovingPower(seg.window)
    u = np.random.default_rng(2).normal(0.0, 8.0, 50_000)
    sums = power.sums(u, 0)
    rms = np.sqrt(sums / seg.window) / 4.0
    bound = seg._bound()
    np.testing.assert_array_equal(sums >= bound, rms > 7.3)
    assert np.sqrt(bound / seg.window) / 4.0 > 7.3 >= np.sqrt((bound - 1) / seg.window) / 4.0


def test_sum_counts_is_exact_for_int16():
    rng = np.random.default_rng(3)
    x = rng.integers(-32768, 32768, (70_000, 16)).astype(np.int16)
    np.testing.assert_array_equal(sum_counts(x), x.sum(axis=1, dtype=np.int64))
    y = rng.normal(size=(100, 3))
    np.testing.assert_array_equal(sum_counts(y), (y[:, 0] + y[:, 1]) + y[:, 2])


def test_segment_sum_is_segment_of_the_channel_sum():
    rng = np.random.default_rng(4)
    x = rng.normal(0.0, 3.0, (9000, 4))
    for a in (1000, 4000, 7000):
        x[a : a + 800] *= 15.0
    assert segment_sum(x.sum(axis=1), FS, 4) == segment(x, FS)
    updated = Segmenter(FS, 60.0)
    by_sum = updated.update_sum(x.sum(axis=1)) + updated.finish()
    by_channels = Segmenter(FS, 60.0)
    assert by_sum == by_channels.update(x) + by_channels.finish()


def test_high_passing_the_sum_gives_the_segments_of_the_high_passed_channels():
    rng = np.random.default_rng(5)
    counts = np.round(rng.normal(0.0, 12.0, (48_000, 16)) + 40.0).astype(np.int16)  # a DC offset
    for a in range(14_000, 40_000, 8000):  # after the 3 s of rest that calibrate Eq. 12
        counts[a : a + 3000] = np.round(counts[a : a + 3000] * 20.0 - 500.0).astype(np.int16)
    scale, fs = 0.3357, 4000.0
    channels = filter_emg(counts.astype(np.float32) * np.float32(scale), fs, (20.0, None), notch_hz=None)
    summed = filter_emg((sum_counts(counts) * scale)[:, None], fs, (20.0, None), notch_hz=None)[:, 0]
    want = segment(channels, fs)
    assert len(want) == 4
    assert segment_sum(summed, fs, 16) == want


def test_segment_sum_refuses_what_is_not_a_sum_signal():
    with pytest.raises(InvalidInputError, match="u must be the"):
        segment_sum(np.zeros((100, 2)), FS, 2)
    u = np.ones(1000)
    u[700] = np.nan
    with pytest.raises(InvalidInputError, match="the channel sum is nan at stream sample 700"):
        segment_sum(u, FS, 1, threshold_uV=5.0)
    with pytest.raises(InvalidInputError, match="the channel sum must be finite"):
        segment_sum(u[600:], FS, 1)
