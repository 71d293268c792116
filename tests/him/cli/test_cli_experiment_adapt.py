"""``him experiment --adapt … --calibration-reps K``: the cross-session adaptation reaches the
configuration, the console states it, and bad values are refused (exit code 2, one error line)."""

from __future__ import annotations

import re

import pytest

FAST = ["--modalities", "semg", "--classifiers", "adag,lda", "--n-orders", "0"]


def test_adapt_and_calibration_reps_reach_the_configuration(
    short_sessions, tmp_path, run_cli, monkeypatch
) -> None:
    seen = []

    def record(dataset, cfg):
        seen.append((cfg.adapt, cfg.calibration_reps))
        raise KeyboardInterrupt  # stop before any work: the configuration is all this test needs

    monkeypatch.setattr("him.evaluation.experiment.run_experiment", record)
    base = ["experiment", str(short_sessions), "--out", str(tmp_path / "r"), "--protocol", "cross-session"]
    for extra in ([], ["--adapt", "rescale"], ["--adapt", "rescale+recalibrate", "--calibration-reps", "2"]):
        assert run_cli([*base, *extra])[0] == 130
    assert seen == [("none", None), ("rescale", None), ("rescale+recalibrate", 2)]


def test_a_recalibrated_run_says_what_it_tested(short_sessions, tmp_path, run_cli) -> None:
    argv = ["experiment", str(short_sessions), "--out", str(tmp_path / "r"), *FAST]
    code, out, err = run_cli([*argv, "--protocol", "cross-session", "--adapt", "recalibrate"])
    assert code == 0, err
    assert (
        "cross-session pairs: first, adaptation: recalibrate (1 calibration repetition(s) per motion, "
        "not tested); trial mode" in out
    )
    assert "(12)" in out  # 2 subjects × 3 motions × 2 repetitions after the calibration one


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--adapt", "zscore"], r"argument --adapt: invalid choice: 'zscore'"),
        (["--calibration-reps", "-1"], r"argument --calibration-reps: expected an integer >= 0, got '-1'"),
        (["--adapt", "recalibrate", "--calibration-reps", "0"], r"needs calibration_reps >= 1"),
        (["--adapt", "rescale", "--protocol", "within"], r"adapt='rescale' adapts to a new session of the"),
        (["--adapt", "recalibrate", "--calibration-reps", "3"], r"leaving none to test"),
    ],
)
def test_bad_adaptation_options_are_refused(short_sessions, tmp_path, run_cli, extra, message) -> None:
    protocol = [] if "--protocol" in extra else ["--protocol", "cross-session"]
    argv = ["experiment", str(short_sessions), "--out", str(tmp_path / "r"), *FAST, *protocol, *extra]
    code, _, err = run_cli(argv)
    assert code == 2 and err.count("him experiment: error:") == 1, err
    assert re.search(message, err), err
    assert not (tmp_path / "r").exists()
