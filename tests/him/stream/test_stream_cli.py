"""The ``him stream`` verb, registered on a parser of its own; LSL kept on loopback."""

from __future__ import annotations

import argparse
import os
import re
import signal
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
import stream_lsl_loopback
from data_fixtures import make_recording

from him.cli import stream as stream_cli
from him.data import manifest_entry, recording_filename, write_manifest, write_recording
from him.errors import DataFormatError, InvalidInputError
from him.stream import DependencyNotInstalledError, LSLSource


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="him")
    stream_cli.register(parser.add_subparsers(dest="command"))
    return parser


def _run(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    return args.func(args)


@pytest.fixture
def rec_file(tmp_path: Path) -> Path:
    return write_recording(tmp_path / "subject_03.h5", make_recording(frames=False, joints=False))


@pytest.fixture
def dataset(tmp_path: Path) -> Path:
    root = tmp_path / "ds"
    root.mkdir()
    entries = []
    for sid in (1, 2):
        rec = make_recording(sid, frames=False, joints=False, seed=sid)
        entries.append(manifest_entry(write_recording(root / recording_filename(sid), rec), rec))
    write_manifest(root, entries, preset="quick", seed=0, generator_version="0.1.0")
    return root


def test_defaults_and_help():
    args = _parser().parse_args(["stream", "rec.h5", "--name", "emg"])
    assert (args.realtime, args.chunk_ms, args.loop) == (True, 20.0, False)
    assert (args.duration, args.subject) == (None, None)
    assert (args.no_markers, args.wait, args.func) == (False, 0.0, stream_cli.cmd_stream)
    with pytest.raises(SystemExit) as exc:
        _parser().parse_args(["stream", "--help"])
    assert exc.value.code == 0


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        (["--chunk-ms", "4"], r"argument --chunk-ms: expected a chunk length in 5–50 ms, got '4'"),
        (["--chunk-ms", "60"], r"expected a chunk length in 5–50 ms, got '60'"),
        (["--chunk-ms", "fast"], r"expected a chunk length in 5–50 ms, got 'fast'"),
        (["--duration", "0"], r"argument --duration: expected a number of seconds > 0, got '0'"),
        (["--duration", "inf"], r"expected a number of seconds > 0, got 'inf'"),
        (["--duration", "1s"], r"expected a number of seconds > 0, got '1s'"),
        (["--subject", "-1"], r"argument --subject: expected a subject id ≥ 0, got '-1'"),
        (["--subject", "one"], r"expected a subject id ≥ 0, got 'one'"),
        (["--wait", "-2"], r"argument --wait: expected a number of seconds > 0, got '-2'"),
    ],
)
def test_bad_options_are_refused(extra, match, capsys):
    with pytest.raises(SystemExit) as exc:
        _parser().parse_args(["stream", "rec.h5", "--name", "emg", *extra])
    assert exc.value.code == 2
    assert re.search(match, capsys.readouterr().err)


@pytest.mark.parametrize("name", ["", " emg", "emg "])
def test_bad_names_are_refused(name, capsys):
    with pytest.raises(SystemExit):
        _parser().parse_args(["stream", "rec.h5", "--name", name])
    assert "stream name must be non-empty without surrounding spaces" in capsys.readouterr().err


def test_name_is_required(capsys):
    with pytest.raises(SystemExit):
        _parser().parse_args(["stream", "rec.h5"])
    assert "the following arguments are required: --name" in capsys.readouterr().err


def test_a_missing_recording_is_a_clean_error(tmp_path):
    with pytest.raises(
        DataFormatError, match=r"nope\.h5 does not exist; expected a recording file \(\.h5\) or a data"
    ):
        _run(["stream", str(tmp_path / "nope.h5"), "--name", "emg"])


def test_a_file_of_another_format_is_a_clean_error(tmp_path):
    bad = tmp_path / "bad.h5"
    bad.write_text("not hdf5")
    with pytest.raises(DataFormatError, match=r"bad\.h5"):
        _run(["stream", str(bad), "--name", "emg"])


def test_a_missing_pylsl_names_the_extra(rec_file, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "pylsl", None)
    with pytest.raises(DependencyNotInstalledError, match=r'pip install "him-skill-transfer\[lsl\]"'):
        _run(["stream", str(rec_file), "--name", "emg"])
    assert capsys.readouterr().out == ""


def test_subjects_of_files_and_data_sets(rec_file, dataset):
    assert stream_cli.load_recording(rec_file).subject_id == 3
    assert stream_cli.load_recording(rec_file, 3).emg.shape == (2000, 4)
    with pytest.raises(InvalidInputError, match=r"is the recording of subject 3, not of subject 4"):
        stream_cli.load_recording(rec_file, 4)
    assert stream_cli.load_recording(dataset, 2).subject_id == 2
    with pytest.raises(
        InvalidInputError, match=r"holds 2 recordings \(subjects 1, 2\); choose one with --subject N"
    ):
        stream_cli.load_recording(dataset)
    with pytest.raises(InvalidInputError, match=r"has no subject 5; its subjects are 1, 2"):
        stream_cli.load_recording(dataset, 5)


def test_publishes_a_data_set_subject(dataset, capsys):
    pytest.importorskip("pylsl", reason="pylsl is not installed (the lsl extra)")
    name = stream_lsl_loopback.unique_name()
    got: list[np.ndarray] = []

    def consume() -> None:
        with LSLSource(name, marker_name=f"{name}-markers", timeout=5.0) as src:
            while sum(len(g) for g in got) < 1000:
                chunk = src.read(2.0)
                if chunk is None:
                    break
                got.append(chunk.labels)

    reader = threading.Thread(target=consume, daemon=True)
    reader.start()
    argv = ["stream", str(dataset), "--subject", "2", "--name", name, "--no-realtime", "--chunk-ms", "10"]
    code = _run([*argv, "--duration", "1", "--wait", "10"])
    reader.join(10)
    out = capsys.readouterr().out
    assert code == 0
    assert f"(subject 2, 4 channels at 1000 Hz, 2.0 s, 2 trials) as LSL stream '{name}'" in out
    assert f"markers '{name}-markers'" in out and "as fast as possible, 10 ms chunks, for 1 s" in out
    assert "published 1000 samples (1.0 s) and 3 markers" in out
    labels = np.concatenate(got)
    assert labels.size == 1000 and set(labels.tolist()) == {-1, 4}


def test_ctrl_c_stops_cleanly(rec_file, capsys):
    pytest.importorskip("pylsl", reason="pylsl is not installed (the lsl extra)")
    argv = ["stream", str(rec_file), "--name", stream_lsl_loopback.unique_name(), "--loop"]
    timer = threading.Timer(0.6, os.kill, (os.getpid(), signal.SIGINT))  # a real Ctrl-C, mid-stream
    timer.start()
    try:
        code = _run(argv)
    finally:
        timer.cancel()
    out = capsys.readouterr().out
    assert code == 130
    assert "in real time, 20 ms chunks, looping; Ctrl-C stops" in out
    assert re.search(r"stopped after \d+ samples \(0\.\d s\)", out)
