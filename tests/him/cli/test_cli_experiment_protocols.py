"""``him experiment --protocol …``: repeated and comma-listed protocols, cross-session, window mode, and
their refusals (exit code 2, one error line, no traceback)."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest
from recognition_fixtures import make_recording

from him.cli.app import main
from him.data import manifest_entry, write_manifest, write_recording

FAST = ["--modalities", "semg", "--classifiers", "adag,lda", "--n-orders", "0", "--folds", "3"]


def _write(directory: Path, sessions: dict[int, tuple[int, ...]]) -> Path:
    directory.mkdir(parents=True)
    entries = []
    for subject, numbers in sessions.items():
        for k in numbers:
            rec = make_recording(subject + 10 * k, motions=3, reps=3, frames=False)
            attrs = {**rec.attrs, "session": k, "class_names": ["open", "close", "point"]}
            rec = dataclasses.replace(rec, subject_id=subject, attrs=attrs)
            path = write_recording(directory / f"subject_{subject:02d}_s{k}.h5", rec, compression=None)
            entries.append(manifest_entry(path, rec))
    write_manifest(directory, entries, preset="tiny", seed=0, generator_version="test")
    return directory


@pytest.fixture(scope="module")
def two_sessions(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _write(tmp_path_factory.mktemp("data") / "two_sessions", {0: (1, 2), 1: (1, 2)})


def _run(argv: list[str], capsys) -> tuple[int, str, str]:
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own refusals
        code = exc.code
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    return code, captured.out, captured.err


def test_repeated_and_comma_listed_protocols_are_one_list(
    two_sessions, tmp_path, capsys, monkeypatch
) -> None:
    seen = []

    def record(dataset, cfg):
        seen.append(cfg.protocols)
        raise KeyboardInterrupt  # stop before any work: the configuration is all this test needs

    monkeypatch.setattr("him.cli.experiment.run_experiment", record)
    runs = [
        ["--protocol", "within", "--protocol", "loso"],
        ["--protocol", "within,loso"],
        ["--protocols", "within,loso"],
        ["--protocol", "loso, cross-session", "--protocols", "within"],
        [],
    ]
    for extra in runs:
        code, _, _ = _run(["experiment", str(two_sessions), "--out", str(tmp_path / "r"), *extra], capsys)
        assert code == 130
    assert seen == [("within", "loso")] * 3 + [("loso", "cross-session", "within"), ("within", "loso")]


def test_cross_session_in_window_mode_states_what_each_figure_rests_on(
    two_sessions, tmp_path, capsys
) -> None:
    out_dir = tmp_path / "report"
    argv = ["experiment", str(two_sessions), "--out", str(out_dir), *FAST]
    argv += ["--protocol", "cross-session", "--mode", "window", "--window-s", "0.2", "--step-s", "0.05"]
    code, out, err = _run([*argv, "--vote", "3"], capsys)
    assert code == 0, err
    assert (
        "protocols: cross-session, cross-session pairs: first; window mode (0.2 s windows every 0.05 s, "
        "causal majority vote over the last 3 windows)"
    ) in out
    assert "classes (3): open, close, point" in out
    assert "bootstrap over trials" in out
    assert "(162/18t)" in out  # 2 subjects × 9 trials of session 2, 9 windows each
    text = (out_dir / "report.md").read_text()
    assert "after a causal majority vote over the last 3 windows of the same trial" in text
    assert "- Classes (id): open (0), close (1), point (2)." in text


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--protocol", "within,kfold"], r"'kfold'; expected some of: within, loso, cross-session"),
        (["--protocol", "loso", "--protocol", "session"], r"unknown protocol\(s\) 'session'"),
        (["--mode", "window", "--vote", "0"], r"argument --vote: expected an integer >= 1 \(.*, got '0'"),
        (["--vote", "2"], r"vote=2 votes over windows; it needs mode='window' \(--mode window\)"),
        (["--session-pairs", "last"], "argument --session-pairs: invalid choice: 'last'"),
    ],
)  # fmt: skip
def test_bad_protocol_options_are_refused_before_any_work(
    two_sessions, tmp_path, capsys, extra, message
) -> None:
    code, _, err = _run(
        ["experiment", str(two_sessions), "--out", str(tmp_path / "r"), *FAST, *extra], capsys
    )
    assert code == 2 and err.count("him experiment: error:") == 1
    assert re.search(message, err), err
    assert not (tmp_path / "r").exists()


def test_cross_session_without_two_sessions_and_too_long_windows_are_refused(tmp_path, capsys) -> None:
    one = _write(tmp_path / "one", {0: (1,), 3: (1,)})
    code, _, err = _run(
        ["experiment", str(one), "--out", str(tmp_path / "r"), *FAST, "--protocol", "cross-session"], capsys
    )
    assert code == 2
    assert "sessions found per subject: subject 0: session 1; subject 3: session 1" in err
    window = ["--protocol", "loso", "--mode", "window", "--window-s", "1.0"]
    code, _, err = _run(["experiment", str(one), "--out", str(tmp_path / "r"), *FAST, *window], capsys)
    assert code == 2
    assert "is longer than the shortest trial, subject 0, session 1, 'open' (motion 0), repetition 0" in err
    assert not (tmp_path / "r").exists()
