"""Cross-session adaptation (``adapt``, ``calibration_reps``): the calibration trials, the matrices each
adaptation standardises, the experiment's test sets, and the refusals."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from recognition_fixtures import make_recording

from him.data import Recording
from him.errors import InvalidInputError
from him.evaluation import ExperimentConfig, run_experiment
from him.evaluation.adaptation import adapted_matrices, calibration_folds, split_calibration
from him.evaluation.protocols import Fold
from him.evaluation.records import TrialTable

FAST = {
    "protocols": ("cross-session",),
    "modalities": ("semg",),
    "classifiers": ("adag", "lda"),
    "n_orders": 0,
}


def _table() -> TrialTable:
    """One subject, sessions 1 and 2, motions 0-1, repetitions 0-2 listed out of order."""
    motion = np.array([0, 1, 0, 1, 0, 1] * 2)
    rep = np.array([2, 0, 0, 2, 1, 1] * 2)
    session = np.repeat([1, 2], 6)
    return TrialTable(np.zeros(12, np.int64), motion, rep, session)


def test_calibration_trials_are_the_first_repetitions_of_each_motion() -> None:
    table = _table()
    test = np.arange(6, 12)
    cal, rest = split_calibration(table, test, 1)
    assert cal.tolist() == [7, 8]  # motion 1 repetition 0, motion 0 repetition 0
    assert rest.tolist() == [6, 9, 10, 11]
    cal, rest = split_calibration(table, test, 2)
    assert cal.tolist() == [7, 8, 10, 11] and rest.tolist() == [6, 9]
    cal, rest = split_calibration(table, test, 0)
    assert cal.size == 0 and rest.tolist() == test.tolist()
    with pytest.raises(
        InvalidInputError,
        match=r"calibration_reps=3 sets aside .* subject 0, session 2 has 3 trial\(s\) of motion 0, leaving "
        r"none to test; choose calibration_reps < 3",
    ):
        split_calibration(table, test, 3)


def test_folds_leave_the_calibration_trials_out_of_the_test_and_a_recalibration_trains_on_them() -> None:
    table = _table()
    fold = Fold(0, 0, np.arange(6), np.arange(6, 12), 1, 2)
    (f,) = calibration_folds([fold], table, "none", 1)
    assert f.train.tolist() == list(range(6)) and f.test.tolist() == [6, 9, 10, 11]
    (f,) = calibration_folds([fold], table, "recalibrate", None)  # K = 1 by default
    assert f.train.tolist() == [0, 1, 2, 3, 4, 5, 7, 8] and f.calibration.tolist() == [7, 8]
    (f,) = calibration_folds([fold], table, "rescale", None)  # K = 0: every test trial, unlabelled
    assert f.train.tolist() == list(range(6))
    assert f.test.tolist() == f.calibration.tolist() == list(range(6, 12))


def _z(X: np.ndarray, ref: np.ndarray) -> np.ndarray:
    return (X - ref.mean(0)) / ref.std(0)


def test_each_adaptation_standardises_on_the_rows_it_names() -> None:
    rng = np.random.default_rng(0)
    X = rng.normal(0, 1, (12, 3))
    X[6:] = X[6:] * [3.0, 0.5, 2.0] + 10.0  # session 2: shifted and rescaled
    table = _table()
    fold = Fold(0, 0, np.arange(6), np.arange(6, 12), 1, 2)
    rows = np.asarray  # trial mode: a trial is its own row
    Xtr, (Xte,) = adapted_matrices(X, rows, [fold], "none")
    assert np.allclose(Xtr, _z(X[:6], X[:6])) and np.allclose(Xte, _z(X[6:], X[:6]))
    (f,) = calibration_folds([fold], table, "rescale", 0)
    Xtr, (Xte,) = adapted_matrices(X, rows, [f], "rescale")
    assert np.allclose(Xtr, _z(X[:6], X[:6])) and np.allclose(Xte, _z(X[6:], X[6:]))
    (f,) = calibration_folds([fold], table, "rescale", 1)
    Xtr, (Xte,) = adapted_matrices(X, rows, [f], "rescale")
    assert np.allclose(Xte, _z(X[[6, 9, 10, 11]], X[[7, 8]]))
    (f,) = calibration_folds([fold], table, "recalibrate", 1)
    Xtr, (Xte,) = adapted_matrices(X, rows, [f], "recalibrate")
    pooled = X[[0, 1, 2, 3, 4, 5, 7, 8]]
    assert np.allclose(Xtr, _z(pooled, pooled)) and np.allclose(Xte, _z(X[[6, 9, 10, 11]], pooled))
    (f,) = calibration_folds([fold], table, "rescale+recalibrate", 1)
    Xtr, (Xte,) = adapted_matrices(X, rows, [f], "rescale+recalibrate")
    assert np.allclose(Xtr[:6], _z(X[:6], X[:6])) and np.allclose(Xtr[6:], _z(X[[7, 8]], X[[7, 8]]))
    assert np.allclose(Xte, _z(X[[6, 9, 10, 11]], X[[7, 8]]))


def _session(subject: int, number: int, gain: np.ndarray) -> Recording:
    """A session whose channels are scaled by ``gain`` (a new day's electrode contact)."""
    rec = make_recording(subject + 10 * number, motions=3, reps=4, frames=False, trial_s=0.3, rest_s=0.1)
    attrs = {**rec.attrs, "session": number}
    emg = np.clip(np.round(rec.emg * gain), -32768, 32767).astype(np.int16)
    return dataclasses.replace(rec, subject_id=subject, emg=emg, attrs=attrs)


@pytest.fixture(scope="module")
def shifted() -> list[Recording]:
    gain = np.array([4.0, 0.25, 3.0, 0.3, 2.5, 0.4, 1.0, 1.0])
    return [_session(s, k, gain if k == 2 else np.ones(8)) for s in (0, 1) for k in (1, 2)]


@pytest.mark.slow
def test_rescale_undoes_a_channel_gain_shift_and_calibration_trials_are_never_tested(shifted) -> None:
    runs = {
        (a, k): run_experiment(shifted, ExperimentConfig(adapt=a, calibration_reps=k, **FAST))
        for a, k in [("none", 0), ("rescale", 0), ("none", 1), ("recalibrate", 1)]
    }
    assert runs[("rescale", 0)].accuracy("cross-session", "semg", "lda") > runs[("none", 0)].accuracy(
        "cross-session", "semg", "lda"
    )
    t = runs[("none", 0)].trials
    every = runs[("none", 0)].decisions("cross-session", "semg", "adag").trial
    assert every.size == 2 * 12 and (t.sessions[every] == 2).all()
    for key in [("none", 1), ("recalibrate", 1)]:
        for c in ("adag", "lda"):
            d = runs[key].decisions("cross-session", "semg", c).trial
            assert d.size == 2 * 9 and (t.repetition[d] > 0).all()  # repetition 0 calibrates
    assert runs[("recalibrate", 1)].config.adapt == "recalibrate"


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"adapt": "zscore"}, r"unknown adapt 'zscore'; expected one of: none, rescale, recalibrate, "),
        ({"calibration_reps": -1}, r"calibration_reps must be None or an integer >= 0 .*, got -1"),
        ({"calibration_reps": True}, r"calibration_reps must be None or an integer >= 0 .*, got True"),
        ({"calibration_reps": 1.5}, r"calibration_reps must be None or an integer >= 0 .*, got 1.5"),
        ({"adapt": "recalibrate", "calibration_reps": 0}, r"needs calibration_reps >= 1 .*, got 0"),
    ],
)
def test_bad_adaptation_values_are_refused(kwargs, message) -> None:
    with pytest.raises(InvalidInputError, match=message):
        ExperimentConfig(**{**FAST, **kwargs})


def test_adaptation_needs_the_cross_session_protocol_alone() -> None:
    with pytest.raises(
        InvalidInputError,
        match=r"adapt='rescale' adapts to a new session of the cross-session protocol; run "
        r"protocols=\('cross-session',\) \(--protocol cross-session\) alone, got protocols within, "
        r"cross-session",
    ):
        ExperimentConfig(protocols=("within", "cross-session"), adapt="rescale")
    with pytest.raises(InvalidInputError, match=r"calibration_reps=1 adapts to a new session"):
        ExperimentConfig(protocols=("loso",), calibration_reps=1)


def test_a_test_session_with_too_few_repetitions_is_refused(shifted) -> None:
    with pytest.raises(InvalidInputError, match=r"subject 0, session 2 has 4 trial\(s\) of motion 0"):
        run_experiment(shifted, ExperimentConfig(adapt="recalibrate", calibration_reps=4, **FAST))


def test_the_report_title_states_the_adaptation_and_the_calibration_trials():
    from him.evaluation.report_markdown import protocol_title
    from him.evaluation.results import ExperimentConfig

    plain = protocol_title("cross-session", ExperimentConfig(protocols=("cross-session",)))
    assert "adaptation" not in plain
    cfg = ExperimentConfig(protocols=("cross-session",), adapt="recalibrate")
    title = protocol_title("cross-session", cfg)
    assert "adaptation recalibrate" in title and "first 1 repetition(s)" in title and "not tested" in title
    cfg = ExperimentConfig(protocols=("cross-session",), adapt="rescale")
    assert "unlabelled windows)" in protocol_title("cross-session", cfg)
