"""Bad sEMG input: channels-first arrays, implausible sampling rates, parameters of the wrong type or
range, flat rest samples, and values beyond what any unit of sEMG reaches."""

from __future__ import annotations

import numpy as np
import pytest

from him.emg import (
    FEATURES,
    MAX_EMG_CHANNELS,
    EMGFilter,
    Segmenter,
    SubjectModel,
    calibrate_threshold,
    design_emg_filter,
    feature_names,
    filter_emg,
    moving_rms,
    segment,
    segment_features,
    synthesize_emg,
    window_features,
    window_starts,
)
from him.errors import InvalidInputError
from him.joints import CANONICAL_JOINTS

FS = 4000.0
X = np.random.default_rng(0).normal(0.0, 30.0, (1000, 16))  # 16 channels, 0.25 s

WHOLE_ARRAY = {
    "segment_features": lambda x: segment_features(x),
    "Feature": lambda x: FEATURES["RMS"](x),
    "window_features": lambda x: window_features(x, FS, window_s=0.05, step_s=0.01),
    "segment": lambda x: segment(x, FS, threshold_uV=50.0),
    "segment calibrated": lambda x: segment(x, FS),
    "calibrate_threshold": lambda x: calibrate_threshold(x, FS),
    "Segmenter.from_rest": lambda x: Segmenter.from_rest(x, FS),
    "moving_rms": lambda x: moving_rms(x, FS),
    "filter_emg": lambda x: filter_emg(x, FS),
}
STREAM = {
    "Segmenter.update": lambda x: Segmenter(FS, 50.0).update(x),
    "EMGFilter.process": lambda x: EMGFilter(FS).process(x),
}


@pytest.mark.parametrize("call", [*WHOLE_ARRAY.values(), *STREAM.values()], ids=[*WHOLE_ARRAY, *STREAM])
def test_channels_first_beyond_the_channel_limit_is_refused(call):
    with pytest.raises(
        InvalidInputError,
        match=rf"has 1000 channels and 16 samples; at most {MAX_EMG_CHANNELS} channels.*channels-first\? "
        r"transpose it",
    ):
        call(X.T)


@pytest.mark.parametrize("call", WHOLE_ARRAY.values(), ids=WHOLE_ARRAY)
def test_channels_first_with_more_channels_than_samples_is_refused(call):
    with pytest.raises(
        InvalidInputError, match=r"has 200 channels and 16 samples; at least as many samples.*channels-first"
    ):
        call(X[:200].T)


def test_more_channels_than_samples_per_window_is_refused():
    x = np.zeros((1000, 64))  # 64 channels, but windows of 40 samples
    with pytest.raises(InvalidInputError, match=r"64 channels and 40 samples per window.*channels-first"):
        window_features(x, 4000.0, window_s=0.01, step_s=0.01)
    assert window_features(x, 4000.0, window_s=0.02, step_s=0.01).shape == (24, 6 * 64)


def test_a_stream_with_its_channel_count_declared_refuses_a_transposed_chunk():
    for stream in (Segmenter(FS, 50.0, n_channels=16), EMGFilter(FS, n_channels=16)):
        call = stream.update if isinstance(stream, Segmenter) else stream.process
        with pytest.raises(InvalidInputError, match=r"chunk has 100 channels; this stream has 16: .*first"):
            call(X[:100].T)
        call(X[:3])  # short chunks of the declared shape are fine
    # without the count declared, a refused chunk does not fix the stream's channel count
    seg = Segmenter(FS, 1e4)
    with pytest.raises(InvalidInputError, match="1000 channels"):
        seg.update(X.T)
    assert seg.update(X) == [] and seg.update(X[:2]) == []
    assert Segmenter.from_rest(X, FS).n_channels == 16
    with pytest.raises(InvalidInputError, match=r"n_channels must be None or an integer in 1–256, got 300"):
        Segmenter(FS, 50.0, n_channels=300)
    with pytest.raises(InvalidInputError, match=r"n_channels must be None or an integer in 1–256, got 'x'"):
        EMGFilter(FS, n_channels="x")  # type: ignore[arg-type]


def test_the_channel_limit_admits_a_256_channel_grid():
    grid = np.random.default_rng(1).normal(0.0, 10.0, (4000, 256))
    assert segment_features(grid).shape == (6 * 256,)
    assert segment(grid, 2048.0, threshold_uV=1000.0) == []
    assert filter_emg(grid, 2048.0).shape == grid.shape
    with pytest.raises(InvalidInputError, match="at most 256"):
        segment_features(np.zeros((4000, 257)))
    with pytest.raises(InvalidInputError, match="n_channels must be at most 256"):
        SubjectModel.sample(0, 0, n_channels=300)


FS_CALLS = {
    "segment": lambda fs: segment(X, fs),
    "segment bad shape": lambda fs: segment(np.zeros(10), fs),  # the rate is checked first
    "window_features": lambda fs: window_features(X, fs),
    "window_starts": lambda fs: window_starts(1000, fs),
    "calibrate_threshold": lambda fs: calibrate_threshold(X, fs),
    "moving_rms": lambda fs: moving_rms(X, fs),
    "Segmenter": lambda fs: Segmenter(fs, 50.0),
    "filter_emg": lambda fs: filter_emg(X, fs),
    "design_emg_filter": lambda fs: design_emg_filter(fs),
}


@pytest.mark.parametrize("call", FS_CALLS.values(), ids=FS_CALLS)
def test_an_implausible_sampling_rate_is_named_first(call):
    with pytest.raises(
        InvalidInputError,
        match=r"fs = 0\.001 Hz is not a plausible sampling rate; expected 1–1e\+06 Hz.*sampling period",
    ):
        call(1e-3)


@pytest.mark.parametrize("fs", [2e6, 0.0, -4000.0, np.nan, np.inf, "4000", None, True, 4000j])
def test_sampling_rates_out_of_range_or_not_numbers(fs):
    match = r"fs (= 2e\+06 Hz is not a plausible|must be finite and > 0)"
    with pytest.raises(InvalidInputError, match=match):
        segment(X, fs)


def test_flat_rest_sample_without_clip_explains_itself():
    with pytest.raises(
        InvalidInputError, match=r"rest sample .* is flat: its largest \|channel sum\| is 0 µV.*threshold_uV"
    ):
        segment(np.zeros((20000, 16)), FS, clip_uV=None)
    cancelling = np.zeros((20000, 2))
    cancelling[:, 0], cancelling[:, 1] = 5.0, -5.0
    with pytest.raises(InvalidInputError, match="is flat"):
        calibrate_threshold(cancelling, FS, clip_uV=None)
    subnormal = np.zeros((20000, 1))
    subnormal[::2] = 5e-324  # the mean underflows to 0
    with pytest.raises(InvalidInputError, match=r"is flat: its largest .* is 4\.94e-324 µV"):
        segment(subnormal, FS, clip_uV=None)
    assert segment(np.zeros((20000, 16)), FS) == []  # clipped to 30 µV · √16: nothing to find
    with pytest.raises(InvalidInputError, match="emg_uV has 1 samples; calibrating the threshold needs"):
        segment(np.zeros((1, 1)), FS)
    with pytest.raises(InvalidInputError, match=r"duration_s = 0\.0001 s is 0 sample\(s\) at 4000 Hz"):
        calibrate_threshold(X, FS, duration_s=1e-4)


@pytest.mark.parametrize("eps", ["x", None, True, 2j, -1.0, np.nan, np.inf])
@pytest.mark.parametrize("name", ["zc_eps_uV", "ssc_eps_uV"])
def test_feature_thresholds_must_be_numbers(name, eps):
    match = rf"{name} must be (a real number \(finite and ≥ 0 µV\)|finite and ≥ 0 µV), got"
    with pytest.raises(InvalidInputError, match=match):
        segment_features(X, **{name: eps})
    bad = X.copy()
    bad[5, 3] = np.nan  # the parameters are checked before the samples
    with pytest.raises(InvalidInputError, match=match):
        window_features(bad, FS, **{name: eps})


@pytest.mark.parametrize("name", ["zc_eps_uV", "ssc_eps_uV"])
def test_per_channel_thresholds_need_one_per_channel(name):
    with pytest.raises(InvalidInputError, match=rf"{name} has 1 values; emg_uV has 16 channels"):
        segment_features(X, **{name: [2.0]})
    with pytest.raises(InvalidInputError, match=rf"{name}\[1\] = -1\.0; every threshold must be finite"):
        window_features(X, FS, **{name: [2.0, -1.0]})
    with pytest.raises(
        InvalidInputError, match=rf"{name} must be a number ≥ 0 µV or a \(n_channels,\) array"
    ):
        segment_features(X, **{name: np.ones((2, 16))})


@pytest.mark.parametrize(
    ("names", "match"),
    [
        (5, "names must be a feature name or an iterable of them, got 5"),
        (None, "names must be a feature name or an iterable of them, got None"),
        ([["MAV"]], r"unknown feature name\(s\) \['MAV'\]; expected some of: MAV, WL"),
        ([1], r"unknown feature name\(s\) 1; expected some of"),
        ("", r"unknown feature name\(s\) ''"),
    ],
)
def test_feature_names_of_the_wrong_type(names, match):
    with pytest.raises(InvalidInputError, match=match):
        segment_features(X, names)
    with pytest.raises(InvalidInputError, match=match):
        window_features(X, FS, names=names)


@pytest.mark.parametrize("n", ["x", 1.5, True, -1])
def test_counts_must_be_integers(n):
    with pytest.raises(InvalidInputError, match="n_channels must be an integer ≥ 1"):
        feature_names(n_channels=n)
    with pytest.raises(InvalidInputError, match="n_samples must be an integer ≥ 0"):
        window_starts(n, FS)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"window_s": "x"}, "window_s must be a number > 0, got 'x'"),
        ({"window_s": 1e300}, "window_s is .* samples; at most"),
        ({"hold_s": -1.0}, r"hold_s must be finite and > 0 s and ≤ 1e\+06 s, got -1\.0"),
        ({"hold_s": 1e300}, r"hold_s must be finite and > 0 s and ≤ 1e\+06 s, got 1e\+300"),
        ({"min_duration_s": None}, "min_duration_s must be a real number .* got None of type NoneType"),
        ({"min_duration_s": np.nan}, "min_duration_s must be finite and ≥ 0 s"),
        ({"wave_ratio": "x"}, r"wave_ratio must be in \(0, 1\], got 'x'"),
        ({"wave_ratio": 0.0}, r"wave_ratio must be in \(0, 1\], got 0\.0"),
        ({"threshold_uV": "x"}, "threshold_uV must be a number > 0, got 'x'"),
        ({"calibration_s": 0.0}, "calibration_s must be finite and > 0"),
        (
            {"clip_uV": 5},
            r"clip_uV must be \(low, high\) µV with 0 < low ≤ high < inf, 'rest' or None; got 5",
        ),
        ({"clip_uV": (30.0,)}, r"clip_uV must be \(low, high\).*got \(30\.0,\)"),
        ({"clip_uV": ("a", "b")}, r"clip_uV must be \(low, high\)"),
        ({"clip_uV": (0.0, 100.0)}, r"clip_uV must be \(low, high\)"),
        ({"clip_uV": (30.0, np.inf)}, r"clip_uV must be \(low, high\)"),
    ],
)
def test_segment_checks_every_parameter_before_the_samples(kwargs, match):
    bad = X.copy()
    bad[5, 3] = np.nan
    with pytest.raises(InvalidInputError, match=match):
        segment(bad, FS, **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"order": "x"}, "order must be an integer ≥ 1, got 'x'"),
        ({"order": 1.5}, "order must be an integer ≥ 1, got 1.5"),
        ({"order": True}, "order must be an integer ≥ 1, got True"),
        ({"order": 50}, "order must be an integer ≥ 1, got 50; expected one in 1–20"),
        ({"band_hz": None}, r"band_hz must be a pair \(low_hz, high_hz\).*got None"),
        ({"band_hz": (1.0, 2.0, 3.0)}, r"band_hz must be a pair"),
        ({"band_hz": "ab"}, r"band_hz must be a pair"),
        ({"band_hz": ("x", None)}, "band_hz low edge must be a number > 0, got 'x'"),
        ({"band_hz": (1e-300, None)}, r"is not stable \(pole radius"),
        ({"notch_q": 1e300}, r"is not stable \(pole radius"),
        ({"notch_hz": "x"}, "notch_hz must be a number > 0"),
        ({"initial": ["zeros"]}, r"unknown initial \['zeros'\]; expected one of: first_sample, zeros"),
    ],
)
def test_filter_parameters(kwargs, match):
    bad = X.copy()
    bad[5, 3] = np.nan
    with pytest.raises(InvalidInputError, match=match):
        filter_emg(bad, FS, **kwargs)


@pytest.mark.parametrize(
    "emg",
    [X > 0, X.astype(object), X + 1j, X.astype(str), [[1.0, 2.0], [3.0]]],
    ids=["bool", "object", "complex", "str", "ragged"],
)
def test_samples_must_be_integers_or_reals(emg):
    match = r"(has dtype .*; expected integer or real|is not an array of samples)"
    for call in (*WHOLE_ARRAY.values(), *STREAM.values()):
        with pytest.raises(InvalidInputError, match=match):
            call(emg)


@pytest.mark.parametrize("shape", [(2, 500, 16), (1000,), (), (1000, 0)])
def test_samples_must_be_two_dimensional(shape):
    emg = np.zeros(shape)
    for call in (*WHOLE_ARRAY.values(), *STREAM.values()):
        with pytest.raises(InvalidInputError, match=r"must be \(n_samples, n_channels\) with ≥ 1 channel"):
            call(emg)


@pytest.mark.parametrize("value", [1e101, -1e300, np.finfo(np.float64).max])
def test_values_beyond_any_unit_of_semg_are_refused(value):
    x = X.copy()
    x[7, 2] = value
    match = r"emg_uV contains .* at sample 7, column 'ch2'; \|values\| above 1e\+100 are refused"
    with pytest.raises(InvalidInputError, match=match):
        segment_features(x)
    with pytest.raises(InvalidInputError, match=match):
        window_features(x, FS)
    with pytest.raises(InvalidInputError, match=r"sample 7, column 'ch2'; \|values\| above 1e\+100"):
        filter_emg(x, FS)
    x[7, 2] = 1e100  # the largest accepted value gives finite features
    assert np.all(np.isfinite(segment_features(x))) and np.all(np.isfinite(filter_emg(x, FS)))


def test_synthesis_rates_are_bounded():
    subject = SubjectModel.sample(0, 0)
    q = np.zeros((10, len(CANONICAL_JOINTS)))
    rng = np.random.default_rng(0)
    with pytest.raises(InvalidInputError, match=r"fs_joints = 1e-300 Hz is not a plausible sampling rate"):
        synthesize_emg(q, CANONICAL_JOINTS, 1e-300, subject, rng=rng)
    with pytest.raises(InvalidInputError, match=r"fs = 1e\+09 Hz is not a plausible sampling rate"):
        synthesize_emg(q, CANONICAL_JOINTS, 100.0, subject, rng=rng, fs=1e9)
