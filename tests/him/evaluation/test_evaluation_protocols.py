"""Cross-session protocol, window mode with its vote, class names and the report's intervals."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from recognition_fixtures import make_recording

from him.data import Recording, manifest_entry, write_manifest, write_recording
from him.errors import InvalidInputError
from him.evaluation import ExperimentConfig, ExperimentResult, run_experiment, write_report
from him.evaluation.report import render_markdown
from him.motions import MOTION_NAMES

FAST = {"modalities": ("semg",), "classifiers": ("adag", "lda"), "n_orders": 0}
NAMES = ["rest", "flexion", "extension", "fist"]


def session(subject: int, number: int, *, reps: int = 3, names: bool = True, **kw) -> Recording:
    """Subject ``subject``'s session ``number``: the motions' patterns are shared, the channel gains
    differ from session to session (the electrode shift of a new day)."""
    rec = make_recording(subject + 10 * number, motions=3, reps=reps, frames=False, **kw)
    trials = rec.trials.copy()
    trials["motion"] += 1  # ids 1..3 name NAMES[1:], as an imported Myo recording's gestures do
    label = np.where(rec.emg_label >= 0, rec.emg_label + 1, rec.emg_label).astype(np.int16)
    attrs = {**rec.attrs, "session": number, **({"class_names": NAMES} if names else {})}
    return dataclasses.replace(rec, subject_id=subject, trials=trials, emg_label=label, attrs=attrs)


def write_sessions(directory: Path, recordings: list[Recording]) -> Path:
    directory.mkdir(parents=True)
    entries = []
    for rec in recordings:
        name = f"subject_{rec.subject_id:02d}_s{rec.attrs['session']}.h5"
        entries.append(manifest_entry(write_recording(directory / name, rec, compression=None), rec))
    write_manifest(directory, entries, preset="tiny", seed=0, generator_version="test")
    return directory


@pytest.fixture(scope="module")
def sessions_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    recs = [session(s, k) for s in (0, 1) for k in (1, 2, 3)] + [session(2, 1)]
    return write_sessions(tmp_path_factory.mktemp("data") / "sessions", recs)


@pytest.fixture(scope="module")
def cross(sessions_dir: Path) -> ExperimentResult:
    return run_experiment(
        sessions_dir, ExperimentConfig(protocols=("cross-session", "within"), n_splits=3, **FAST)
    )


def test_cross_session_trains_on_the_first_session_and_tests_each_later_one(cross) -> None:
    t = cross.trials
    assert sorted(set(zip(t.subject.tolist(), t.sessions.tolist(), strict=True))) == [
        (0, 1), (0, 2), (0, 3), (1, 1), (1, 2), (1, 3), (2, 1)
    ]  # fmt: skip
    recs = [r for r in cross.records if r.protocol == "cross-session" and r.classifier == "adag"]
    assert sorted((r.test_subject, r.train_session, r.test_session) for r in recs) == [
        (0, 1, 2), (0, 1, 3), (1, 1, 2), (1, 1, 3)
    ]  # fmt: skip
    for r in recs:
        assert (t.subject[r.test_index] == r.test_subject).all()
        assert (t.sessions[r.test_index] == r.test_session).all()
        assert (r.train_s > 0) == (r.test_session == 2)  # one model of session 1 tests sessions 2 and 3
    pred = cross.predictions("cross-session", "semg", "adag")
    assert (pred[t.sessions == 1] == -1).all() and (pred[t.sessions > 1] >= 1).all()
    d = cross.decisions("cross-session", "semg", "adag")
    assert d.trial.size == 2 * 2 * 9  # 2 subjects × 2 later sessions × 9 trials
    pairs = cross.by_session_pair("cross-session", "semg", "adag")
    assert [(a, b, n) for a, b, _, n in pairs] == [(1, 2, 18), (1, 3, 18)]
    assert np.isnan(cross.per_subject("cross-session", "semg", "adag")[2])  # one session: not tested
    assert cross.accuracy("cross-session", "semg", "lda") >= 0.8


def test_every_ordered_pair_tests_each_session_once_per_other_session(sessions_dir) -> None:
    cfg = ExperimentConfig(protocols=("cross-session",), session_pairs="all", **FAST)
    r = run_experiment(sessions_dir, cfg)
    pairs = [(a, b) for a, b, _, _ in r.by_session_pair("cross-session", "semg", "adag")]
    assert pairs == [(1, 2), (1, 3), (2, 1), (2, 3), (3, 1), (3, 2)]
    d = r.decisions("cross-session", "semg", "adag")
    assert d.trial.size == 2 * 6 * 9
    assert np.array_equal(np.bincount(d.trial, minlength=r.trials.motion.size)[: 6 * 9], np.full(54, 2))
    with pytest.raises(InvalidInputError, match="a trial has several, so there is no one prediction"):
        r.predictions("cross-session", "semg", "adag")
    ci = r.interval("cross-session", "semg", "adag")
    assert (ci.n_decisions, ci.n_trials) == (108, 54) and ci.shown is ci.cluster


def test_cross_session_without_two_sessions_names_the_sessions_found(tmp_path) -> None:
    d = write_sessions(tmp_path / "one", [session(0, 1), session(4, 2)])
    with pytest.raises(
        InvalidInputError,
        match=r"cross-session needs a subject recorded in at least 2 sessions; sessions found per subject: "
        r"subject 0: session 1; subject 4: session 2 \(a recording's session is its attrs\['session'\]",
    ):
        run_experiment(d, ExperimentConfig(protocols=("cross-session",), **FAST))


def test_unknown_protocol_lists_the_valid_ones() -> None:
    with pytest.raises(
        InvalidInputError,
        match=r"unknown protocol\(s\) 'session'; expected some of: within, loso, cross-session$",
    ):
        ExperimentConfig(protocols=("within", "session"))
    with pytest.raises(InvalidInputError, match="unknown session_pairs 'last'; expected one of: first, all"):
        ExperimentConfig(session_pairs="last")


def test_class_names_of_the_recordings_name_the_classes(cross, tmp_path) -> None:
    assert cross.label_names == ["flexion", "extension", "fist"]
    out = write_report(cross, tmp_path / "report")
    text = (out / "report.md").read_text()
    assert "- Classes (id): flexion (1), extension (2), fist (3)." in text
    assert "## cross-session: train on each subject's first session, test on each later session" in text
    assert "| 1 | 2 |" in text and "| 1 | 3 |" in text  # the per-session-pair table
    data = json.loads((out / "results.json").read_text())
    assert data["class_names"] == ["flexion", "extension", "fist"]
    row = next(m for m in data["methods"] if (m["protocol"], m["classifier"]) == ("cross-session", "lda"))
    assert row["n_decisions"] == row["n_trials"] == 36 and row["ci95"]["method"] == "wilson"
    assert row["ci95"]["low"] <= row["accuracy"] <= row["ci95"]["high"]


def test_recordings_in_memory_are_a_data_set() -> None:
    recs = [session(0, 1, names=False), session(0, 2, names=False)]
    r = run_experiment(recs, ExperimentConfig(protocols=("cross-session",), **FAST))
    assert r.trials.class_names is None
    assert r.label_names == list(MOTION_NAMES[1:4])  # without class names: the ten motions' names
    with pytest.raises(InvalidInputError, match=r"recordings\[1\] is a str, expected a him.data.Recording"):
        run_experiment([recs[0], "subject_01.h5"], ExperimentConfig(**FAST))


@pytest.fixture(scope="module")
def windows(sessions_dir: Path) -> ExperimentResult:
    cfg = ExperimentConfig(protocols=("cross-session",), mode="window", window_s=0.2, step_s=0.05, **FAST)
    return run_experiment(sessions_dir, cfg)


def test_window_mode_decides_each_window_of_the_test_trials(windows) -> None:
    d = windows.decisions("cross-session", "semg", "adag")
    # a 0.6 s trial at 1000 Hz holds (600 - 200) / 50 + 1 = 9 windows of 0.2 s every 0.05 s
    assert d.trial.size == 36 * 9 and np.array_equal(np.bincount(d.trial)[d.trial], np.full(d.trial.size, 9))
    assert np.array_equal(d.y_true, windows.trials.motion[d.trial])
    ci = windows.interval("cross-session", "semg", "adag")
    assert (ci.n_decisions, ci.n_trials) == (324, 36) and ci.shown is ci.cluster
    text = render_markdown(windows)
    assert "window mode: one decision per 0.2 s window, one every 0.05 s inside each trial" in text
    assert "n = 324 windows / 36 trials" in text and "the bootstrap over trials" in text
    with pytest.raises(InvalidInputError, match="324 decisions about 36 trials"):
        windows.predictions("cross-session", "semg", "adag")


def test_window_vote_is_applied_within_each_trial(sessions_dir, windows) -> None:
    cfg = dataclasses.replace(windows.config, vote=9)
    voted = run_experiment(sessions_dir, cfg)
    raw = windows.decisions("cross-session", "semg", "lda")
    v = voted.decisions("cross-session", "semg", "lda")
    assert np.array_equal(raw.trial, v.trial)
    first = np.r_[True, raw.trial[1:] != raw.trial[:-1]]
    assert np.array_equal(v.y_pred[first], raw.y_pred[first])  # nothing to vote over at a trial's start
    assert voted.accuracy("cross-session", "semg", "lda") >= windows.accuracy("cross-session", "semg", "lda")


def test_window_longer_than_the_shortest_trial_is_named(sessions_dir, monkeypatch) -> None:
    def never(*args, **kwargs):
        raise AssertionError("features were computed before the window was checked")

    monkeypatch.setattr("him.evaluation.experiment.window_matrix", never)
    cfg = ExperimentConfig(protocols=("cross-session",), mode="window", window_s=0.7, **FAST)
    with pytest.raises(
        InvalidInputError,
        match=r"window mode: a window of 0.7 s \(700 samples at 1000 Hz\) is longer than the shortest trial, "
        r"subject 0, session 1, 'flexion' \(motion 1\), repetition 0: 600 samples \(0.600 s\); choose a "
        r"window of at most 0.600 s \(--window-s\)",
    ):
        run_experiment(sessions_dir, cfg)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"mode": "window", "vote": 0}, r"vote must be an integer >= 1 \(windows voted over\), got 0"),
        ({"mode": "window", "vote": 2.0}, "vote must be an integer >= 1 .* got 2.0"),
        (
            {"vote": 3},
            r"vote=3 votes over windows; it needs mode='window' \(--mode window\), got mode='trial'",
        ),
        ({"mode": "windows"}, "unknown mode 'windows'; expected one of: trial, window"),
        ({"window_s": 0.0}, "window_s must be finite and > 0, got 0.0"),
    ],
)
def test_window_settings_are_checked(kwargs, message) -> None:
    with pytest.raises(InvalidInputError, match=message):
        ExperimentConfig(**kwargs)


def test_grid_search_in_window_mode_groups_the_windows_by_trial(sessions_dir, monkeypatch) -> None:
    import him.evaluation.experiment as experiment

    seen = []
    real = experiment.grid_search

    def spy(X, y, **kw):
        seen.append((X.shape[0], y, kw["groups"], kw["n_splits"]))
        return real(X, y, **{**kw, "refine_rounds": 0}, C_exponents=[0], gamma_exponents=[-5])

    monkeypatch.setattr(experiment, "grid_search", spy)
    cfg = ExperimentConfig(
        protocols=("cross-session",),
        mode="window",
        grid_search=True,
        modalities=("semg",),
        classifiers=("ovo",),
    )
    r = run_experiment(sessions_dir, cfg)
    assert len(seen) == 2  # one search per model: a subject's session 1, tested on sessions 2 and 3
    for n, y, groups, k in seen:
        assert groups is not None and groups.shape == (n,) and np.unique(groups).size == 9
        assert all(np.unique(y[groups == g]).size == 1 for g in np.unique(groups))  # a trial, one label
        assert k == 3  # 3 training trials of each motion: 3 folds of whole trials
    assert {rec.C for rec in r.records} == {1.0}


@pytest.mark.slow
def test_window_mode_with_kinect_takes_each_window_its_latest_frame() -> None:
    recs = [make_recording(s, motions=3, reps=2) for s in (0, 1)]  # two depth frames per trial
    cfg = ExperimentConfig(
        protocols=("loso",), modalities=("hybrid", "kinect"), classifiers=("lda",), mode="window", n_orders=0
    )
    r = run_experiment(recs, cfg)
    for m in ("hybrid", "kinect"):
        ci = r.interval("loso", m, "lda")
        assert (ci.n_decisions, ci.n_trials) == (12 * 9, 12)
    assert r.accuracy("loso", "hybrid", "lda") >= 0.9
    assert r.timing.kinect_features_s > 0
