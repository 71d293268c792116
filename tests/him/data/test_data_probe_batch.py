"""Many files are judged in one child process, and a file that hangs or crashes it is still judged alone."""

from __future__ import annotations

import time

import numpy as np
import pytest
from data_fixtures import make_recording

import him.data.hdf5_probe as probe_mod
from him.data import (
    manifest_entry,
    open_dataset,
    read_recording,
    recording_filename,
    write_manifest,
    write_recording,
)
from him.errors import DataFormatError

PROBE_S = 3.0  # the probe's wait in these tests (valid files take well under a second)


@pytest.fixture(autouse=True)
def short_probe(monkeypatch):
    monkeypatch.setattr(probe_mod, "PROBE_TIMEOUT_S", PROBE_S)


@pytest.fixture
def children(monkeypatch) -> list[list[str]]:
    """The files of every child process started, in order."""
    calls: list[list[str]] = []
    real = probe_mod._run_batch
    monkeypatch.setattr(
        probe_mod, "_run_batch", lambda ps, t: calls.append([p.name for p in ps]) or real(ps, t)
    )
    return calls


@pytest.fixture(scope="module")
def valid_bytes(tmp_path_factory) -> bytes:
    path = write_recording(tmp_path_factory.mktemp("valid") / "subject_00.h5", make_recording(subject_id=0))
    return path.read_bytes()


def _looping(data: bytes) -> bytes:
    """Zeroes inside the global heap collection: HDF5 then loops for ever in its parser."""
    out, at = bytearray(data), data.index(b"GCOL") + 64
    out[at : at + 4096] = bytes(4096)
    return bytes(out)


def _crashing(data: bytes) -> bytes:
    """Bit flips in the root's object header that make HDF5 dereference garbage (SIGSEGV)."""
    out, rng = bytearray(data), np.random.default_rng(1078)
    for j in range(4):
        out[1078 + j] ^= 1 << int(rng.integers(8))
    return bytes(out)


@pytest.mark.timeout(60)
def test_one_child_judges_many_files_and_goes_on_after_a_bad_one(tmp_path, valid_bytes, children):
    names = ["a.h5", "loops.h5", "b.h5", "crashes.h5", "c.h5", "d.h5"]
    content = {"loops.h5": _looping(valid_bytes), "crashes.h5": _crashing(valid_bytes)}
    paths = []
    for name in names:
        paths.append(tmp_path / name)
        paths[-1].write_bytes(content.get(name, valid_bytes))
    t0 = time.perf_counter()
    probe_mod.probe_all([*paths, paths[0], tmp_path / "absent.h5"])
    assert time.perf_counter() - t0 < PROBE_S + 10  # one wait, for the looping file
    # a child for all, one after the file that hung it, one after the file that crashed it
    assert children == [names, names[2:], names[4:]]
    for p in paths:  # the verdicts are cached: no more children
        if p.name in content:
            with pytest.raises(DataFormatError, match=rf"{p.name}: .*(did not finish|crashes)"):
                probe_mod.probe(p)
        else:
            probe_mod.probe(p)
    with pytest.raises(DataFormatError, match=r"loops\.h5: .*did not finish within 3 s"):
        read_recording(paths[1])
    assert read_recording(paths[0]).subject_id == 0
    assert len(children) == 3


def test_a_data_set_costs_one_child_for_its_files(tmp_path, valid_bytes, children):
    ds_dir = tmp_path / "ds"
    ds_dir.mkdir()
    entries = []
    for s in range(3):
        path = write_recording(ds_dir / recording_filename(s), make_recording(subject_id=s))
        entries.append(manifest_entry(path, read_recording(path)))
        path.write_bytes(path.read_bytes())  # as if written by another process: not trusted any more
    write_manifest(ds_dir, entries, preset="tiny", seed=0, generator_version="test")
    ds = open_dataset(ds_dir)
    assert [r.subject_id for r in ds.recordings(load_frames=False)] == [0, 1, 2]
    assert children == [[recording_filename(s) for s in range(3)]]
