"""Bad input to the recogniser: out-of-range sEMG, labels, unfitted models, colour missing at predict
time, parameters, and model files that cannot be written."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import pytest
from recognition_fixtures import make_recording
from sklearn.exceptions import NotFittedError

from him.depth.features import KinectFeatureParams
from him.errors import HimError, InvalidInputError, NotFittedYetError
from him.recognition.checks import EMG_LIMIT_UV
from him.recognition.features import TrialData, TrialFeatures, trials_from_recording
from him.recognition.recognizer import Recognizer


@pytest.fixture(scope="module")
def session() -> tuple[list[TrialData], np.ndarray]:
    ts = trials_from_recording(make_recording(0, motions=3, reps=5))
    return ts.trials, ts.labels


@pytest.fixture(scope="module")
def window_model(session) -> Recognizer:
    trials, y = session
    return Recognizer("semg", mode="window").fit(trials, y)


# -- the physical range of sEMG ---------------------------------------------------------------------
@pytest.mark.parametrize("value", [1e30, -1e30, 2e6, -1.0000001e6])
def test_predict_window_refuses_values_beyond_the_physical_bound(window_model, value: float) -> None:
    w = np.zeros((200, 8))
    w[17, 5] = value
    with pytest.raises(
        InvalidInputError, match=r"emg_uV is .* µV at sample 17, column 'ch5'; beyond ±1e\+06 µV"
    ):
        window_model.predict_window(w)
    with pytest.raises(InvalidInputError, match="at sample 17, column 'ch5'; beyond"):
        window_model.predict_windows(np.vstack([w, np.zeros((100, 8))]), 1000.0)


def test_predict_window_accepts_values_up_to_the_bound(window_model) -> None:
    w = np.zeros((200, 8))
    w[3, 1] = EMG_LIMIT_UV
    assert window_model.predict_window(w) in window_model.classes_


def test_fit_and_predict_refuse_out_of_range_trials(session) -> None:
    trials, y = session
    bad = trials[2].emg_uV.copy()
    bad[5, 3] = 1e9
    hostile = [*trials[:2], trials[2]._replace(emg_uV=bad), *trials[3:]]
    with pytest.raises(InvalidInputError, match=r"trial 2: emg_uV is 1e\+09 µV at sample 5, column 'ch3'"):
        Recognizer("semg").fit(hostile, y)
    model = Recognizer("semg").fit(trials, y)
    with pytest.raises(InvalidInputError, match=r"trial 2: emg_uV is 1e\+09 µV"):
        model.predict(hostile)


@pytest.mark.parametrize("emg", [np.full((200, 8), "a"), np.zeros((200, 8), complex)])
def test_predict_window_refuses_non_real_input(window_model, emg: np.ndarray) -> None:
    with pytest.raises(InvalidInputError, match="emg_uV must be numeric, got dtype"):
        window_model.predict_window(emg)


# -- labels -------------------------------------------------------------------------------------
@pytest.mark.parametrize("classifier", ["adag", "dag", "ovo", "ovr", "knn", "fcm"])
def test_string_labels_work_end_to_end(session, tmp_path: Path, classifier: str) -> None:
    trials, y = session
    names = np.array(["pinch", "squeeze", "twiddle"])[y]
    params = {"random_state": 0} if classifier == "fcm" else None
    model = Recognizer("semg", classifier, classifier_params=params).fit(trials, names.tolist())
    assert model.classes_.tolist() == ["pinch", "squeeze", "twiddle"]
    assert model.class_names_ == ["pinch", "squeeze", "twiddle"]
    assert model.score(trials, names) >= 0.6
    model.save(tmp_path / "m.skops")
    back = Recognizer.load(tmp_path / "m.skops")
    np.testing.assert_array_equal(back.predict(trials), model.predict(trials))


def test_string_labels_in_window_mode(session) -> None:
    trials, y = session
    names = np.array(["a", "b", "c"], dtype=object)[y]
    model = Recognizer("semg", mode="window").fit(trials, names)
    assert model.predict_window(trials[1].emg_uV[:200]) == "b"
    assert model.score(trials, names) >= 0.9


def test_whole_float_labels_are_read_as_motion_ids(session) -> None:
    trials, y = session
    model = Recognizer("semg").fit(trials, y.astype(float))
    assert model.classes_.dtype == np.int64 and model.class_names_ == ["pinch", "dynamic_tripod", "squeeze"]


@pytest.mark.parametrize(
    ("labels", "message"),
    [
        (
            lambda y: y + 0.5,
            r"y holds 0.5 at index 0; labels must be integer motion ids or class-name strings",
        ),
        (lambda y: np.where(y == 1, np.nan, y), r"y holds nan at index 1"),
        (lambda y: np.where(y == 2, np.inf, y), r"y holds inf at index 2"),
        (lambda y: y.astype(float) * 1e300, r"y holds 1e\+300 at index 1"),
        (lambda y: y > 0, "y has dtype bool"),
        (lambda y: y.astype(complex), "y has dtype complex128"),
        (lambda y: np.array([*["a"] * 7, *[1] * 8], dtype=object), "y mixes strings and numbers"),
        (lambda y: np.array([None] * 15, dtype=object), r"y holds None at index 0 \(a NoneType\)"),
        (lambda y: y[:-1], r"y must have shape \(15,\) to match X, got \(14,\)"),
    ],
)
def test_bad_labels_are_refused_up_front(session, labels, message: str) -> None:
    trials, y = session
    with pytest.raises(InvalidInputError, match=message):
        Recognizer("semg").fit(trials, labels(y))


# -- unfitted models ----------------------------------------------------------------------------
@pytest.mark.parametrize(
    "call",
    [
        lambda m, t: m.predict(t),
        lambda m, t: m.score(t, np.zeros(len(t), int)),
        lambda m, t: m.predict_window(t[0].emg_uV[:200]),
        lambda m, t: m.predict_windows(t[0].emg_uV, 1000.0),
        lambda m, t: m.save("never.skops"),
    ],
    ids=["predict", "score", "predict_window", "predict_windows", "save"],
)
def test_unfitted_recognizer_raises_not_fitted_yet(session, call) -> None:
    trials, _ = session
    with pytest.raises(NotFittedYetError, match="this Recognizer is not fitted yet; call fit") as info:
        call(Recognizer("semg", mode="window"), trials)
    assert isinstance(info.value, NotFittedError) and isinstance(info.value, HimError)
    assert not Path("never.skops").exists()


def test_unfitted_trial_features_raise_not_fitted_yet(session) -> None:
    with pytest.raises(NotFittedError, match="TrialFeatures is not fitted yet"):
        TrialFeatures("semg").transform(session[0])


# -- colour -------------------------------------------------------------------------------------
def _with_colour(t: TrialData) -> TrialData:
    """The trial with colour crops: skin where the hand is (depth < 900 mm), blue elsewhere."""
    hand = t.depth < 900
    rgb = np.empty((*t.depth.shape, 3), np.uint8)
    rgb[...] = (40, 60, 200)
    rgb[hand] = (200, 140, 110)
    return t._replace(rgb=rgb)


@pytest.mark.parametrize("modality", ["hybrid", "kinect"])
def test_colour_model_refuses_trials_without_colour(session, modality: str) -> None:
    trials, y = session
    colour = [_with_colour(t) for t in trials]
    model = Recognizer(modality, "ovo").fit(colour, y)
    assert model.pipeline_.named_steps["features"].uses_rgb_
    assert model.score(colour, y) == 1.0
    with pytest.raises(
        InvalidInputError,
        match=f"trial 1 has 2 depth frame.* rgb=None, while this {modality} model was fitted",
    ):
        model.predict([colour[0], trials[1]])


def test_depth_model_ignores_colour_and_semg_needs_none(session) -> None:
    trials, y = session
    colour = [_with_colour(t) for t in trials]
    depth = Recognizer("kinect", "ovo").fit(trials, y)
    assert not depth.pipeline_.named_steps["features"].uses_rgb_
    np.testing.assert_array_equal(depth.predict(colour), depth.predict(trials))
    semg = Recognizer("semg").fit(colour, y)
    np.testing.assert_array_equal(semg.predict(trials), semg.predict(colour))


def test_training_trials_mixing_colour_and_depth_alone_are_refused(session) -> None:
    trials, y = session
    mixed = [_with_colour(t) if i % 2 else t for i, t in enumerate(trials)]
    with pytest.raises(
        InvalidInputError, match=r"7 training trial\(s\) have colour crops and 8 \(trial 0, 2"
    ):
        Recognizer("hybrid").fit(mixed, y)


# -- parameters ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"C": 0}, "C must be finite and > 0, got 0"),
        ({"C": -1.0}, "C must be finite and > 0, got -1.0"),
        ({"C": float("nan")}, "C must be finite and > 0, got nan"),
        ({"C": "1"}, "C must be a number > 0, got '1'"),
        ({"gamma": -0.1}, "gamma must be finite and > 0, got -0.1"),
        ({"gamma": "big"}, "gamma must be a number > 0, 'scale' or 'auto', got 'big'"),
        ({"mode": "window", "window_s": 0.0}, "window_s must be finite and > 0, got 0.0"),
        ({"step_s": float("inf")}, "step_s must be finite and > 0, got inf"),
        ({"zc_eps_uV": -1.0}, "zc_eps_uV must be finite and >= 0, got -1.0"),
        ({"ssc_eps_uV": "x"}, "ssc_eps_uV must be a number >= 0, got 'x'"),
        ({"emg_features": "MAV"}, "'MAV' is a Table 2 name: pass"),
        (
            {"kinect_params": {"n_sectors": 12}},
            "kinect_params must be a KinectFeatureParams or None, got dict",
        ),
        ({"classifier_params": [("C", 1)]}, "classifier_params must be a dict or None, got list"),
        ({"class_names": "abc"}, "class_names must be a sequence of strings or None, got 'abc'"),
        ({"class_names": [1, 2, 3]}, r"class_names must be a sequence of strings or None, got \[1, 2, 3\]"),
        ({"class_names": 7}, "class_names must be a sequence of strings or None, got 7"),
    ],
)
def test_bad_parameters_are_refused_before_features(session, monkeypatch, params: dict, message: str) -> None:
    trials, y = session

    def never(*args, **kwargs):
        raise AssertionError("features were computed before the parameters were checked")

    monkeypatch.setattr("him.recognition.features.emg_trial_features", never)
    monkeypatch.setattr("him.recognition.features.kinect_trial_features", never)
    model = Recognizer(**{"modality": "semg", **params})
    with pytest.raises(InvalidInputError, match=message):
        model.validate_params()
    with pytest.raises(InvalidInputError, match=message):
        model.fit(trials, y)


def test_valid_parameters_pass(session) -> None:
    Recognizer(
        "hybrid", "knn", gamma=0.5, kinect_params=KinectFeatureParams(), class_names=("a",)
    ).validate_params()


# -- saving -------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def fitted(session) -> Recognizer:
    trials, y = session
    return Recognizer("semg", "ovo").fit(trials, y)


def test_save_errors_name_the_target(fitted: Recognizer, tmp_path: Path) -> None:
    (tmp_path / "dir.skops").mkdir()
    (tmp_path / "file").write_text("x")
    cases = {
        tmp_path / "dir.skops": "it is a directory; give a file name",
        tmp_path / "file" / "m.skops": "is a file, not a directory",
        tmp_path / "file" / "deeper" / "m.skops": f"{tmp_path / 'file'} is a file, not a directory",
        tmp_path / "absent" / "m.skops": "does not exist",
    }
    for target, why in cases.items():
        with pytest.raises(InvalidInputError, match=f"cannot write {target}: .*{why}") as info:
            fitted.save(target)
        assert ".tmp" not in str(info.value)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dir.skops", "file"]


def _sys_is_read_only() -> bool:
    try:
        fd, name = tempfile.mkstemp(dir="/sys")
    except OSError:
        return True
    os.close(fd)
    os.unlink(name)
    return False


@pytest.mark.skipif(not _sys_is_read_only(), reason="needs a directory no one can create files in (/sys)")
def test_save_into_an_unwritable_directory_names_the_target(fitted: Recognizer) -> None:
    with pytest.raises(
        InvalidInputError, match=r"cannot write /sys/m\.skops: no new file can be created in /sys"
    ):
        fitted.save("/sys/m.skops")


def test_save_replaces_an_existing_model(fitted: Recognizer, tmp_path: Path) -> None:
    target = tmp_path / "m.skops"
    target.write_text("old")
    fitted.save(target)
    assert Recognizer.load(target).classes_.tolist() == [0, 1, 2]
    assert [p.name for p in tmp_path.iterdir()] == ["m.skops"]
