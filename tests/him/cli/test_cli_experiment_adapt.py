"""``him experiment --adapt … --calibration-reps K``: the cross-session adaptation reaches the
configuration, the console states it, and bad values are refused (exit code 2, one error line)."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest
from recognition_fixtures import make_recording

from him.cli.app import main
from him.data import manifest_entry, write_manifest, write_recording

FAST = ["--modalities", "semg", "--classifiers", "adag,lda", "--n-orders", "0"]


@pytest.fixture(scope="module")
def two_sessions(tmp_path_factory: pytest.TempPathFactory) -> Path:
    directory = tmp_path_factory.mktemp("data") / "two_sessions"
    directory.mkdir()
    entries = []
    for subject in (0, 1):
        for k in (1, 2):
            rec = make_recording(subject + 10 * k, motions=3, reps=3, frames=False, trial_s=0.3, rest_s=0.1)
            rec = dataclasses.replace(rec, subject_id=subject, attrs={**rec.attrs, "session": k})
            path = write_recording(directory / f"subject_{subject:02d}_s{k}.h5", rec, compression=None)
            entries.append(manifest_entry(path, rec))
    write_manifest(directory, entries, preset="tiny", seed=0, generator_version="test")
    return directory


def _run(argv: list[str], capsys) -> tuple[int, str, str]:
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own refusals
        code = exc.code
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    return code, captured.out, captured.err


def test_adapt_and_calibration_reps_reach_the_configuration(
    two_sessions, tmp_path, capsys, monkeypatch
) -> None:
    seen = []

    def record(dataset, cfg):
        seen.append((cfg.adapt, cfg.calibration_reps))
        raise KeyboardInterrupt  # stop before any work: the configuration is all this test needs

    monkeypatch.setattr("him.cli.experiment.run_experiment", record)
    base = ["experiment", str(two_sessions), "--out", str(tmp_path / "r"), "--protocol", "cross-session"]
    for extra in ([], ["--adapt", "rescale"], ["--adapt", "rescale+recalibrate", "--calibration-reps", "2"]):
        assert _run([*base, *extra], capsys)[0] == 130
    assert seen == [("none", None), ("rescale", None), ("rescale+recalibrate", 2)]


def test_a_recalibrated_run_says_what_it_tested(two_sessions, tmp_path, capsys) -> None:
    argv = ["experiment", str(two_sessions), "--out", str(tmp_path / "r"), *FAST]
    code, out, err = _run([*argv, "--protocol", "cross-session", "--adapt", "recalibrate"], capsys)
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
def test_bad_adaptation_options_are_refused(two_sessions, tmp_path, capsys, extra, message) -> None:
    protocol = [] if "--protocol" in extra else ["--protocol", "cross-session"]
    argv = ["experiment", str(two_sessions), "--out", str(tmp_path / "r"), *FAST, *protocol, *extra]
    code, _, err = _run(argv, capsys)
    assert code == 2 and err.count("him experiment: error:") == 1, err
    assert re.search(message, err), err
    assert not (tmp_path / "r").exists()
