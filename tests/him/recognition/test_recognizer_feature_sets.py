"""The recogniser with the feature sets of him.emg.feature_sets: columns, trial and window mode, files."""

from __future__ import annotations

import numpy as np
import pytest

from him.emg.feature_sets import feature_set_names, segment_feature_set, window_feature_set
from him.errors import InvalidInputError
from him.recognition import Recognizer
from him.recognition.emg_columns import emg_columns
from him.recognition.features import TrialData, emg_trial_features, window_matrix

FS = 1000.0


def _trials(n: int = 24, c: int = 4) -> tuple[list[TrialData], np.ndarray]:
    rng = np.random.default_rng(3)
    trials, y = [], []
    for k in range(n):
        label = k % 3
        gains = 1.0 + label * np.arange(1, c + 1)
        trials.append(TrialData((rng.normal(size=(400, c)) * gains).astype(np.float32), FS))
        y.append(label)
    return trials, np.asarray(y)


@pytest.mark.parametrize("spec", ["hudgins", "tdpsd+logvar", "ar4", "hjorth"])
def test_trial_features_are_the_sets_vectors(spec: str) -> None:
    trials, _ = _trials(4)
    X = emg_trial_features(trials, spec, zc_eps_uV=2.0, ssc_eps_uV=2.0)
    ref = np.vstack([segment_feature_set(t.emg_uV, spec, zc_eps_uV=2.0, ssc_eps_uV=2.0) for t in trials])
    np.testing.assert_array_equal(X, ref)
    assert X.shape[1] == len(emg_columns(spec, 4)) == len(feature_set_names(spec, 4))


def test_window_matrix_with_a_set_matches_window_feature_set() -> None:
    trials, _ = _trials(2)
    X, owner = window_matrix(trials, 0.2, 0.05, "tdpsd", zc_eps_uV=2.0, ssc_eps_uV=2.0)
    ref = window_feature_set(trials[1].emg_uV, FS, 0.2, 0.05, "tdpsd")
    np.testing.assert_array_equal(X[owner == 1], ref)


def test_paper_set_equals_the_default_names() -> None:
    trials, y = _trials()
    a = Recognizer(modality="semg", emg_features="paper").fit(trials, y)
    b = Recognizer(modality="semg").fit(trials, y)
    np.testing.assert_array_equal(
        a.pipeline_.named_steps["features"].transform(trials),
        b.pipeline_.named_steps["features"].transform(trials),
    )


def test_window_model_with_a_set_round_trips_through_its_file(tmp_path) -> None:
    trials, y = _trials()
    r = Recognizer(modality="semg", mode="window", emg_features="hudgins+ar4").fit(trials, y)
    names = r.pipeline_.named_steps["features"].get_feature_names_out()
    assert list(names[:4]) == ["MAV_ch0", "MAV_ch1", "MAV_ch2", "MAV_ch3"] and names[-1] == "AR4_ch3"
    labels = r.predict_windows(trials[0].emg_uV, FS)
    assert r.predict_window(trials[0].emg_uV[:200]) == labels[0]
    r.save(tmp_path / "m.skops")
    back = Recognizer.load(tmp_path / "m.skops")
    assert back.emg_features == "hudgins+ar4"
    np.testing.assert_array_equal(back.predict_windows(trials[0].emg_uV, FS), labels)


@pytest.mark.parametrize(
    ("value", "needle"),
    [
        ("bogus", "unknown feature set 'bogus'"),
        ("ar4+ar4", "ar4"),
        (3, "emg_features must be"),
        (("XX",), "XX"),
    ],
)
def test_bad_feature_sets_are_refused_by_name(value: object, needle: str) -> None:
    trials, y = _trials(6)
    with pytest.raises(InvalidInputError, match=None) as err:
        Recognizer(modality="semg", emg_features=value).fit(trials, y)
    assert needle in str(err.value)


def test_a_model_refuses_another_rate_or_channel_count() -> None:
    trials, y = _trials()
    r = Recognizer(modality="semg", emg_features="logvar").fit(trials, y)
    with pytest.raises(InvalidInputError, match="1000 Hz, got 2000 Hz"):
        r.predict([trials[0]._replace(fs=2000.0)])
    with pytest.raises(InvalidInputError, match="expected 4 channels, got 3"):
        r.predict([trials[0]._replace(emg_uV=trials[0].emg_uV[:, :3])])
