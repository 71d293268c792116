"""``him experiment`` on a data set as small as the quick start's (two repetitions per motion), its
``--folds`` option, Ctrl-C, and data-set arguments that name no directory."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

import pytest

FAST = ["--modalities", "semg", "--classifiers", "adag", "--n-orders", "0"]


def test_default_folds_fit_a_data_set_with_two_repetitions(two_reps, tmp_path, run_cli) -> None:
    out_dir = tmp_path / "report"
    code, out, err = run_cli(["experiment", str(two_reps), "--out", str(out_dir), *FAST])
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


def test_explicit_folds_too_many_for_the_data_set_are_refused(two_reps, tmp_path, run_cli) -> None:
    out_dir = tmp_path / "report"
    argv = ["experiment", str(two_reps), "--out", str(out_dir), "--folds", "5", *FAST]
    code, _, err = run_cli(argv)
    assert code == 2
    assert err.count("him experiment: error:") == 1
    assert "within-subject 5-fold CV needs at least 5 trials of each motion per subject" in err
    assert "subject 0 has 2 trial(s) of motion 0" in err and "(--folds 2)" in err
    assert not out_dir.exists()


def test_explicit_folds_that_fit_are_used_without_a_note(two_reps, tmp_path, run_cli) -> None:
    out_dir = tmp_path / "report"
    code, out, _ = run_cli(["experiment", str(two_reps), "--out", str(out_dir), "--folds", "2", *FAST])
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
def test_bad_folds_are_refused_while_parsing(two_reps, tmp_path, run_cli, value, message) -> None:
    code, _, err = run_cli(["experiment", str(two_reps), "--out", str(tmp_path / "r"), "--folds", value])
    assert code == 2 and message in err, err


@pytest.mark.parametrize("verb", ["train", "evaluate", "experiment"])
@pytest.mark.parametrize(
    ("where", "message"),
    [
        ("missing", "argument dataset: no such directory: '{path}'"),
        ("file", "'{path}' is a file, not a data set"),
    ],
)
def test_a_dataset_argument_that_is_no_directory_is_refused(tmp_path, run_cli, verb, where, message) -> None:
    path = tmp_path / "missing_dataset"
    if where == "file":
        path.write_text("not a data set")
    argv = {
        "train": ["train", str(path), "--out", str(tmp_path / "m.skops")],
        "evaluate": ["evaluate", str(tmp_path / "m.skops"), str(path)],
        "experiment": ["experiment", str(path), "--out", str(tmp_path / "r")],
    }[verb]
    code, _, err = run_cli(argv)
    assert code == 2 and f"him {verb}: error:" in err and message.format(path=path) in err, err


def test_ctrl_c_during_the_experiment_exits_130_in_one_line(two_reps, tmp_path, monkeypatch, run_cli) -> None:
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("him.evaluation.experiment.run_experiment", interrupted)
    out_dir = tmp_path / "report"
    code, _, err = run_cli(["experiment", str(two_reps), "--out", str(out_dir)])
    assert code == 130
    assert err.strip() == f"him experiment: interrupted; no report was written; {out_dir} left as it was"
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_while_the_report_is_written_leaves_no_folder(
    two_reps, tmp_path, monkeypatch, run_cli
) -> None:
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("him.evaluation.report.render_markdown", interrupted)
    out_dir = tmp_path / "report"
    code, _, err = run_cli(["experiment", str(two_reps), "--out", str(out_dir), *FAST])
    assert code == 130  # progress bars aside, one line:
    assert (
        err.splitlines()[-1]
        == f"him experiment: interrupted; no report was written; {out_dir} left as it was"
    )
    assert list(tmp_path.iterdir()) == []  # neither the report nor its staging folder


def test_ctrl_c_in_any_verb_is_one_line(monkeypatch, run_cli) -> None:
    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr("him.cli.app._cmd_motions", interrupted)
    code, _, err = run_cli(["motions"])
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
