"""``him experiment --protocol …``: repeated and comma-listed protocols, cross-session, window mode, and
their refusals (exit code 2, one error line, no traceback)."""

from __future__ import annotations

import re

import pytest

FAST = ["--modalities", "semg", "--classifiers", "adag,lda", "--n-orders", "0", "--folds", "3"]


def test_repeated_and_comma_listed_protocols_are_one_list(
    two_sessions, tmp_path, run_cli, monkeypatch
) -> None:
    seen = []

    def record(dataset, cfg):
        seen.append(cfg.protocols)
        raise KeyboardInterrupt  # stop before any work: the configuration is all this test needs

    monkeypatch.setattr("him.evaluation.experiment.run_experiment", record)
    runs = [
        ["--protocol", "within", "--protocol", "loso"],
        ["--protocol", "within,loso"],
        ["--protocols", "within,loso"],
        ["--protocol", "loso, cross-session", "--protocols", "within"],
        [],
    ]
    for extra in runs:
        code, _, _ = run_cli(["experiment", str(two_sessions), "--out", str(tmp_path / "r"), *extra])
        assert code == 130
    assert seen == [("within", "loso")] * 3 + [("loso", "cross-session", "within"), ("within", "loso")]


def test_cross_session_in_window_mode_states_what_each_figure_rests_on(
    two_sessions, tmp_path, run_cli
) -> None:
    out_dir = tmp_path / "report"
    argv = ["experiment", str(two_sessions), "--out", str(out_dir), *FAST]
    argv += ["--protocol", "cross-session", "--mode", "window", "--window-s", "0.2", "--step-s", "0.05"]
    code, out, err = run_cli([*argv, "--vote", "3"])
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
    two_sessions, tmp_path, run_cli, extra, message
) -> None:
    code, _, err = run_cli(["experiment", str(two_sessions), "--out", str(tmp_path / "r"), *FAST, *extra])
    assert code == 2 and err.count("him experiment: error:") == 1
    assert re.search(message, err), err
    assert not (tmp_path / "r").exists()


def test_cross_session_without_two_sessions_and_too_long_windows_are_refused(
    tmp_path, write_named_sessions, run_cli
) -> None:
    one = write_named_sessions(tmp_path / "one", {0: (1,), 3: (1,)})
    code, _, err = run_cli(
        ["experiment", str(one), "--out", str(tmp_path / "r"), *FAST, "--protocol", "cross-session"]
    )
    assert code == 2
    assert "sessions found per subject: subject 0: session 1; subject 3: session 1" in err
    window = ["--protocol", "loso", "--mode", "window", "--window-s", "1.0"]
    code, _, err = run_cli(["experiment", str(one), "--out", str(tmp_path / "r"), *FAST, *window])
    assert code == 2
    assert "is longer than the shortest trial, subject 0, session 1, 'open' (motion 0), repetition 0" in err
    assert not (tmp_path / "r").exists()
