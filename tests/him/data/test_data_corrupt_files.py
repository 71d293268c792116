"""Corrupted recording files end in bounded time with a DataFormatError (or False), never a hang."""

from __future__ import annotations

import shutil
import sys
import time
from pathlib import Path

import h5py
import pytest
from corrupt_fixtures import PROBE_S, corrupt, crashing, global_heap, looping
from data_fixtures import make_recording

import him.data.hdf5_probe as probe_mod
from him.data import (
    check_output_dir,
    is_recording_file,
    prepare_output_dir,
    read_recording,
    recording_filename,
    write_recording,
)
from him.errors import DataFormatError, InvalidInputError

pytestmark = pytest.mark.usefixtures("short_probe")


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


# Offsets relative to the global heap collection (at 2048 in this file): -1536 just after the
# superblock, +1280 its last objects (HDF5 then loops for ever in its parser), +4096 object headers and
# symbol tables, +10000 and +30000 compressed data.
OFFSETS = [
    ("heap-1536", -1536),
    ("heap+1280", 1280),
    ("heap+4096", 4096),
    ("heap+10000", 10000),
    ("heap+30000", 30000),
]


@pytest.mark.timeout(60)
@pytest.mark.parametrize(("name", "delta"), OFFSETS, ids=[o[0] for o in OFFSETS])
def test_zeroed_block_gives_an_error_in_bounded_time(tmp_path, valid_bytes, name, delta):
    offset = global_heap(valid_bytes) + delta
    path = _write(tmp_path / "subject_00.h5", corrupt(valid_bytes, offset))
    t0 = time.perf_counter()
    assert is_recording_file(path) in (True, False)
    with pytest.raises(DataFormatError, match=r"subject_00\.h5: "):
        read_recording(path)
    assert time.perf_counter() - t0 < 2 * PROBE_S + 10


@pytest.mark.timeout(60)
def test_looping_heap_is_reported_as_corrupt(tmp_path, valid_bytes):
    path = _write(tmp_path / "subject_00.h5", looping(valid_bytes))
    assert not is_recording_file(path)
    with pytest.raises(DataFormatError, match=rf"did not finish within {PROBE_S:g} s .* the file is corrupt"):
        read_recording(path)


@pytest.mark.timeout(60)
def test_a_crash_of_the_hdf5_library_is_reported_not_suffered(tmp_path, valid_bytes):
    """Bit flips in the root's object header that make HDF5 dereference garbage (SIGSEGV)."""
    path = _write(tmp_path / "subject_00.h5", crashing(valid_bytes))
    with pytest.raises(DataFormatError, match=r"subject_00\.h5: .*(crashes the HDF5 library|corrupt)"):
        read_recording(path)
    assert not is_recording_file(path)


def test_is_recording_file_never_raises_on_broken_metadata(tmp_path, valid_bytes):
    """Zeroes just after the superblock made h5py raise KeyError out of is_recording_file."""
    path = _write(tmp_path / "subject_00.h5", corrupt(valid_bytes, 512))
    assert is_recording_file(path) is False


def test_probe_verdicts_are_cached_and_written_files_trusted(tmp_path, valid_bytes, monkeypatch):
    calls = []
    real = probe_mod._run_child
    monkeypatch.setattr(probe_mod, "_run_child", lambda p, t: calls.append(p) or real(p, t))
    mine = write_recording(tmp_path / "subject_01.h5", make_recording(subject_id=1))
    read_recording(mine)
    assert calls == []  # written by this process
    copy = _write(tmp_path / "subject_02.h5", valid_bytes)
    read_recording(copy)
    read_recording(copy)
    assert calls == [copy]  # probed once
    _write(copy, valid_bytes)  # rewritten: probed again
    read_recording(copy)
    assert calls == [copy, copy]


@pytest.mark.timeout(60)
def test_overwrite_into_a_folder_with_a_looping_file_refuses_fast(tmp_path, valid_bytes):
    out = tmp_path / "ds"
    out.mkdir()
    bad = _write(out / recording_filename(0), looping(valid_bytes))
    t0 = time.perf_counter()
    with pytest.raises(
        InvalidInputError, match=r"subject_00\.h5 is not a him recording .*even with --overwrite"
    ):
        check_output_dir(out, overwrite=True)
    with pytest.raises(InvalidInputError, match="not a him recording"):
        prepare_output_dir(out, overwrite=True)  # the verdict is remembered: no second wait
    assert time.perf_counter() - t0 < PROBE_S + 10
    assert bad.exists()


@pytest.fixture
def folder_with_copies(tmp_path, valid_bytes):
    def make(n: int) -> Path:
        d = tmp_path / "copies"
        shutil.rmtree(d, ignore_errors=True)
        d.mkdir()
        for i in range(n):
            _write(d / recording_filename(i), valid_bytes)
        return d

    return make


def test_overwrite_removes_readable_copies(folder_with_copies):
    d = folder_with_copies(2)
    prepare_output_dir(d, overwrite=True)
    assert list(d.iterdir()) == []


def test_metadata_are_checked_before_bulk_data_are_read(tmp_path, monkeypatch):
    path = write_recording(tmp_path / "subject_00.h5", make_recording(), compression=None)
    with h5py.File(path, "r+") as f:
        del f["frame_trial"]
    read = []
    real = h5py.Dataset.__getitem__
    monkeypatch.setattr(h5py.Dataset, "__getitem__", lambda ds, key: read.append(ds.name) or real(ds, key))
    with pytest.raises(DataFormatError, match="dataset 'frame_trial' is missing"):
        read_recording(path)
    assert read == []  # not the 2000 × 4 EMG, nor anything else


def test_a_probe_that_cannot_run_warns_and_reads_unbounded(tmp_path, valid_bytes, monkeypatch, caplog):
    monkeypatch.setattr(sys, "executable", shutil.which("false") or "/bin/false")
    path = _write(tmp_path / "subject_00.h5", valid_bytes)
    assert read_recording(path).subject_id == 0
    assert "failed to run (exit status 1" in caplog.text and "without a time bound" in caplog.text
