"""Many files are judged in one child process, and a file that hangs or crashes it is still judged alone."""

from __future__ import annotations

import time

import pytest
from corrupt_fixtures import PROBE_S, crashing, looping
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

pytestmark = pytest.mark.usefixtures("short_probe")


@pytest.fixture
def children(monkeypatch) -> list[list[str]]:
    """The files of every child process started, in order."""
    calls: list[list[str]] = []
    real = probe_mod._run_batch
    monkeypatch.setattr(
        probe_mod, "_run_batch", lambda ps, t: calls.append([p.name for p in ps]) or real(ps, t)
    )
    return calls


@pytest.mark.timeout(60)
def test_one_child_judges_many_files_and_goes_on_after_a_bad_one(tmp_path, valid_bytes, children):
    names = ["a.h5", "loops.h5", "b.h5", "crashes.h5", "c.h5", "d.h5"]
    content = {"loops.h5": looping(valid_bytes), "crashes.h5": crashing(valid_bytes)}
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
    assert not any(probe_mod.judged(p) for p in ds.paths)
    assert [r.subject_id for r in ds.recordings(load_frames=False)] == [0, 1, 2]
    assert all(probe_mod.judged(p) for p in ds.paths)
    assert children == [[recording_filename(s) for s in range(3)]]
