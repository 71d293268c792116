"""The compiled one-pass feature sums against the numpy path: exact counts, per-channel thresholds,
samples read as stored, and the checks on bad samples."""

from __future__ import annotations

import numpy as np
import pytest

from him.emg.feature_sums import fused_totals, segment_totals
from him.emg.features import eps_from_rest, segment_features, window_features
from him.errors import InvalidInputError

KEYS = {"abs", "square", "abs_diff", "zero_cross", "slope_change"}
pytestmark = pytest.mark.skipif(
    fused_totals(np.ones((3, 1)), 0.0, 0.0, 1e100) is None, reason="numba is not installed"
)


@pytest.mark.parametrize("seed", range(8))
def test_fused_sums_equal_the_numpy_sums(seed):
    rng = np.random.default_rng(seed)
    n, c = int(rng.integers(2, 700)), int(rng.integers(1, 18))
    kinds = [
        rng.normal(0.0, 30.0, (n, c)),
        rng.integers(-4, 5, (n, c)).astype(np.int16),  # many exact zeros and ties at the thresholds
        rng.normal(0.0, 3.0, (n, c)).astype(np.float32),
        np.round(rng.normal(0.0, 2.0, (n, c)) * 4.0) / 4.0,
    ]
    x = kinds[seed % 4]
    zc = rng.uniform(0.0, 3.0, c) if seed % 2 else 2.0
    ssc = np.where(rng.random(c) > 0.3, rng.uniform(0.0, 3.0, c), 0.0) if seed % 3 else 0.0
    got = fused_totals(x, zc, ssc, 1e100)
    want = segment_totals(x.astype(np.float64), KEYS, zc, ssc)
    for key in ("zero_cross", "slope_change"):
        np.testing.assert_array_equal(got[key], want[key])
    for key in ("abs", "square", "abs_diff"):
        np.testing.assert_allclose(got[key], want[key], rtol=1e-12)


def test_segment_features_read_int16_and_float32_as_stored():
    rng = np.random.default_rng(9)
    counts = rng.integers(-300, 300, (4000, 8)).astype(np.int16)
    np.testing.assert_allclose(
        segment_features(counts), segment_features(counts.astype(np.float64)), rtol=1e-12
    )
    f32 = counts.astype(np.float32) * np.float32(0.25)
    np.testing.assert_allclose(segment_features(f32), segment_features(f32.astype(np.float64)), rtol=1e-12)


def test_per_channel_thresholds_count_each_channel_with_its_own():
    rng = np.random.default_rng(10)
    x = rng.normal(0.0, 1.0, (3000, 3)) * np.array([1.0, 10.0, 100.0])
    eps = eps_from_rest(np.array([1.0, 10.0, 100.0]))
    f = segment_features(x, ("ZC", "SSC"), zc_eps_uV=eps, ssc_eps_uV=eps)
    for j in range(3):  # the same count as channel j alone with its scalar threshold
        alone = segment_features(x[:, j : j + 1], ("ZC", "SSC"), zc_eps_uV=eps[j], ssc_eps_uV=eps[j])
        np.testing.assert_array_equal(f[[j, 3 + j]], alone)
    # relative to each channel's noise, the counts do not depend on the channel's scale
    same = segment_features(x / np.array([1.0, 10.0, 100.0]), ("ZC",), zc_eps_uV=0.5)
    np.testing.assert_array_equal(f[:3], same)
    w = window_features(x, 1000.0, names=("ZC", "SSC"), zc_eps_uV=eps, ssc_eps_uV=eps)
    starts = np.arange(0, 3000 - 200 + 1, 50)
    each = [segment_features(x[s : s + 200], ("ZC", "SSC"), zc_eps_uV=eps, ssc_eps_uV=eps) for s in starts]
    np.testing.assert_array_equal(w, np.array(each))


def test_bad_samples_are_refused_by_name():
    x = np.random.default_rng(11).normal(0.0, 5.0, (500, 4))
    x[123, 2] = np.inf
    with pytest.raises(InvalidInputError, match="sample 123, column 'ch2'"):
        segment_features(x)
    x[123, 2] = 2e6
    assert np.isfinite(segment_features(x)).all()  # within 1e100
    with pytest.raises(InvalidInputError, match=r"2e\+06 at sample 123, column 'ch2'"):
        segment_features(x, max_abs=1e6)
    loud = np.full((500, 1), 9e5)  # no sample beyond 1e6, though Σx² is
    assert segment_features(loud, max_abs=1e6)[0] == pytest.approx(9e5)
    with pytest.raises(InvalidInputError, match="max_abs"):
        segment_features(x, max_abs=0.0)
