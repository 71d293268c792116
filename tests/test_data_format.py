"""Recording model, HDF5 recording files, manifests and output directories (him.data)."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import h5py
import numpy as np
import pytest

import him.data
import him.data.hdf5 as hdf5_mod
from him.data import (
    Dataset,
    Recording,
    is_dataset,
    is_recording_file,
    make_trials,
    manifest_entry,
    open_dataset,
    prepare_output_dir,
    read_frames,
    read_manifest,
    read_recording,
    recording_filename,
    write_manifest,
    write_recording,
)
from him.depth.camera import KINECT_V1
from him.errors import DataFormatError, InvalidInputError
from him.joints import CANONICAL_JOINTS


def make_recording(
    subject_id: int = 3, *, frames: bool = True, joints: bool = True, seed: int = 0
) -> Recording:
    """A small recording: 4 ch, 1000 Hz, 2 s, two trials, 5 frames of 12 × 10, 20 joints at 100 Hz."""
    rng = np.random.default_rng(seed)
    n, c = 2000, 4
    label = np.full(n, -1, np.int16)
    trial = np.full(n, -1, np.int16)
    label[200:700], trial[200:700] = 4, 0
    label[1200:1800], trial[1200:1800] = 7, 1
    kw: dict = {}
    if frames:
        m = 5
        kw.update(
            depth=rng.integers(0, 4000, (m, 12, 10)).astype(np.uint16),
            rgb=rng.integers(0, 256, (m, 12, 10, 3)).astype(np.uint8),
            frame_t=np.array([0.1, 0.4, 0.5, 1.3, 1.5]),
            frame_trial=np.array([-1, 0, 0, 1, 1], np.int16),
            crop_origin=rng.integers(-5, 400, (m, 2)).astype(np.int32),
            intrinsics=KINECT_V1,
        )
    if joints:
        kw.update(
            joints=rng.normal(0, 0.3, (200, 20)).astype(np.float32),
            joint_names=CANONICAL_JOINTS,
            joints_fs=100.0,
        )
    return Recording(
        subject_id=subject_id,
        fs=1000.0,
        emg=rng.integers(-3000, 3000, (n, c)).astype(np.int16),
        scale_uV=0.05,
        emg_label=label,
        emg_trial=trial,
        trials=make_trials([200, 1200], [700, 1800], [4, 7], [0, 0]),
        attrs={
            "generator_version": "0.1.0",
            "seed": 42,
            "protocol": "paper",
            "subject_model": {"mvc_uV": [120.5, 80.0], "fat_mm": 3.2, "name": "s03"},
            "flag": True,
            "nothing": None,
            "gain": 2.5,
        },
        **kw,
    )


def assert_same(a: Recording, b: Recording) -> None:
    for f in dataclasses.fields(Recording):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert isinstance(y, np.ndarray) and x.dtype == y.dtype and x.shape == y.shape, f.name
            assert np.array_equal(x, y), f.name
        else:
            assert x == y, f.name


# -- the model -----------------------------------------------------------------------------------
def test_derived_figures_and_trial_views():
    rec = make_recording()
    assert (rec.n_samples, rec.n_channels, rec.n_trials, rec.n_frames) == (2000, 4, 2, 5)
    assert rec.duration_s == pytest.approx(2.0)
    uv = rec.emg_uV()
    assert uv.dtype == np.float32
    assert uv[0, 0] == pytest.approx(rec.emg[0, 0] * 0.05, rel=1e-6)
    t = rec.trial(1)
    assert (t.motion, t.repetition, t.samples) == (7, 0, slice(1200, 1800))
    assert t.emg.shape == (600, 4) and np.shares_memory(t.emg, rec.emg)
    assert t.frames.tolist() == [3, 4]
    with pytest.raises(InvalidInputError, match=r"trial index must be an integer in \[0, 2\), got 2"):
        rec.trial(2)


def test_make_trials_checks_lengths_and_dtypes():
    with pytest.raises(InvalidInputError, match="equal lengths"):
        make_trials([0, 5], [3], [1], [0])
    with pytest.raises(InvalidInputError, match="'start' must be integer, got dtype float64"):
        make_trials([0.5], [3], [1], [0])


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"emg": np.zeros((2000, 4), np.float32)}, "emg must have dtype int16, got float32"),
        ({"emg": np.zeros(2000, np.int16)}, r"emg must have shape 2-D, got \(2000,\)"),
        ({"emg_label": np.zeros(1999, np.int16)}, r"emg_label must have shape \(2000,\), got \(1999,\)"),
        ({"emg_trial": np.full(2000, -2, np.int16)}, "emg_trial must be ≥ -1"),
        ({"emg_trial": np.full(2000, 5, np.int16)}, "emg_trial refers to trial 5, but there are only 2"),
        ({"trials": make_trials([200], [2500], [4], [0])}, r"trial 0 spans samples \[200, 2500\)"),
        ({"trials": np.zeros(2, [("start", "i8")])}, "trials must be a 1-D table with fields"),
        ({"trials": [(0, 1, 1, 0)]}, "trials must be a structured array"),
        ({"fs": 0.0}, "fs must be a finite number > 0, got 0.0"),
        ({"scale_uV": float("nan")}, "scale_uV must be a finite number > 0"),
        ({"subject_id": -1}, "subject_id must be an integer ≥ 0, got -1"),
        ({"frame_t": np.zeros(4)}, r"frame_trial must have shape \(4,\), got \(5,\)"),
        ({"frame_t": np.array([0.0, 1, 0.5, 2, 3])}, "frame_t must be non-decreasing"),
        ({"depth": np.zeros((5, 12, 10), np.float32)}, "depth must have dtype uint16, got float32"),
        (
            {"depth": np.zeros((5, 11, 10), np.uint16)},
            r"rgb frames are \(12, 10\) but depth frames are \(11, 10\)",
        ),
        (
            {"rgb": np.zeros((4, 12, 10, 3), np.uint8)},
            r"rgb must have shape \(5, H, W, 3\), got \(4, 12, 10, 3\)",
        ),
        ({"crop_origin": np.zeros((5, 2), np.int64)}, "crop_origin must have dtype int32, got int64"),
        ({"intrinsics": (640, 480)}, "intrinsics must be a CameraIntrinsics or None, got tuple"),
        ({"joint_names": CANONICAL_JOINTS[:19]}, "joints has 20 columns but 19 joint_names"),
        ({"joints": np.zeros((10, 20), np.float64)}, "joints must have dtype float32, got float64"),
        ({"joints_fs": -1.0}, "joints_fs must be a finite number > 0"),
        ({"joints": None}, r"joint_names given \(20\) but joints is None"),
        ({"attrs": {"format": "x"}}, r"attrs may not use the reserved names \['format'\]"),
        ({"attrs": {"arr": np.arange(3)}}, r"attrs\['arr'\] must be JSON-able"),
    ],
)
def test_invalid_fields_are_named(change, match):
    rec = make_recording()
    with pytest.raises(InvalidInputError, match=match):
        dataclasses.replace(rec, **change)


def test_validate_catches_in_place_edits():
    rec = make_recording()
    rec.emg_label[5] = -7
    with pytest.raises(InvalidInputError, match="emg_label must be ≥ -1"):
        rec.validate()


# -- HDF5 round trip -------------------------------------------------------------------------------
@pytest.mark.parametrize(("compression", "opts"), [("gzip", None), ("gzip", 6), ("lzf", None), (None, None)])
def test_round_trip_all_fields(tmp_path, compression, opts):
    rec = make_recording()
    path = write_recording(tmp_path / "subject_03.h5", rec, compression=compression, compression_opts=opts)
    back = read_recording(path)
    assert_same(rec, back)
    assert back.attrs["subject_model"] == {"mvc_uV": [120.5, 80.0], "fat_mm": 3.2, "name": "s03"}
    assert back.attrs["flag"] is True and back.attrs["nothing"] is None and back.attrs["seed"] == 42
    assert is_recording_file(path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["subject_03.h5"]


def test_file_layout_is_plain_and_documented(tmp_path):
    path = write_recording(tmp_path / "r.h5", make_recording())
    with h5py.File(path) as f:
        assert f.attrs["format"] == "him-recording" and f.attrs["format_version"] == "1.0"
        assert f.attrs["subject_id"] == 3
        assert f["emg"].attrs["scale_uV"] == pytest.approx(0.05) and f["emg"].attrs["fs"] == 1000.0
        assert f["emg"].compression == "gzip" and f["emg"].shuffle
        assert f["depth"].chunks == (1, 12, 10) and f["rgb"].chunks == (1, 12, 10, 3)
        assert f["depth"].attrs["units"] == "mm" and f["depth"].attrs["fx"] == KINECT_V1.fx
        assert f["crop_origin"].attrs["width"] == 640
        assert f["trials"].dtype.names == ("start", "stop", "motion", "repetition")
        assert list(f["joint_names"].asstr()[()]) == list(CANONICAL_JOINTS)
        assert h5py.check_string_dtype(f["joint_names"].dtype).encoding == "utf-8"
        assert f["joints"].attrs["fs"] == 100.0


def test_round_trip_without_optional_parts(tmp_path):
    rec = make_recording(frames=False, joints=False)
    back = read_recording(write_recording(tmp_path / "r.h5", rec))
    assert_same(rec, back)
    assert back.depth is None and back.rgb is None and back.joints is None and back.intrinsics is None
    assert back.n_frames == 0 and back.joint_names == ()


def test_lazy_frames(tmp_path):
    rec = make_recording()
    path = write_recording(tmp_path / "r.h5", rec)
    light = read_recording(path, load_frames=False)
    assert light.depth is None and light.rgb is None
    assert np.array_equal(light.frame_t, rec.frame_t) and light.intrinsics == KINECT_V1
    batch = read_frames(path, [4, 1, 1])
    assert np.array_equal(batch.depth, rec.depth[[4, 1, 1]])
    assert np.array_equal(batch.rgb, rec.rgb[[4, 1, 1]])
    assert batch.frame_trial.tolist() == [1, 0, 0]
    assert np.array_equal(batch.crop_origin, rec.crop_origin[[4, 1, 1]])
    assert read_frames(path, []).depth.shape == (0, 12, 10)
    with pytest.raises(InvalidInputError, match=r"frame indices must be in \[0, 5\).*got range \[0, 5\]"):
        read_frames(path, [0, 5])
    with pytest.raises(InvalidInputError, match="frame indices must be integers, got dtype float64"):
        read_frames(path, [0.5])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"compression": "zstd"}, "unknown compression 'zstd'; expected one of: gzip, lzf, None"),
        (
            {"compression": "gzip", "compression_opts": 12},
            "gzip compression_opts must be an integer level 0–9",
        ),
        (
            {"compression": "lzf", "compression_opts": 4},
            "compression_opts must be None for compression='lzf'",
        ),
    ],
)
def test_bad_compression_is_refused(tmp_path, kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        write_recording(tmp_path / "r.h5", make_recording(), **kwargs)
    assert list(tmp_path.iterdir()) == []


def test_write_into_missing_directory_is_refused(tmp_path):
    with pytest.raises(InvalidInputError, match=r"directory .*nope does not exist"):
        write_recording(tmp_path / "nope" / "r.h5", make_recording())


def test_failed_write_leaves_nothing(tmp_path, monkeypatch):
    def boom(*args, **kwargs):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(hdf5_mod, "_write_frames", boom)
    with pytest.raises(RuntimeError, match="disk on fire"):
        write_recording(tmp_path / "r.h5", make_recording())
    assert list(tmp_path.iterdir()) == []


def test_failed_overwrite_keeps_the_old_file(tmp_path, monkeypatch):
    path = write_recording(tmp_path / "r.h5", make_recording(subject_id=1))
    before = path.read_bytes()

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(hdf5_mod, "_write_joints", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_recording(path, make_recording(subject_id=2))
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["r.h5"]


# -- reading bad files -----------------------------------------------------------------------------
def test_missing_file_and_directory(tmp_path):
    with pytest.raises(DataFormatError, match=r"absent\.h5: no such recording file"):
        read_recording(tmp_path / "absent.h5")
    with pytest.raises(DataFormatError, match="is not a file"):
        read_recording(tmp_path)


def test_garbage_bytes(tmp_path):
    p = tmp_path / "garbage.h5"
    p.write_bytes(np.random.default_rng(1).bytes(4096))
    with pytest.raises(DataFormatError, match=r"garbage\.h5: is not an HDF5 file"):
        read_recording(p)
    assert not is_recording_file(p)


@pytest.mark.parametrize("keep", [0.5, 0.9, 0.999])
def test_truncated_file(tmp_path, keep):
    p = write_recording(tmp_path / "cut.h5", make_recording())
    data = p.read_bytes()
    p.write_bytes(data[: int(len(data) * keep)])
    with pytest.raises(DataFormatError, match=r"cut\.h5: cannot read the file, it is truncated or corrupt"):
        read_recording(p)


def _edit(path: Path, fn) -> Path:
    with h5py.File(path, "a") as f:
        fn(f)
    return path


def _replace(f: h5py.File, name: str, data: np.ndarray) -> None:
    attrs = dict(f[name].attrs)
    del f[name]
    f.create_dataset(name, data=data).attrs.update(attrs)


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (
            lambda f: f.attrs.__setitem__("format", "other-format"),
            "format is 'other-format', expected 'him-recording'",
        ),
        (lambda f: f.attrs.__delitem__("format"), "root attribute 'format' is missing"),
        (
            lambda f: f.attrs.__setitem__("format_version", "2.0"),
            "format version 2.0 is newer than this reader",
        ),
        (lambda f: f.attrs.__setitem__("format_version", "one"), "format_version 'one' is not 'major.minor'"),
        (lambda f: f.__delitem__("emg_label"), "dataset 'emg_label' is missing"),
        (lambda f: f.attrs.__setitem__("subject_id", 3.5), "root attribute 'subject_id' must be an integer"),
        (lambda f: f["emg"].attrs.__delitem__("scale_uV"), "dataset 'emg' lacks attribute 'scale_uV'"),
        (
            lambda f: _replace(f, "emg_label", np.zeros(2000, np.int32)),
            "'emg_label' has dtype int32, expected int16",
        ),
        (lambda f: _replace(f, "emg", np.zeros(2000, np.int16)), r"'emg' has shape \(2000,\), expected 2-D"),
        (
            lambda f: _replace(f, "emg_trial", np.zeros(1500, np.int16)),
            "inconsistent recording: emg_trial must have",
        ),
        (
            lambda f: _replace(f, "trials", np.zeros(2, np.int64)),
            "dataset 'trials' has dtype int64, expected a compound",
        ),
        (lambda f: f["crop_origin"].attrs.__delitem__("fy"), "dataset 'crop_origin' lacks attribute 'fy'"),
        (lambda f: f.attrs.__setitem__("json_attrs", "[oops"), "root attribute 'json_attrs' is not JSON"),
    ],
)
def test_bad_content_is_named(tmp_path, edit, match):
    p = _edit(write_recording(tmp_path / "bad.h5", make_recording()), edit)
    with pytest.raises(DataFormatError, match=r"bad\.h5: .*" + match):
        read_recording(p)


def test_newer_minor_version_is_read(tmp_path):
    p = _edit(
        write_recording(tmp_path / "r.h5", make_recording()),
        lambda f: f.attrs.__setitem__("format_version", "1.7"),
    )
    assert read_recording(p).subject_id == 3


# -- data sets ------------------------------------------------------------------------------------
def _write_dataset(root: Path, ids=(0, 1)) -> list:
    entries = []
    for sid in ids:
        rec = make_recording(subject_id=sid, seed=sid)
        path = write_recording(root / recording_filename(sid), rec)
        entries.append(manifest_entry(path, rec))
    write_manifest(root, entries, preset="quick", seed=7, generator_version="0.1.0", protocol={"reps": 2})
    return entries


def test_manifest_round_trip_and_dataset(tmp_path):
    entries = _write_dataset(tmp_path)
    assert recording_filename(3) == "subject_03.h5"
    m = read_manifest(tmp_path)
    assert m.files == tuple(entries)
    assert (m.preset, m.seed, m.generator_version, m.protocol) == ("quick", 7, "0.1.0", {"reps": 2})
    assert entries[0].n_samples == 2000 and entries[0].n_trials == 2 and len(entries[0].sha256) == 64
    assert entries[0].size_bytes == (tmp_path / "subject_00.h5").stat().st_size
    doc = json.loads((tmp_path / "manifest.json").read_text())
    assert doc["format"] == "him-dataset" and doc["created"].endswith("+00:00")
    ds = open_dataset(tmp_path, verify=True)
    assert isinstance(ds, Dataset) and len(ds) == 2 and ds.subject_ids == (0, 1)
    assert [r.subject_id for r in ds] == [0, 1]
    assert ds[1].emg.shape == (2000, 4)
    assert all(r.depth is None for r in ds.recordings(load_frames=False))
    assert is_dataset(tmp_path)
    with pytest.raises(InvalidInputError, match=r"recording index must be an integer in \[0, 2\), got 2"):
        ds.read(2)


def test_dataset_detects_missing_and_changed_files(tmp_path):
    _write_dataset(tmp_path)
    p = tmp_path / "subject_01.h5"
    data = bytearray(p.read_bytes())
    data[-10] ^= 0xFF
    p.write_bytes(bytes(data))
    Dataset.open(tmp_path)  # same size: only the checksum tells
    with pytest.raises(DataFormatError, match=r"subject_01\.h5: SHA-256 .* differs from the manifest"):
        Dataset.open(tmp_path, verify=True)
    p.write_bytes(bytes(data[:-100]))
    with pytest.raises(DataFormatError, match=r"subject_01\.h5: size is .* the manifest says"):
        Dataset.open(tmp_path)
    p.unlink()
    with pytest.raises(DataFormatError, match=r"manifest lists subject_01\.h5, which does not exist"):
        Dataset.open(tmp_path)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (None, "no manifest; .* is not a data set"),
        ("{not json", "cannot read the manifest"),
        ('{"format": "someone-else"}', "format is 'someone-else', expected 'him-dataset'"),
        ('{"format": "him-dataset", "format_version": "2.0"}', "format_version '2.0' is not supported"),
        ('{"format": "him-dataset", "format_version": "1.0", "preset": 3}', "field 'preset' must be a str"),
    ],
)
def test_bad_manifest(tmp_path, text, match):
    if text is not None:
        (tmp_path / "manifest.json").write_text(text)
    with pytest.raises(DataFormatError, match=match):
        read_manifest(tmp_path)
    assert not is_dataset(tmp_path)


def test_bad_manifest_entry(tmp_path):
    _write_dataset(tmp_path, ids=(0,))
    doc = json.loads((tmp_path / "manifest.json").read_text())
    doc["files"][0]["file"] = "../elsewhere.h5"
    (tmp_path / "manifest.json").write_text(json.dumps(doc))
    with pytest.raises(
        DataFormatError, match=r"files\[0\] is invalid: file '../elsewhere.h5' must be a plain"
    ):
        read_manifest(tmp_path)


def test_write_manifest_checks_files(tmp_path):
    with pytest.raises(InvalidInputError, match=r"files that are not in .*: \['x.h5'\]"):
        write_manifest(
            tmp_path,
            [him.data.ManifestEntry("x.h5", 0, 1, "0" * 64, 1, 1, 0, 0, 1.0)],
            preset="p",
            seed=None,
            generator_version="0",
        )
    assert list(tmp_path.iterdir()) == []


# -- output directories ---------------------------------------------------------------------------
def test_prepare_new_and_empty_dirs(tmp_path):
    new = tmp_path / "a" / "b"
    assert prepare_output_dir(new) == new and new.is_dir()
    assert prepare_output_dir(new) == new  # empty: fine
    (tmp_path / "file").write_text("x")
    with pytest.raises(InvalidInputError, match="exists and is not a directory"):
        prepare_output_dir(tmp_path / "file", overwrite=True)


def test_prepare_refuses_foreign_dir_unless_overwrite(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    ours = write_recording(tmp_path / "old.h5", make_recording())
    with pytest.raises(
        InvalidInputError,
        match=rf"{re.escape(str(tmp_path))} is not empty and is not a data set; pass --overwrite",
    ):
        prepare_output_dir(tmp_path)
    assert ours.exists()
    prepare_output_dir(tmp_path, overwrite=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_prepare_refuses_dataset_unless_overwrite(tmp_path):
    _write_dataset(tmp_path)
    (tmp_path / "README.txt").write_text("keep me")
    (tmp_path / ".subject_05.h5.0123abcd.tmp").write_bytes(b"left over")
    with pytest.raises(InvalidInputError, match="already holds a data set; pass --overwrite"):
        prepare_output_dir(tmp_path)
    assert is_dataset(tmp_path)
    prepare_output_dir(tmp_path, overwrite=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["README.txt"]


@pytest.mark.parametrize("name", ["manifest.json", "subject_01.h5"])
def test_prepare_never_replaces_foreign_files_named_like_ours(tmp_path, name):
    (tmp_path / name).write_text("someone else's")
    with pytest.raises(InvalidInputError, match=f"{name} is not a him .*even with --overwrite"):
        prepare_output_dir(tmp_path, overwrite=True)
    assert (tmp_path / name).read_text() == "someone else's"


def test_all_exports_resolve():
    for name in him.data.__all__:
        assert getattr(him.data, name) is not None
