"""Recognizer(train_stride=k): a window-mode fit on every k-th window of each trial, its checks, the
automatic stride of `him train`, and model files written before the parameter."""

from __future__ import annotations

import numpy as np
import pytest

from him.errors import InvalidInputError
from him.recognition import Recognizer
from him.recognition.features import TrialData, window_matrix
from him.recognition.window_stride import (
    auto_train_stride,
    every_kth_window,
    kept_windows,
    window_counts,
)

FS = 1000.0


def _trials(n: int = 18, c: int = 4, length: int = 600) -> tuple[list[TrialData], np.ndarray]:
    rng = np.random.default_rng(5)
    trials, y = [], []
    for k in range(n):
        label = k % 3
        gains = 1.0 + label * np.arange(1, c + 1)
        samples = length + 50 * (k % 4)  # trials of 10 to 17 windows
        trials.append(TrialData((rng.normal(size=(samples, c)) * gains).astype(np.float32), FS))
        y.append(label)
    return trials, np.asarray(y)


def test_every_kth_window_keeps_the_first_window_of_each_trial_and_every_kth_after():
    stream = np.array([0, 0, 0, 0, 0, 1, 1, 2, 2, 2, 2])
    assert every_kth_window(stream, 2).tolist() == [0, 2, 4, 5, 7, 9]
    assert every_kth_window(stream, 5).tolist() == [0, 5, 7]
    assert every_kth_window(stream, 1).tolist() == list(range(11))
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(InvalidInputError, match="stride must be an integer >= 1"):
            every_kth_window(stream, bad)


def test_a_strided_fit_sees_exactly_the_kept_windows():
    trials, y = _trials()
    counts = window_counts(trials, 0.2, 0.05)
    W, owner = window_matrix(trials, 0.2, 0.05, zc_eps_uV=2.0, ssc_eps_uV=2.0)
    assert counts.tolist() == np.bincount(owner).tolist()
    for k in (1, 3, 4):
        model = Recognizer(modality="semg", mode="window", train_stride=k).fit(trials, y)
        assert model.pipeline_.named_steps["scale"].n_samples_seen_ == kept_windows(counts, k)
        keep = every_kth_window(owner, k)
        np.testing.assert_array_equal(model.pipeline_.named_steps["scale"].mean_, W[keep].mean(axis=0))
    every = Recognizer(modality="semg", mode="window").fit(trials, y)
    strided = Recognizer(modality="semg", mode="window", train_stride=4).fit(trials, y)
    assert every.score(trials, y) >= 0.9 and strided.score(trials, y) >= 0.9
    # stride 1 is the default fit, bit for bit
    one = Recognizer(modality="semg", mode="window", train_stride=1).fit(trials, y)
    np.testing.assert_array_equal(
        one.predict_windows(trials[0].emg_uV, FS), every.predict_windows(trials[0].emg_uV, FS)
    )


@pytest.mark.parametrize("bad", [0, -2, 1.5, True, "4", None])
def test_bad_strides_are_refused(bad):
    trials, y = _trials(6)
    with pytest.raises(InvalidInputError, match=r"train_stride must be an integer >= 1 \(every k-th window"):
        Recognizer(modality="semg", mode="window", train_stride=bad).fit(trials, y)


def test_a_stride_needs_the_window_mode():
    with pytest.raises(InvalidInputError, match="train_stride=2 subsamples the training windows; it needs"):
        Recognizer(modality="semg", mode="trial", train_stride=2).validate_params()
    Recognizer(modality="semg", mode="trial", train_stride=1).validate_params()


def test_the_automatic_stride_is_the_smallest_that_fits():
    assert auto_train_stride(np.full(300, 100), max_windows=20_000) == 2  # 30 000 > 20 000 >= 15 000
    assert auto_train_stride(np.full(300, 100), max_windows=30_000) == 1
    assert auto_train_stride(np.full(10, 7), max_windows=1) == 7  # one window a trial at most
    assert auto_train_stride(np.zeros(0, np.int64)) == 1
    assert kept_windows([10, 11, 1], 4) == 3 + 3 + 1


def test_a_trial_shorter_than_a_window_counts_none():
    short = TrialData(np.zeros((50, 4), np.float32), FS)
    assert window_counts([short, *_trials(1)[0]], 0.2, 0.05).tolist() == [0, 9]


def test_a_model_file_without_the_parameter_loads_with_every_window(tmp_path):
    from him.recognition.model_file import save_model

    trials, y = _trials(6)
    model = Recognizer(modality="semg", mode="window").fit(trials, y)
    settings = {
        k: v for k, v in model.get_params().items() if k not in ("kinect_params", "order", "train_stride")
    }
    settings.update(class_names=list(model.class_names_), n_channels=model.n_channels_, fs_hz=model.fs_)
    del model.__dict__["train_stride"]  # as a model file written before the parameter holds it
    path = tmp_path / "old.skops"
    save_model(model, path, settings)
    loaded = Recognizer.load(path)
    assert loaded.train_stride == 1 and loaded.get_params()["train_stride"] == 1
