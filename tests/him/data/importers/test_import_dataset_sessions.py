"""Data sets with several sessions per subject: file names, manifest entries, old manifests, clean-up."""

from __future__ import annotations

import dataclasses
import json

import pytest
from data_fixtures import make_recording

from him.data import (
    manifest_entry,
    open_dataset,
    prepare_output_dir,
    read_manifest,
    recording_filename,
    write_manifest,
    write_recording,
)
from him.errors import DataFormatError, InvalidInputError


def _session(rec, session):
    return dataclasses.replace(rec, attrs={**rec.attrs, "session": session})


def _write(root, sessions=((3, 1), (3, 2))):
    entries = []
    for sid, sess in sessions:
        rec = _session(make_recording(sid, frames=False, joints=False), sess)
        entries.append(manifest_entry(write_recording(root / recording_filename(sid, sess), rec), rec))
    write_manifest(root, entries, preset="import", seed=None, generator_version="test")
    return entries


def test_recording_filename_with_sessions():
    assert recording_filename(3) == recording_filename(3, 1) == "subject_03.h5"
    assert recording_filename(12345, 2) == "subject_12345_s2.h5"
    with pytest.raises(InvalidInputError, match=r"session ≥ 1, got 3 and 0"):
        recording_filename(3, 0)


def test_manifest_holds_sessions(tmp_path):
    _write(tmp_path)
    doc = json.loads((tmp_path / "manifest.json").read_text())
    assert doc["format_version"] == "1.1" and [f["session"] for f in doc["files"]] == [1, 2]
    ds = open_dataset(tmp_path, verify=True)
    assert ds.sessions == (1, 2) and ds.subject_ids == (3, 3)
    assert ds.read(1).attrs["session"] == 2


def test_old_manifest_without_sessions_reads_session_1(tmp_path):
    _write(tmp_path, sessions=((3, 1), (4, 1)))
    doc = json.loads((tmp_path / "manifest.json").read_text())
    doc["format_version"] = "1.0"
    for f in doc["files"]:
        del f["session"]
    (tmp_path / "manifest.json").write_text(json.dumps(doc))
    assert [e.session for e in read_manifest(tmp_path).files] == [1, 1]


def test_one_file_per_subject_session(tmp_path):
    entries = _write(tmp_path)
    twin = dataclasses.replace(entries[1], session=1)
    with pytest.raises(
        InvalidInputError, match=r"subject_03.h5 and subject_03_s2.h5 are both subject 3 session 1"
    ):
        write_manifest(tmp_path, [entries[0], twin], preset="x", seed=None, generator_version="t")
    doc = json.loads((tmp_path / "manifest.json").read_text())
    doc["files"][1]["session"] = 0
    (tmp_path / "manifest.json").write_text(json.dumps(doc))
    with pytest.raises(DataFormatError, match=r"field 'session' must be an integer ≥ 1, got 0"):
        read_manifest(tmp_path)


def test_overwrite_removes_session_files_of_ours(tmp_path):
    _write(tmp_path)
    (tmp_path / "subject_03_s1.h5").write_bytes(b"not ours: session 1 is subject_03.h5")
    prepare_output_dir(tmp_path, overwrite=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["subject_03_s1.h5"]
