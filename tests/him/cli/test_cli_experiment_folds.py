"""``him experiment`` on a data set as small as the quick start's (two repetitions per motion), its
``--folds`` option, Ctrl-C, and data-set arguments that name no directory."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from recognition_fixtures import make_recording

from him.cli.app import main
from him.data import manifest_entry, recording_filename, write_manifest, write_recording

FAST = ["--modalities", "semg", "--classifiers", "adag", "--n-orders", "0"]


def _write(directory: Path, reps: int) -> Path:
    directory.mkdir(parents=True)
    entries = []
    for s in range(2):
        rec = make_recording(s, motions=3, reps=reps, frames=False)
        path = write_recording(directory / recording_filename(s), rec, compression=None)
        entries.append(manifest_entry(path, rec))
    write_manifest(directory, entries, preset="tiny", seed=0, generator_version="test")
    return directory


@pytest.fixture(scope="module")
def two_reps(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """2 subjects × 3 motions × 2 repetitions, like the mini preset's 2 × 10 × 2."""
    return _write(tmp_path_factory.mktemp("data") / "two_reps", reps=2)


def _run(argv: list[str], capsys) -> tuple[int, str, str]:
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own refusals
        code = exc.code
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    return code, captured.out, captured.err


def test_default_folds_fit_a_data_set_with_two_repetitions(two_reps, tmp_path, capsys) -> None:
    out_dir = tmp_path / "report"
    code, out, err = _run(["experiment", str(two_reps), "--out", str(out_dir), *FAST], capsys)
    assert code == 0, err
    assert "note: within-subject cross-validation used 2 folds, not the paper's 5" in out
    assert "--folds K sets the count" in out
    assert (out_dir / "report.md").is_file()
    config = json.loads((out_dir / "results.json").read_text())["config"]
    assert config["n_splits"] == 2
    assert (
        "stratified 2-fold cross-validation (the paper's protocol has 5 folds)"
        in (out_dir / "report.md").read_text()
    )


def test_explicit_folds_too_many_for_the_data_set_are_refused(two_reps, tmp_path, capsys) -> None:
    out_dir = tmp_path / "report"
    argv = ["experiment", str(two_reps), "--out", str(out_dir), "--folds", "5", *FAST]
    code, _, err = _run(argv, capsys)
    assert code == 2
    assert err.count("him experiment: error:") == 1
    assert "within-subject 5-fold CV needs at least 5 trials of each motion per subject" in err
    assert "subject 0 has 2 trial(s) of motion 0" in err and "(--folds 2)" in err
    assert not out_dir.exists()


def test_explicit_folds_that_fit_are_used_without_a_note(two_reps, tmp_path, capsys) -> None:
    out_dir = tmp_path / "report"
    code, out, _ = _run(["experiment", str(two_reps), "--out", str(out_dir), "--folds", "2", *FAST], capsys)
    assert code == 0 and "note:" not in out
    assert json.loads((out_dir / "results.json").read_text())["config"]["n_splits"] == 2


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("1", "argument --folds: expected an integer from 2 to 20, got '1'"),
        ("21", "argument --folds: expected an integer from 2 to 20, got '21'"),
        ("0", "argument --folds: expected an integer from 2 to 20, got '0'"),
        ("2.5", "argument --folds: expected an integer, got '2.5'"),
        ("five", "argument --folds: expected an integer, got 'five'"),
    ],
)
def test_bad_folds_are_refused_while_parsing(two_reps, tmp_path, capsys, value, message) -> None:
    code, _, err = _run(["experiment", str(two_reps), "--out", str(tmp_path / "r"), "--folds", value], capsys)
    assert code == 2 and message in err, err


@pytest.mark.parametrize("verb", ["train", "evaluate", "experiment"])
@pytest.mark.parametrize(
    ("where", "message"),
    [
        ("missing", "argument dataset: no such directory: '{path}'"),
        ("file", "'{path}' is a file, not a data set"),
    ],
)
def test_a_dataset_argument_that_is_no_directory_is_refused(tmp_path, capsys, verb, where, message) -> None:
    path = tmp_path / "missing_dataset"
    if where == "file":
        path.write_text("not a data set")
    argv = {
        "train": ["train", str(path), "--out", str(tmp_path / "m.skops")],
        "evaluate": ["evaluate", str(tmp_path / "m.skops"), str(path)],
        "experiment": ["experiment", str(path), "--out", str(tmp_path / "r")],
    }[verb]
    code, _, err = _run(argv, capsys)
    assert code == 2 and f"him {verb}: error:" in err and message.format(path=path) in err, err


def test_ctrl_c_during_the_experiment_exits_130_in_one_line(two_reps, tmp_path, monkeypatch, capsys) -> None:
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("him.cli.experiment.run_experiment", interrupted)
    out_dir = tmp_path / "report"
    code, _, err = _run(["experiment", str(two_reps), "--out", str(out_dir)], capsys)
    assert code == 130
    assert err.strip() == f"him experiment: interrupted; no report was written; {out_dir} left as it was"
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_while_the_report_is_written_leaves_no_folder(two_reps, tmp_path, monkeypatch, capsys) -> None:
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("him.evaluation.report.render_markdown", interrupted)
    out_dir = tmp_path / "report"
    code, _, err = _run(["experiment", str(two_reps), "--out", str(out_dir), *FAST], capsys)
    assert code == 130  # progress bars aside, one line:
    assert (
        err.splitlines()[-1]
        == f"him experiment: interrupted; no report was written; {out_dir} left as it was"
    )
    assert list(tmp_path.iterdir()) == []  # neither the report nor its staging folder


def test_ctrl_c_in_any_verb_is_one_line(monkeypatch, capsys) -> None:
    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr("him.cli.app._cmd_motions", interrupted)
    code, _, err = _run(["motions"], capsys)
    assert code == 130 and err == "him motions: interrupted\n"


def test_sigint_during_a_real_run_prints_no_traceback(two_reps, tmp_path) -> None:
    """A real SIGINT, delivered while the recordings are read."""
    script = (
        "import os, signal, sys\n"
        "import him.evaluation.experiment as e\n"
        "from him.cli.app import main\n"
        "read = e.Dataset.read\n"
        "def read_then_sigint(self, *a, **k):\n"
        "    os.kill(os.getpid(), signal.SIGINT)\n"
        "    return read(self, *a, **k)\n"
        "e.Dataset.read = read_then_sigint\n"
        "sys.exit(main(sys.argv[1:]))\n"
    )
    out_dir = tmp_path / "report"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    done = subprocess.run(
        [sys.executable, "-c", script, "experiment", str(two_reps), "--out", str(out_dir)],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert done.returncode == 128 + signal.SIGINT, done.stderr
    assert "Traceback" not in done.stderr
    assert done.stderr.rstrip().endswith(
        f"him experiment: interrupted; no report was written; {out_dir} left as it was"
    )
    assert not out_dir.exists() and list(tmp_path.iterdir()) == []
