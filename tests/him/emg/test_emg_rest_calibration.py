"""The threshold calibrated from rest (him.emg.calibration) and the rest clip for sEMG of unknown unit."""

from __future__ import annotations

import numpy as np
import pytest

from him.emg.calibration import calibrate_rest_threshold, check_emg_unit, clip_for_unit, rest_runs
from him.emg.envelope import REST_CLIP, THRESHOLD_RANGE_UV, calibrate_threshold, moving_rms
from him.emg.segmentation import segment
from him.errors import InvalidInputError

FS = 100.0


def test_rest_runs_drop_the_settling_time_after_each_motion():
    labels = np.array([-1] * 10 + [2] * 5 + [-1] * 10 + [3] * 5 + [-1] * 3)
    runs = rest_runs(labels, FS, settle_s=0.05)  # 5 samples at 100 Hz
    np.testing.assert_array_equal(runs, [[0, 10], [20, 25]])  # the last run (3 samples) is settled away
    np.testing.assert_array_equal(rest_runs(labels, FS, settle_s=0.0), [[0, 10], [15, 25], [30, 33]])
    assert rest_runs(np.full(7, 4), FS).shape == (0, 2)
    with pytest.raises(InvalidInputError, match="labels must be"):
        rest_runs(np.zeros(5), FS)


def _windows_with_peaks(peaks: list[float], n: int) -> np.ndarray:
    """Windows of ``n`` samples whose |u| is 1 except one sample of ``peak``: Eq. 12 gives max/3 for
    peaks of at most 30 × the mean, else 3 × the mean."""
    u = np.ones(len(peaks) * n)
    for k, p in enumerate(peaks):
        u[k * n] = p
    return u


def test_eq12_on_labelled_rest_is_the_median_over_its_windows():
    n = 300  # calibration_s = 3 s at 100 Hz
    u = _windows_with_peaks([6.0, 9.0, 12.0, 60.0, 3.0], n)
    runs = np.array([[0, u.size]])
    # window thresholds: 2, 3, 4, 3 · mean(59/300 + 1) and 1: the median is 3
    t = calibrate_rest_threshold(u, FS, 1, runs, clip_uV=None)
    assert t == pytest.approx(3.0)
    # the µV clip for one channel raises it to 30; for 16 channels to 120
    assert calibrate_rest_threshold(u, FS, 1, runs, clip_uV=THRESHOLD_RANGE_UV) == 30.0
    assert calibrate_rest_threshold(u, FS, 16, runs, clip_uV=THRESHOLD_RANGE_UV) == 120.0
    # windows never straddle two runs; a run shorter than a window gives none
    split = np.array([[0, 2 * n], [2 * n + 10, 4 * n], [4 * n, 4 * n + 100]])
    assert calibrate_rest_threshold(u, FS, 1, split, clip_uV=None) == pytest.approx(3.0)  # 2, 3, (4 · …)


def test_a_rest_shorter_than_one_window_is_one_sample():
    u = _windows_with_peaks([9.0], 50)
    assert calibrate_rest_threshold(u, FS, 1, np.array([[0, 20], [0, 50]]), clip_uV=None) == 3.0
    with pytest.raises(InvalidInputError, match="no rest run of at least 2 samples"):
        calibrate_rest_threshold(u, FS, 1, np.array([[3, 4]]), clip_uV=None)


def test_rest_clip_keeps_the_threshold_between_quantiles_of_the_rest_envelope():
    rng = np.random.default_rng(0)
    rest = rng.normal(0.0, 5.0, (3000, 4))
    rest[1000:1010] += 400.0  # one movement in the rest: Eq. 12 reads its peak
    env = moving_rms(rest, FS)[4:]
    low, high = np.percentile(env, [50.0, 80.0])
    t = calibrate_threshold(rest, FS, clip_uV=REST_CLIP, duration_s=30.0)
    raw = calibrate_threshold(rest, FS, clip_uV=None, duration_s=30.0)
    assert raw > high and t == pytest.approx(high)
    big = calibrate_threshold(rest * 100.0, FS, clip_uV=REST_CLIP, duration_s=30.0)
    assert big == pytest.approx(100.0 * t, rel=5e-3)  # nothing in µV: it follows the scale (to 1/4 unit)
    assert low < t


def test_units_and_their_clips():
    assert clip_for_unit("uV") == THRESHOLD_RANGE_UV
    assert clip_for_unit("counts") == REST_CLIP
    with pytest.raises(InvalidInputError, match=r"unknown emg_unit 'mV'; expected one of: uV, counts"):
        check_emg_unit("mV")


def test_segment_with_the_rest_clip_finds_the_same_segments_at_any_scale():
    rng = np.random.default_rng(1)
    x = rng.normal(0.0, 3.0, (4000, 4))
    for a in (800, 1800, 2900):
        x[a : a + 400] += rng.normal(0.0, 30.0, (400, 4))
    found = segment(x, FS, clip_uV=REST_CLIP)
    assert len(found) == 3
    for scale in (1000.0, 1024.0):
        assert [s[:2] for s in segment(x * scale, FS, clip_uV=REST_CLIP)] == [s[:2] for s in found]
    # the paper's µV clip does not follow: on this scale it lies above the bursts
    assert segment(x, FS) == []


def test_flat_rest_with_the_rest_clip_cannot_be_calibrated():
    with pytest.raises(InvalidInputError, match=r"rest sample \(first 300 samples, 2 channel\(s\)\) is flat"):
        calibrate_threshold(np.zeros((400, 2)), FS, clip_uV=REST_CLIP)
