"""`him generate` / `him snapshot` and generate_dataset: bad arguments and outputs refused before any
work, own-files-only overwrite, corrupted outputs, and interruptions that leave nothing behind.

The simulator is replaced by a writer of a small recording (tests/data_fixtures.py) except in the
last test, which interrupts a real run.
"""

from __future__ import annotations

import glob
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from data_fixtures import make_recording

import him.data.hdf5_probe as probe_mod
from him import InvalidInputError
from him.cli.app import main
from him.data import is_dataset, manifest_entry, open_dataset, recording_filename, write_recording
from teleop.generate import dataset as dataset_mod
from teleop.generate.dataset import generate_dataset
from teleop.generate.protocol import Protocol

TINY = Protocol("tiny", n_subjects=2, repetitions=1, motions=(0, 7), rest_s=0.5, lead_in_s=0.5)


def _fake_subject(protocol, subject_id, seed, directory):
    rec = make_recording(subject_id=subject_id, seed=seed)
    return manifest_entry(write_recording(Path(directory) / recording_filename(subject_id), rec), rec)


@pytest.fixture
def fake_sim(monkeypatch):
    monkeypatch.setattr(dataset_mod, "generate_subject", _fake_subject)


@pytest.fixture
def no_work(monkeypatch):
    """Fail the test if a subject is ever simulated."""

    def boom(*args, **kwargs):
        raise AssertionError("work started before the arguments were checked")

    monkeypatch.setattr(dataset_mod, "generate_subject", boom)


def _partials(root: Path) -> list[str]:
    return glob.glob(str(root / ".*.partial-*"))


# -- arguments ------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--seed", "-1"], "argument --seed: expected an integer ≥ 0, got '-1'"),
        (["--seed", "x"], "argument --seed: expected an integer ≥ 0, got 'x'"),
        (["--n-jobs", "0"], "argument --n-jobs: expected a number of worker processes ≥ 1, or -1"),
        (["--n-jobs", "-3"], "argument --n-jobs: expected a number .* got -3"),
        (["--n-jobs", "two"], "argument --n-jobs: expected a number of worker processes"),
        (["--subjects", "0"], "argument --subjects: expected an integer ≥ 1, got '0'"),
        (["--reps", "-2"], "argument --reps: expected an integer ≥ 1, got '-2'"),
    ],
)
def test_generate_arguments_are_checked_while_parsing(tmp_path, capsys, no_work, argv, match):
    with pytest.raises(SystemExit) as exc:
        main(["generate", "--out", str(tmp_path / "ds"), "-q", *argv])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert re.search(match, err), err
    assert not (tmp_path / "ds").exists() and not _partials(tmp_path)


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--seed", "-5"], "argument --seed: expected an integer ≥ 0, got '-5'"),
        (["--hand-length", "0.5"], r"argument --hand-length: the hand length must be within 0.17–0.21 m"),
        (["--hand-length", "nan"], r"argument --hand-length: the hand length must be within"),
        (["--hand-length", "long"], r"argument --hand-length: expected a length in metres"),
    ],
)
def test_snapshot_arguments_are_checked_while_parsing(tmp_path, capsys, argv, match):
    with pytest.raises(SystemExit) as exc:
        main(["snapshot", "--out", str(tmp_path / "m.png"), *argv])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert re.search(match, err), err
    assert not (tmp_path / "m.png").exists()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"seed": -1}, r"seed must be an integer ≥ 0, got -1"),
        ({"seed": 1.5}, r"seed must be an integer ≥ 0, got 1\.5"),
        ({"seed": True}, r"seed must be an integer ≥ 0, got True"),
        ({"n_jobs": 0}, r"n_jobs must be a number of worker processes ≥ 1, or -1 for one per core, got 0"),
        ({"n_jobs": -2}, r"n_jobs must be .* got -2"),
        ({"n_jobs": "4"}, r"n_jobs must be .* got '4'"),
    ],
)
def test_generate_dataset_checks_its_arguments_first(tmp_path, no_work, kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        generate_dataset(TINY, tmp_path / "ds", progress=False, **kwargs)
    assert not (tmp_path / "ds").exists() and not _partials(tmp_path)


# -- outputs --------------------------------------------------------------------------------------
def test_out_under_a_file_is_refused_up_front(tmp_path, capsys, no_work):
    (tmp_path / "notes.txt").write_text("x")
    assert main(["generate", "--out", str(tmp_path / "notes.txt" / "ds"), "-q"]) == 2
    err = capsys.readouterr().err
    assert "him generate: error: cannot create output directory" in err and "notes.txt is a file" in err
    assert "Traceback" not in err and not _partials(tmp_path)
    assert main(["snapshot", "--out", str(tmp_path / "notes.txt" / "m.png")]) == 2
    assert "him snapshot: error: " in capsys.readouterr().err


def test_snapshot_out_that_is_a_directory_is_refused(tmp_path, capsys):
    (tmp_path / "x.png").mkdir()
    assert main(["snapshot", "--out", str(tmp_path / "x.png")]) == 2
    assert "x.png: it is a directory; give a file name" in capsys.readouterr().err


def test_pictures_that_would_replace_a_file_are_refused_before_generation(tmp_path, capsys, no_work):
    out = tmp_path / "ds"
    out.mkdir()
    (out / "motions.png").write_bytes(b"mine")
    assert main(["generate", "--out", str(out), "--pictures", "-q"]) == 2
    assert "motions.png already exists; pass overwrite=True (--overwrite)" in capsys.readouterr().err
    assert (out / "motions.png").read_bytes() == b"mine"


def test_unwritable_out_is_refused_up_front(tmp_path, capsys, monkeypatch, no_work):
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: False if Path(p) == tmp_path else real(p, mode))
    assert main(["generate", "--out", str(tmp_path / "ds"), "-q"]) == 2
    assert "no write permission in" in capsys.readouterr().err


def test_staging_directory_that_cannot_be_made_is_the_packages_error(tmp_path, monkeypatch, no_work):
    real = Path.mkdir

    def refuse(self, *args, **kwargs):
        if ".partial-" in self.name:
            raise PermissionError(13, "Permission denied", str(self))
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Path, "mkdir", refuse)
    with pytest.raises(
        InvalidInputError, match=r"cannot write the output .*ds: creating .*partial-.* failed"
    ):
        generate_dataset(TINY, tmp_path / "ds", progress=False)


# -- overwrite ------------------------------------------------------------------------------------
def test_overwrite_keeps_a_file_the_manifest_lists(tmp_path, fake_sim, caplog):
    out = tmp_path / "ds"
    generate_dataset(TINY, out, n_jobs=1, progress=False)
    (out / "thesis.docx").write_bytes(b"precious")
    doc = json.loads((out / "manifest.json").read_text())
    doc["files"].append({**doc["files"][0], "file": "thesis.docx"})
    (out / "manifest.json").write_text(json.dumps(doc))
    generate_dataset(TINY, out, seed=3, n_jobs=1, overwrite=True, progress=False)
    assert (out / "thesis.docx").read_bytes() == b"precious"
    assert open_dataset(out, verify=True).manifest.seed == 3
    assert "kept" in caplog.text and "thesis.docx" in caplog.text
    assert not _partials(tmp_path)


@pytest.mark.timeout(120)
def test_overwrite_into_a_folder_with_a_looping_recording(tmp_path, fake_sim, monkeypatch, capsys):
    """A recording with 4 KiB zeroed in its global heap made HDF5 spin for ever in is_recording_file."""
    monkeypatch.setattr(probe_mod, "PROBE_TIMEOUT_S", 3.0)
    out = tmp_path / "ds"
    generate_dataset(TINY, out, n_jobs=1, progress=False)
    path = out / "subject_00.h5"
    data = bytearray(path.read_bytes())
    heap = data.index(b"GCOL")
    data[heap + 64 : heap + 64 + 4096] = bytes(4096)
    path.write_bytes(bytes(data))
    t0 = time.perf_counter()
    assert main(["generate", "--out", str(out), "--overwrite", "--n-jobs", "1", "-q"]) == 2
    err = capsys.readouterr().err
    assert "subject_00.h5 is not a him recording" in err and "refusing to replace it" in err
    assert time.perf_counter() - t0 < 30
    assert not _partials(tmp_path) and path.read_bytes() == bytes(data) and is_dataset(out)


# -- interruptions --------------------------------------------------------------------------------
def test_ctrl_c_exits_130_with_one_line_and_no_staging(tmp_path, monkeypatch, capsys):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(dataset_mod, "generate_subject", interrupted)
    assert main(["generate", "--out", str(tmp_path / "ds"), "--n-jobs", "1", "-q"]) == 130
    err = capsys.readouterr().err
    assert err.strip().count("\n") == 0 and err.startswith("him generate: interrupted;")
    assert not _partials(tmp_path) and not (tmp_path / "ds").exists()


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")  # the swallowed interrupt
def test_an_interrupt_swallowed_by_a_finaliser_still_stops_generation(tmp_path, monkeypatch):
    """KeyboardInterrupt raised inside __del__ is printed and dropped by Python; the run must stop."""

    class RaisesInFinaliser:
        def __del__(self):
            signal.raise_signal(signal.SIGINT)

    def subject(*args, **kwargs):
        RaisesInFinaliser()
        return _fake_subject(*args, **kwargs)

    monkeypatch.setattr(dataset_mod, "generate_subject", subject)
    with pytest.raises(KeyboardInterrupt):
        generate_dataset(TINY, tmp_path / "ds", n_jobs=1, progress=False)
    assert not _partials(tmp_path) and not (tmp_path / "ds").exists()
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


@pytest.mark.slow
@pytest.mark.timeout(300)
@pytest.mark.parametrize(("n_jobs", "sig", "code"), [("2", signal.SIGINT, 130), ("1", signal.SIGTERM, 143)])
def test_interrupting_a_real_run(tmp_path, n_jobs, sig, code):
    """Ctrl-C (SIGINT to the process group) or SIGTERM during `him generate`: no traceback, no staging."""
    out = tmp_path / "ds"
    # a run of several seconds, so the signal lands inside it however fast the machine generates
    cmd = [sys.executable, "-m", "him.cli", "generate", "--out", str(out), "--subjects", "4", "--reps", "2"]
    proc = subprocess.Popen(
        [*cmd, "--n-jobs", n_jobs, "-q"],
        stderr=subprocess.PIPE,
        stdout=subprocess.PIPE,
        start_new_session=True,
    )
    t0 = time.monotonic()
    while not _partials(tmp_path) and proc.poll() is None and time.monotonic() - t0 < 120:
        time.sleep(0.1)
    time.sleep(1.0)  # inside the simulation
    if sig == signal.SIGINT:
        os.killpg(proc.pid, sig)
    else:
        proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    text = err.decode()
    assert proc.returncode == code, text
    assert "Traceback" not in text and text.strip().splitlines()[-1].startswith("him generate: ")
    assert not _partials(tmp_path) and not out.exists()
