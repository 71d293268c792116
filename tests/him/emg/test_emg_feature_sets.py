"""Tests of him.emg.feature_sets: every set against a reference computed another way, window by window."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import solve_toeplitz
from scipy.signal import lfilter

from him.emg.feature_sets import (
    FEATURE_SET_COLUMNS,
    FEATURE_SETS,
    feature_set_names,
    parse_feature_set,
    segment_feature_set,
    window_feature_set,
)
from him.emg.features import feature_names, segment_features, window_features, window_starts
from him.emg.spectral_moments import LOGVAR_FLOOR_UV2
from him.errors import InvalidInputError

FS = 1000.0
RNG = np.random.default_rng(7)
EMG = RNG.normal(0.0, 30.0, (1500, 4)) * np.array([1.0, 0.3, 3.0, 10.0])  # four channels of unlike gain


def _windows(x: np.ndarray, fs: float = FS, window_s: float = 0.2, step_s: float = 0.05):
    size = round(window_s * fs)
    return [x[s : s + size] for s in window_starts(x.shape[0], fs, window_s, step_s)]


def _per_window(fn, x: np.ndarray) -> np.ndarray:
    """``fn(window)`` (k, C) for every window, flattened feature-major: (n_windows, k · C)."""
    return np.stack([np.asarray(fn(w)).reshape(-1) for w in _windows(x)])


# --- references, one window at a time ----------------------------------------------------------------


def _hjorth_ref(w: np.ndarray) -> np.ndarray:
    v0, v1, v2 = np.var(w, axis=0), np.var(np.diff(w, axis=0), axis=0), np.var(np.diff(w, 2, axis=0), axis=0)
    mobility = np.sqrt(v1 / v0)
    return np.stack([v0, mobility, np.sqrt(v2 / v1) / mobility])


def _spectrum_energy(signal: np.ndarray) -> np.ndarray:
    """Σ s² per column from the DFT (Parseval)."""
    return (np.abs(np.fft.fft(signal, axis=0)) ** 2).sum(axis=0) / signal.shape[0]


def _tdpsd_descriptors_fft(s: np.ndarray) -> np.ndarray:
    """The six TD-PSD log descriptors, the derivatives and moments taken in the frequency domain."""
    n = s.shape[0]
    m = 2 * n  # zero-padded: the products below are linear convolutions, not circular
    spectrum = np.fft.rfft(s, m, axis=0)
    omega = 2 * np.pi * np.fft.rfftfreq(m)[:, None]
    derivative = 1 - np.exp(-1j * omega)  # the transfer function of x_i − x_{i−1}
    d1 = np.fft.irfft(spectrum * derivative, m, axis=0)[1:n]
    d2 = np.fft.irfft(spectrum * derivative**2, m, axis=0)[2:n]
    lam = 0.1
    m0 = np.sqrt(_spectrum_energy(s)) ** lam / lam
    m2 = np.sqrt(_spectrum_energy(d1) / (n - 1)) ** lam / lam
    m4 = np.sqrt(_spectrum_energy(d2) / (n - 1)) ** lam / lam
    sparseness = m0 / np.sqrt(np.abs((m0 - m2) * (m0 - m4)))
    irregularity = m2 / np.sqrt(m0 * m4)
    wl_ratio = np.abs(d1).sum(axis=0) / np.abs(d2).sum(axis=0)
    return np.log(np.abs(np.stack([m0, m0 - m2, m0 - m4, sparseness, irregularity, wl_ratio])))


def _tdpsd_ref(w: np.ndarray) -> np.ndarray:
    f = _tdpsd_descriptors_fft(w)
    g = _tdpsd_descriptors_fft(np.log(w**2 + np.finfo(float).eps))
    return -2 * f * g / (f**2 + g**2)


def _ar_ref(w: np.ndarray, order: int = 4) -> np.ndarray:
    """Yule–Walker by a direct Toeplitz solve of np.correlate autocovariances, channel by channel."""
    out = []
    for col in w.T:
        y = col - col.mean()
        r = np.correlate(y, y, "full")[y.size - 1 : y.size + order]
        out.append(solve_toeplitz(r[:order], r[1:]))
    return np.array(out).T


# --- the sets against their references ---------------------------------------------------------------


def test_paper_is_the_features_module_itself():
    np.testing.assert_array_equal(window_feature_set(EMG, FS), window_features(EMG, FS))
    np.testing.assert_array_equal(segment_feature_set(EMG), segment_features(EMG))
    counts = (EMG * 10).astype(np.int16)
    np.testing.assert_array_equal(
        window_feature_set(counts, FS, 0.1, 0.03, zc_eps_uV=5.0, ssc_eps_uV=0.0),
        window_features(counts, FS, 0.1, 0.03, zc_eps_uV=5.0, ssc_eps_uV=0.0),
    )
    assert feature_set_names("paper", 4) == feature_names(n_channels=4)


def test_hudgins_is_four_paper_columns_with_per_channel_thresholds():
    got = window_feature_set(EMG, FS, feature_set="hudgins", zc_eps_uV=3.0, ssc_eps_uV=1.0)
    want = window_features(EMG, FS, names=["MAV", "WL", "ZC", "SSC"], zc_eps_uV=3.0, ssc_eps_uV=1.0)
    np.testing.assert_array_equal(got, want)
    zc, ssc = np.array([0.0, 2.0, 10.0, 40.0]), np.array([5.0, 0.0, 1e-200, 30.0])  # 1e-200² underflows to 0
    for fset in ("hudgins", "paper"):
        per_channel = window_feature_set(EMG, FS, feature_set=fset, zc_eps_uV=zc, ssc_eps_uV=ssc)
        k = len(FEATURE_SET_COLUMNS[fset])
        for j in range(4):  # channel j alone, with its own scalar thresholds
            alone = window_features(
                EMG[:, [j]], FS, names=FEATURE_SET_COLUMNS[fset], zc_eps_uV=zc[j], ssc_eps_uV=ssc[j]
            )
            np.testing.assert_array_equal(per_channel[:, j::4], alone)
            seg = segment_feature_set(EMG, fset, zc_eps_uV=zc, ssc_eps_uV=ssc)[j::4]
            alone = segment_features(
                EMG[:, [j]], FEATURE_SET_COLUMNS[fset], zc_eps_uV=zc[j], ssc_eps_uV=ssc[j]
            )
            np.testing.assert_array_equal(seg[-2:], alone[-2:])  # counts exact
            np.testing.assert_allclose(seg, alone, rtol=1e-14)  # sums blocked by channel count
        assert per_channel.shape[1] == 4 * k


def test_logvar_against_np_var_and_its_floor():
    ref = _per_window(lambda w: np.log(np.var(w, axis=0)), EMG)
    np.testing.assert_allclose(window_feature_set(EMG, FS, feature_set="logvar"), ref, rtol=1e-10)
    flat = np.zeros((200, 2))
    flat[:, 1] = 5.0
    np.testing.assert_array_equal(segment_feature_set(flat, "logvar"), np.log(LOGVAR_FLOOR_UV2))


def test_hjorth_against_np_diff_definitions_even_on_a_large_offset():
    for x in (EMG, EMG + 1e6):
        ref = _per_window(_hjorth_ref, x)
        np.testing.assert_allclose(window_feature_set(x, FS, feature_set="hjorth"), ref, rtol=1e-6)
    ramp = np.arange(300.0)[:, None] * np.ones((1, 2))  # var(Δx) = 0: mobility > 0, complexity 0
    act, mob, cpx = segment_feature_set(ramp, "hjorth").reshape(3, 2)
    np.testing.assert_allclose(act, np.var(ramp[:, 0]))
    np.testing.assert_array_equal(cpx, 0.0)
    np.testing.assert_array_equal(segment_feature_set(np.ones((50, 2)), "hjorth"), 0.0)
    white = RNG.normal(0.0, 1.0, (200_000, 1))  # var(Δx) = 2σ², var(Δ²x) = 6σ²
    _, mob, cpx = segment_feature_set(white, "hjorth")
    assert mob == pytest.approx(np.sqrt(2), rel=0.01) and cpx == pytest.approx(
        np.sqrt(3) / np.sqrt(2), rel=0.01
    )


def test_tdpsd_against_frequency_domain_moments():
    ref = _per_window(_tdpsd_ref, EMG)
    got = window_feature_set(EMG, FS, feature_set="tdpsd")
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-12)
    assert np.all(np.abs(got) <= 1.0)
    flat = segment_feature_set(np.zeros((100, 3)), "tdpsd")  # every logarithm at its floor: finite
    assert np.isfinite(flat).all() and np.all(np.abs(flat) <= 1.0)


def test_ar4_against_a_toeplitz_solve_and_a_least_squares_fit():
    ref = _per_window(_ar_ref, EMG)
    np.testing.assert_allclose(window_feature_set(EMG, FS, feature_set="ar4"), ref, rtol=1e-8, atol=1e-10)
    truth = np.array([0.6, -0.3, 0.2, -0.1])  # a stable AR(4) process
    x = lfilter([1.0], np.r_[1.0, -truth], RNG.normal(0.0, 20.0, 100_000))[:, None] + 500.0
    got = segment_feature_set(x, "ar4")
    y = x[:, 0] - x[:, 0].mean()
    lagged = np.stack([y[4 - k : y.size - k] for k in range(1, 5)], axis=1)
    lstsq = np.linalg.lstsq(lagged, y[4:], rcond=None)[0]
    np.testing.assert_allclose(got, lstsq, atol=2e-3)
    np.testing.assert_allclose(got, truth, atol=0.02)
    np.testing.assert_array_equal(segment_feature_set(np.full((40, 2), 3.0), "ar4"), 0.0)


# --- windows, names and shapes -----------------------------------------------------------------------


@pytest.mark.parametrize("fs, window_s, step_s", [(FS, 0.2, 0.05), (200.0, 0.2, 0.05), (333.0, 0.101, 0.7)])
def test_vectorised_windows_equal_segments_at_the_same_positions(fs, window_s, step_s):
    x = EMG[:900]
    fset = "+".join(FEATURE_SETS[1:])
    rows = window_feature_set(x, fs, window_s, step_s, fset)
    wins = _windows(x, fs, window_s, step_s)
    assert rows.shape == (len(wins), len(feature_set_names(fset, 4)))
    ref = np.stack([segment_feature_set(w, fset) for w in wins])
    np.testing.assert_allclose(rows, ref, rtol=1e-9, atol=1e-9)
    paper = window_feature_set(x, fs, window_s, step_s)  # the same windows as window_features
    np.testing.assert_array_equal(paper, window_features(x, fs, window_s, step_s))


def test_names_match_columns_and_order():
    for fset in (*FEATURE_SETS, "hudgins+ar4", "tdpsd+logvar", "logvar+paper+hjorth"):
        names = feature_set_names(fset, 3)
        assert len(names) == segment_feature_set(EMG[:300, :3], fset).size == len(set(names))
    assert feature_set_names("hudgins+ar4", 2) == [
        *("MAV_ch0", "MAV_ch1", "WL_ch0", "WL_ch1", "ZC_ch0", "ZC_ch1", "SSC_ch0", "SSC_ch1"),
        *("AR1_ch0", "AR1_ch1", "AR2_ch0", "AR2_ch1", "AR3_ch0", "AR3_ch1", "AR4_ch0", "AR4_ch1"),
    ]
    combined = segment_feature_set(EMG, "tdpsd+logvar")
    np.testing.assert_array_equal(
        combined, np.r_[segment_feature_set(EMG, "tdpsd"), segment_feature_set(EMG, "logvar")]
    )
    assert parse_feature_set(" hudgins + ar4 ") == ("hudgins", "ar4")


def test_integer_counts_equal_their_float_values():
    counts = RNG.integers(-128, 128, (600, 8)).astype(np.int16)
    fset = "+".join(FEATURE_SETS[1:])
    np.testing.assert_array_equal(
        window_feature_set(counts, 200.0, feature_set=fset),
        window_feature_set(counts.astype(float), 200.0, feature_set=fset),
    )


# --- bad input ---------------------------------------------------------------------------------------


def test_bad_feature_sets_are_refused_naming_the_valid_ones():
    with pytest.raises(
        InvalidInputError,
        match=r"unknown feature set 'ar5' in 'hudgins\+ar5'; expected one of: paper, hudgins",
    ):
        segment_feature_set(EMG, "hudgins+ar5")
    with pytest.raises(InvalidInputError, match="unknown feature set ''"):
        feature_set_names("hudgins+", 4)
    with pytest.raises(InvalidInputError, match="feature set ar4 named more than once"):
        window_feature_set(EMG, FS, feature_set="ar4+logvar+ar4")
    with pytest.raises(InvalidInputError, match="'paper' and 'hudgins' share MAV, WL, ZC, SSC"):
        parse_feature_set("paper+hudgins")
    with pytest.raises(InvalidInputError, match="must be a string"):
        parse_feature_set(["ar4"])  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="n_channels must be an integer ≥ 1, got 0"):
        feature_set_names("ar4", 0)


def test_windows_and_segments_too_short_for_the_set():
    with pytest.raises(
        InvalidInputError,
        match=r"is 4 sample\(s\); feature set 'ar4' needs windows of at least 5 \(AR order 4 \+ 1\)",
    ):
        window_feature_set(EMG, 200.0, window_s=0.02, feature_set="hudgins+ar4")
    window_feature_set(EMG, 200.0, window_s=0.02, feature_set="hudgins")  # 4 samples are enough for it
    with pytest.raises(
        InvalidInputError, match="emg_uV has 2 samples; feature set 'hjorth' needs at least 3"
    ):
        segment_feature_set(EMG[:2, :1], "logvar+hjorth")


def test_bad_samples_and_thresholds():
    bad = EMG.copy()
    bad[17, 2] = np.nan
    with pytest.raises(InvalidInputError, match="contains nan at sample 17, column 'ch2'"):
        window_feature_set(bad, FS, feature_set="tdpsd")
    with pytest.raises(InvalidInputError, match="contains nan at sample 17"):
        segment_feature_set(bad, "ar4")
    with pytest.raises(InvalidInputError, match="zc_eps_uV has 3 values; emg_uV has 4 channels"):
        window_feature_set(EMG, FS, feature_set="hudgins", zc_eps_uV=[1.0, 2.0, 3.0])
    with pytest.raises(
        InvalidInputError, match=r"ssc_eps_uV\[1\] = -1.0; every threshold must be finite and ≥ 0"
    ):
        segment_feature_set(EMG, "paper", ssc_eps_uV=[1.0, -1.0, 0.0, 0.0])
    with pytest.raises(InvalidInputError, match=r"array of shape \(2, 2\)"):
        segment_feature_set(EMG, "paper", zc_eps_uV=np.ones((2, 2)))
    with pytest.raises(InvalidInputError, match="zc_eps_uV must be a real number"):
        segment_feature_set(EMG, "ar4", zc_eps_uV="auto")
    with pytest.raises(InvalidInputError, match="not a plausible sampling rate"):
        segment_feature_set(EMG, "ar4", fs=0.001)
    with pytest.raises(InvalidInputError, match="transpose it"):
        window_feature_set(EMG.T, FS, feature_set="logvar")


def test_a_huge_spike_leaves_the_other_windows_exact():
    x = EMG[:900].copy()
    x[30, 1] = 1e12  # inside the first windows only (200 samples every 50)
    fset = "+".join(FEATURE_SETS[1:])
    rows = window_feature_set(x, FS, feature_set=fset)
    later = [k for k, s in enumerate(window_starts(900, FS)) if s > 30]
    ref = np.stack([segment_feature_set(x[s : s + 200], fset) for s in window_starts(900, FS)[later]])
    np.testing.assert_allclose(rows[later], ref, rtol=1e-9, atol=1e-9)
