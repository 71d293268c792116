"""Defaults that work in any unit: segmenting a recording from its rest, and ZC/SSC thresholds "auto"."""

from __future__ import annotations

import numpy as np
import pytest

from him.data import Recording, make_trials
from him.emg.features import ZC_EPS_UV, eps_from_rest, segment_features
from him.emg.filters import filter_emg
from him.emg.segmentation import segment
from him.errors import InvalidInputError
from him.recognition.features import emg_trial_features, window_matrix
from him.recognition.recognizer import Recognizer
from him.recognition.trials import recording_unit, segment_recording, trials_from_recording

FS = 1000.0


def session(
    *, scale_uV: float = 1.0, unit: str | None = "counts", gain: float = 1.0, seed: int = 0
) -> Recording:
    """8 channels at 1 kHz: 3 s of rest, then 12 trials of 1.5 s (3 motions) with 2 s of rest between;
    rest noise of 3 counts per channel, motions of 25–60 counts; labels follow the trials."""
    rng = np.random.default_rng(seed)
    patterns = np.random.default_rng(99).uniform(25.0, 60.0, (3, 8))
    n_trial, n_rest, lead = 1500, 2000, 3000
    n = lead + 12 * (n_trial + n_rest)
    x = rng.normal(0.0, 3.0, (n, 8))
    label = np.full(n, -1, np.int16)
    trial = np.full(n, -1, np.int16)
    starts = lead + np.arange(12) * (n_trial + n_rest)
    motions = np.arange(12) % 3
    for i, (a, m) in enumerate(zip(starts, motions, strict=True)):
        x[a : a + n_trial] += rng.normal(0.0, 1.0, (n_trial, 8)) * patterns[m]
        label[a : a + n_trial], trial[a : a + n_trial] = m, i
    trials = make_trials(starts, starts + n_trial, motions, np.arange(12) // 3)
    attrs = {} if unit is None else {"emg_unit": unit}
    emg = np.round(x * gain).astype(np.int16)
    return Recording(0, FS, emg, scale_uV, label, trial, trials, attrs=attrs)


def test_the_unit_of_a_recording():
    assert recording_unit(session(unit="uV")) == "uV"
    assert recording_unit(session(unit="counts")) == "counts"
    assert recording_unit(session(unit=None)) == "uV"
    legacy = session(unit=None)
    legacy.attrs["emg_units"] = "raw Myo counts (signed 8-bit); unit not stated"
    assert recording_unit(legacy) == "counts"
    bad = session(unit=None)
    bad.attrs["emg_unit"] = "mV"
    with pytest.raises(InvalidInputError, match="unknown emg_unit 'mV'; expected one of: uV, counts"):
        segment_recording(bad)


def test_counts_segment_with_defaults_and_the_muV_clip_would_miss_them():
    rec = session()
    found = segment_recording(rec)
    assert len(found) == 12
    starts = rec.trials["start"]
    assert all(abs(s.start - a) < 200 for s, a in zip(found, starts, strict=True))
    # the same samples read as µV: the paper's clip (30–100 µV · √8) lies above these motions
    assert len(segment_recording(session(unit="uV"))) < 12


def test_the_same_signal_in_counts_scaled_by_1000_gives_the_same_segments():
    small, large = session(), session(scale_uV=1000.0)
    a, b = segment_recording(small), segment_recording(large)
    assert [s[:2] for s in a] == [s[:2] for s in b]
    # counts 8 times larger (rounded again to whole counts): the same segments to a few ms
    eight = segment_recording(session(gain=8.0))
    assert len(eight) == len(a)
    assert max(abs(p.start - q.start) + abs(p.stop - q.stop) for p, q in zip(eight, a, strict=True)) <= 50


def test_sum_first_high_pass_equals_the_per_channel_path_in_muV():
    rec = session(unit="uV", gain=8.0)  # 24 µV of rest noise per channel, motions of 200–480 µV
    per_channel = segment(filter_emg(rec.emg_uV(), rec.fs, (20.0, None), notch_hz=None), rec.fs)
    assert len(per_channel) == 12
    assert segment_recording(rec, rest="start") == per_channel
    assert segment_recording(rec) == per_channel  # the rest's Eq. 12 is below the µV clip here too


def test_trials_from_segmentation_take_given_segments_and_carry_the_rest_rms():
    rec = session()
    segs = segment_recording(rec)
    ts = trials_from_recording(rec, source="segmentation", segments=segs[:5])
    assert len(ts.trials) == 5 and ts.labels.tolist() == [0, 1, 2, 0, 1]
    assert ts.trials[0].emg_uV.dtype == np.float32
    np.testing.assert_array_equal(ts.trials[1].emg_uV, rec.emg_uV()[segs[1].start : segs[1].stop])
    rms = ts.trials[0].rest_rms_uV
    assert rms.shape == (8,) and np.all((2.5 < rms) & (rms < 3.5))  # 3 counts, high-passed
    assert trials_from_recording(session(unit="uV")).trials[0].rest_rms_uV is None
    with pytest.raises(InvalidInputError, match="segments are the trials of source='segmentation'"):
        trials_from_recording(rec, segments=segs)


def test_auto_thresholds_are_the_muV_default_in_muV_and_follow_the_rest_in_counts():
    uv = trials_from_recording(session(unit="uV")).trials
    np.testing.assert_array_equal(
        emg_trial_features(uv), emg_trial_features(uv, zc_eps_uV=2.0, ssc_eps_uV=2.0)
    )
    counts = trials_from_recording(session()).trials
    eps = eps_from_rest(counts[0].rest_rms_uV)
    want = segment_features(counts[0].emg_uV, zc_eps_uV=eps, ssc_eps_uV=eps)
    np.testing.assert_array_equal(emg_trial_features(counts[:1]), want[None])
    # relative to the rest, ZC and SSC hardly change when the counts are 8 times larger (rounded to whole
    # counts again)
    big = trials_from_recording(session(gain=8.0)).trials
    f, g = emg_trial_features(counts), emg_trial_features(big)
    zc_ssc = slice(4 * 8, 6 * 8)
    assert np.abs(g[:, zc_ssc] / f[:, zc_ssc] - 1.0).max() < 0.05
    w_auto, _ = window_matrix(counts[:2], 0.2, 0.05)
    w_eps, _ = window_matrix(counts[:2], 0.2, 0.05, zc_eps_uV=eps, ssc_eps_uV=eps)
    np.testing.assert_array_equal(w_auto, w_eps)


def test_recognizer_fits_auto_thresholds_once_and_keeps_them(tmp_path):
    ts = trials_from_recording(session())
    model = Recognizer(modality="semg", mode="window").fit(ts.trials, ts.labels)
    feats = model.pipeline_.named_steps["features"]
    rms = np.median([t.rest_rms_uV for t in ts.trials], axis=0)
    np.testing.assert_array_equal(feats.zc_eps_, eps_from_rest(rms))
    window = ts.trials[0].emg_uV[:200]
    np.testing.assert_array_equal(
        model.window_vector(window),
        segment_features(window, zc_eps_uV=feats.zc_eps_, ssc_eps_uV=feats.ssc_eps_),
    )
    model.save(tmp_path / "m.skops")
    back = Recognizer.load(tmp_path / "m.skops")
    assert back.zc_eps_uV == "auto"
    np.testing.assert_array_equal(back.pipeline_.named_steps["features"].ssc_eps_, feats.ssc_eps_)
    np.testing.assert_array_equal(back.predict(ts.trials), model.predict(ts.trials))
    uv = trials_from_recording(session(unit="uV", gain=8.0))
    in_uv = Recognizer(modality="semg").fit(uv.trials, uv.labels).pipeline_.named_steps["features"]
    assert in_uv.zc_eps_ == ZC_EPS_UV and in_uv.ssc_eps_ == ZC_EPS_UV
    with pytest.raises(InvalidInputError, match=r"zc_eps_uV must be a number >= 0, got 'x' \(or 'auto'\)"):
        Recognizer(zc_eps_uV="x").fit(uv.trials, uv.labels)


def test_online_recognizer_clips_by_the_unit_of_a_replayed_recording():
    from him.emg.envelope import REST_CLIP, THRESHOLD_RANGE_UV, calibrate_threshold
    from him.stream import OnlineRecognizer, ReplaySource

    rec = session()
    ts = trials_from_recording(rec)
    model = Recognizer(modality="semg", mode="window").fit(ts.trials, ts.labels)
    first = filter_emg(rec.emg_uV()[:3000], rec.fs, (20.0, None), notch_hz=None)
    cases = ((REST_CLIP, rec, "auto"), (THRESHOLD_RANGE_UV, session(unit="uV"), "auto"), (None, rec, None))
    for clip, record, asked in cases:
        online = OnlineRecognizer(model, clip_uV=asked)
        source = ReplaySource(record, realtime=False, stop_s=3.5)
        online.check_source(source)
        for chunk in source:
            online.update(chunk)
        assert online.threshold_uV_ == pytest.approx(calibrate_threshold(first, rec.fs, clip_uV=clip))
