"""``him train`` / ``evaluate`` / ``experiment`` refuse bad arguments cleanly (``him VERB: error: …``,
exit code 2, no traceback) before any recording is read or any model trained."""

from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path

import pytest
from recognition_fixtures import make_recording

from him.data import manifest_entry, recording_filename, write_manifest, write_recording


def _sys_is_read_only() -> bool:
    try:
        fd, name = tempfile.mkstemp(dir="/sys")
    except OSError:
        return True
    os.close(fd)
    os.unlink(name)
    return False


READ_ONLY = "/sys" if _sys_is_read_only() else None


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    directory = tmp_path_factory.mktemp("data") / "tiny"
    directory.mkdir()
    entries = []
    for s in range(2):
        rec = make_recording(s, motions=3, reps=5, frames=False)
        path = write_recording(directory / recording_filename(s), rec, compression=None)
        entries.append(manifest_entry(path, rec))
    write_manifest(directory, entries, preset="tiny", seed=0, generator_version="test")
    return directory


@pytest.fixture
def no_work(monkeypatch):
    """Fail the test if a recording is read or an experiment run."""

    def never(*args, **kwargs):
        raise AssertionError("recordings were read before the arguments were checked")

    monkeypatch.setattr("him.cli.recognition.load_trials", never)
    monkeypatch.setattr("him.evaluation.experiment.run_experiment", never)


@pytest.fixture
def paths(tmp_path: Path) -> dict[str, str]:
    (tmp_path / "file.txt").write_text("a user's file")
    (tmp_path / "model.skops").write_text("a previous model")
    (tmp_path / "folder").mkdir()
    (tmp_path / "folder" / "notes.txt").write_text("not a report")
    (tmp_path / "previous").mkdir()
    (tmp_path / "previous" / "report.md").write_text("# a previous report")
    (tmp_path / "previous" / "results.json").write_text("{}")
    return {
        "under_file": str(tmp_path / "file.txt" / "out"),
        "deep_under_file": str(tmp_path / "file.txt" / "a" / "out"),
        "missing": str(tmp_path / "absent" / "out"),
        "existing_model": str(tmp_path / "model.skops"),
        "folder": str(tmp_path / "folder"),
        "fresh": str(tmp_path / "new.skops"),
        "report": str(tmp_path / "report"),
        "previous": str(tmp_path / "previous"),
    }


EXPERIMENT = [
    (["--n-jobs", "0"], r"argument --n-jobs: expected -1 \(one per core\) or an integer >= 1, got '0'"),
    (["--n-jobs", "-2"], "argument --n-jobs: expected -1 .* got '-2'"),
    (["--n-jobs", "two"], "argument --n-jobs: expected an integer, got 'two'"),
    (["--seed", "-1"], r"argument --seed: expected an integer in \[0, 4294967295\], got '-1'"),
    (["--seed", str(2**32)], r"argument --seed: expected an integer in \[0, 4294967295\], got '4294967296'"),
    (["--seed", "1.5"], "argument --seed: expected an integer, got '1.5'"),
    (["--n-orders", "-3"], "argument --n-orders: expected an integer >= 0, got '-3'"),
    (["--protocols", "within,cv"], r"unknown protocol\(s\) 'cv'"),
    (["--classifiers", "svm"], r"unknown classifier\(s\) 'svm'"),
]


@pytest.mark.parametrize(("extra", "message"), EXPERIMENT)
def test_experiment_refuses_bad_numbers(dataset, paths, no_work, run_cli, extra, message) -> None:
    code, _, err = run_cli(["experiment", str(dataset), "--out", paths["report"], *extra])
    assert code == 2
    assert err.count("him experiment: error:") == 1
    assert re.search(message, err), err
    assert not Path(paths["report"]).exists()


OUT_CASES = [
    ("under_file", "file.txt is a file, not a directory"),
    ("deep_under_file", "file.txt is a file, not a directory"),
    ("missing", "directory .*absent does not exist"),
    ("folder", "exists and is not a previous report; choose another directory"),
    ("previous", r"previous holds a previous report; pass overwrite=True \(--overwrite\)"),
]


@pytest.mark.parametrize(("where", "message"), OUT_CASES)
def test_experiment_refuses_bad_out(dataset, paths, no_work, run_cli, where, message) -> None:
    code, _, err = run_cli(["experiment", str(dataset), "--out", paths[where]])
    assert code == 2 and "him experiment: error:" in err
    assert re.search(message, err), err


@pytest.mark.skipif(READ_ONLY is None, reason="needs a directory no one can create files in (/sys)")
@pytest.mark.parametrize("verb", ["train", "experiment"])
def test_out_in_an_unwritable_folder_is_refused(dataset, no_work, run_cli, verb) -> None:
    code, _, err = run_cli([verb, str(dataset), "--out", f"{READ_ONLY}/out.skops"])
    assert (
        code == 2
        and f"him {verb}: error: cannot write {READ_ONLY}/out.skops: no new file can be created" in err
    )


TRAIN = [
    (["--C", "0"], "argument --C: expected a number > 0, got '0'"),
    (["--C", "-1"], "argument --C: expected a number > 0, got '-1'"),
    (["--C", "nan"], "argument --C: expected a finite number, got 'nan'"),
    (["--C", "big"], "argument --C: expected a number, got 'big'"),
    (["--gamma", "0"], "argument --gamma: expected a number > 0, 'scale' or 'auto', got '0'"),
    (["--gamma=-inf"], "argument --gamma: expected a number > 0, 'scale' or 'auto', got '-inf'"),
    (["--window-s", "0"], "argument --window-s: expected a number > 0, got '0'"),
    (["--step-s", "-0.05"], "argument --step-s: expected a number > 0, got '-0.05'"),
    (["--modality", "emg"], "unknown modality 'emg'; expected one of: hybrid, semg, kinect"),
    (["--classifier", "svm"], "unknown classifier 'svm'; expected one of: adag"),
    (["--mode", "windows"], "unknown mode 'windows'; expected one of: trial, window"),
    (["--source", "magic"], "argument --source: invalid choice: 'magic'"),
]


@pytest.mark.parametrize(("extra", "message"), TRAIN)
def test_train_refuses_bad_options(dataset, paths, no_work, run_cli, extra, message) -> None:
    code, _, err = run_cli(["train", str(dataset), "--out", paths["fresh"], *extra])
    assert code == 2 and "him train: error:" in err
    assert message in err, err
    assert not Path(paths["fresh"]).exists()


TRAIN_OUT = [
    ("under_file", "file.txt is a file, not a directory"),
    ("missing", "does not exist"),
    ("folder", "it is a directory; give a file name"),
    ("existing_model", "model.skops already exists; pass overwrite=True (--overwrite) to replace it"),
]


@pytest.mark.parametrize(("where", "message"), TRAIN_OUT)
def test_train_refuses_bad_out(dataset, paths, no_work, run_cli, where, message) -> None:
    code, _, err = run_cli(["train", str(dataset), "--modality", "semg", "--out", paths[where]])
    assert code == 2 and "him train: error:" in err
    assert message in err, err
    assert Path(paths["existing_model"]).read_text() == "a previous model"


def test_train_overwrite_replaces_an_existing_model(dataset, paths, run_cli) -> None:
    argv = [
        "train",
        str(dataset),
        "--modality",
        "semg",
        "--classifier",
        "ovo",
        "--out",
        paths["existing_model"],
    ]
    code, out, _ = run_cli([*argv, "--overwrite"])
    assert code == 0 and "model written to" in out
    code, out, _ = run_cli(["evaluate", paths["existing_model"], str(dataset)])
    assert code == 0 and "accuracy 100.00 %" in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["evaluate", "{tmp}/absent.skops", "{data}"], "absent.skops: no such model file"),
        (["evaluate", "{tmp}/file.txt", "{data}"], "file.txt is not a him model file"),
    ],
)
def test_evaluate_refuses_bad_model_paths(dataset, tmp_path, paths, no_work, run_cli, argv, message) -> None:
    argv = [a.format(tmp=tmp_path, data=dataset) for a in argv]
    code, _, err = run_cli(argv)
    assert code == 2 and "him evaluate: error:" in err and message in err, err


def test_file_system_errors_are_clean(dataset, paths, monkeypatch, run_cli) -> None:
    def denied(*args, **kwargs):
        raise PermissionError(13, "Permission denied", str(dataset / "subject_00.h5"))

    monkeypatch.setattr("him.cli.recognition.load_trials", denied)
    code, _, err = run_cli(["train", str(dataset), "--out", paths["fresh"]])
    assert code == 2 and "him train: error: [Errno 13] Permission denied:" in err
