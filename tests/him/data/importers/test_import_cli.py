"""``him import``: a data set written all or nothing, refusals, Ctrl-C, and training on the result."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from him.cli.app import main
from him.data import open_dataset, read_recording

FS = 1000.0


def _npz(path, subject=1, session=1, seed=0, classes=2, reps=3):
    """A session where each motion raises its own channel: 0.5 s trials separated by 0.3 s of rest."""
    rng = np.random.default_rng(seed)
    trial, gap = 500, 300
    n = gap + classes * reps * (trial + gap)
    emg = rng.normal(0, 5.0, (n, 4))
    label = np.zeros(n, np.int64)
    at = gap
    for _ in range(reps):
        for m in range(1, classes + 1):
            label[at : at + trial] = m
            emg[at : at + trial, m - 1] += rng.normal(0, 80.0, trial)
            at += trial + gap
    np.savez(
        path,
        emg=np.rint(emg).astype(np.int16),
        label=label,
        fs=np.float64(FS),
        unit=np.str_("uV"),
        subject=np.int64(subject),
        session=np.int64(session),
        class_names=np.array(["rest", *(f"m{i}" for i in range(1, classes + 1))]),
    )
    return path


@pytest.fixture
def src(tmp_path):
    d = tmp_path / "src"
    d.mkdir()
    _npz(d / "a.npz", subject=1, session=1)
    _npz(d / "b.npz", subject=1, session=2, seed=1)
    _npz(d / "c.npz", subject=2, session=1, seed=2)
    return d


def test_import_writes_one_file_per_session(src, tmp_path, capsys):
    out = tmp_path / "ds"
    assert main(["import", str(src), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "subject 1 session 2: 4 ch at 1000 Hz" in printed and "3 recording(s) written to" in printed
    assert sorted(p.name for p in out.iterdir()) == [
        "manifest.json",
        "subject_01.h5",
        "subject_01_s2.h5",
        "subject_02.h5",
    ]
    ds = open_dataset(out, verify=True)
    assert ds.subject_ids == (1, 1, 2) and ds.sessions == (1, 2, 1)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["preset"] == "import" and manifest["protocol"]["importer"] == "npz"
    rec = read_recording(out / "subject_01_s2.h5")
    assert rec.attrs["session"] == 2 and rec.attrs["provenance"]["source_file"] == "b.npz"
    assert rec.attrs["emg_unit"] == "uV" and rec.n_trials == 6


def test_refuses_a_non_empty_out_and_overwrites_only_ours(src, tmp_path, capsys):
    out = tmp_path / "ds"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert main(["import", str(src), "--out", str(out)]) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert main(["import", str(src), "--out", str(out), "--overwrite"]) == 0
    assert main(["import", str(src / "a.npz"), "--out", str(out), "--overwrite"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json", "notes.txt", "subject_01.h5"]


def test_a_failing_file_leaves_no_output(src, tmp_path, capsys):
    np.savez(src / "d.npz", emg=np.zeros((100, 4)), label=np.zeros(100, np.int64), fs=np.float64(FS))
    out = tmp_path / "ds"
    assert main(["import", str(src), "--out", str(out)]) == 2
    assert "d.npz: the recording is 0.1 s long" in capsys.readouterr().err
    assert not out.exists()
    out.mkdir()
    assert main(["import", str(src), "--out", str(out)]) == 2
    assert list(out.iterdir()) == []


def test_two_recordings_of_one_session_are_refused(src, tmp_path, capsys):
    _npz(src / "a2.npz", subject=1, session=1)
    assert main(["import", str(src), "--out", str(tmp_path / "ds")]) == 2
    err = capsys.readouterr().err
    assert "a.npz and a2.npz are both subject 1 session 1" in err and "--session" in err
    assert not (tmp_path / "ds").exists()


def test_ctrl_c_leaves_no_partial_output(src, tmp_path, capsys, monkeypatch):
    import him.data.importers.to_dataset as td

    calls = []

    def write_then_interrupt(path, rec, **kw):
        calls.append(path)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(path, rec, **kw)

    real = td.write_recording
    monkeypatch.setattr(td, "write_recording", write_then_interrupt)
    out = tmp_path / "ds"
    assert main(["import", str(src), "--out", str(out)]) == 130
    assert "him import: interrupted; nothing was written" in capsys.readouterr().err
    assert not out.exists() and len(calls) == 2


def test_missing_reader_names_the_extra(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "pyxdf", None)
    path = tmp_path / "s.xdf"
    path.write_bytes(b"XDF:")
    assert main(["import", str(path), "--out", str(tmp_path / "ds")]) == 2
    assert 'pip install "him-skill-transfer[import]"' in capsys.readouterr().err


def test_help_lists_formats_and_an_example(capsys):
    with pytest.raises(SystemExit):
        main(["import", "--help"])
    text = capsys.readouterr().out
    for fmt in ("xdf", "edf", "ninapro", "csv", "npz", "myo"):
        assert f"  {fmt} " in text
    assert "him import trials/ --out ds --pattern" in text


@pytest.mark.slow
def test_imported_dataset_trains_and_evaluates(src, tmp_path, capsys):
    out, model = tmp_path / "ds", tmp_path / "m.skops"
    assert main(["import", str(src), "--out", str(out)]) == 0
    assert main(["train", str(out), "--modality", "semg", "--out", str(model)]) == 0
    assert "on 18 trials, 2 classes, 4 channels at 1000 Hz" in capsys.readouterr().out
    assert main(["evaluate", str(model), str(out)]) == 0
    printed = capsys.readouterr().out
    assert "accuracy 100.00 %" in printed and "m1" in printed and "m2" in printed
