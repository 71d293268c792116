"""NPZ import (generic keys) and the real Myo files through the same path as every format."""

from __future__ import annotations

import numpy as np
import pytest

from him.data import MYO_CLASS_NAMES, MYO_ROOT, detect_format, import_recordings, load_myo_recording
from him.errors import DataFormatError

needs_myo = pytest.mark.skipif(not MYO_ROOT.is_dir(), reason=f"real Myo recordings not found at {MYO_ROOT}")


def _npz(path, **arrays):
    n = 1000
    rng = np.random.default_rng(0)
    label = np.zeros(n, np.int64)
    label[100:300], label[400:600], label[700:900] = 2, 1, 2
    base = {
        "emg": rng.normal(0, 1e-4, (n, 3)),
        "label": label,
        "fs": np.float64(1000.0),
        "unit": np.str_("V"),
    }
    base.update(arrays)
    np.savez(path, **{k: v for k, v in base.items() if v is not None})
    return path


def test_round_trip(tmp_path):
    path = _npz(
        tmp_path / "s.npz",
        class_names=np.array(["rest", "open", "close"]),
        subject=np.int64(4),
        session=np.int64(2),
    )
    assert detect_format(path) == "npz"
    (rec,) = import_recordings(path)
    src = np.load(path)["emg"] * 1e6
    assert rec.subject_id == 4 and rec.attrs["session"] == 2 and rec.fs == 1000.0
    assert rec.attrs["class_names"] == ["rest", "open", "close"] and rec.attrs["emg_unit_source"] == "V"
    # floating-point µV on no grid: full-range int16, error at most half a count
    assert np.abs(rec.emg).max() == 32767
    assert np.abs(rec.emg.astype(np.float64) * rec.scale_uV - src).max() <= rec.scale_uV / 2 * (1 + 1e-9)
    assert rec.attrs["quantisation"]["lossless"] is False
    assert rec.trials[["start", "stop", "motion", "repetition"]].tolist() == [
        (100, 300, 2, 0),
        (400, 600, 1, 0),
        (700, 900, 2, 1),
    ]
    prov = rec.attrs["provenance"]
    assert prov["source_file"] == "s.npz" and prov["importer"] == "npz" and len(prov["sha256"]) == 64


def test_rest_label_and_repetition_keys(tmp_path):
    label = np.full(1000, -1)
    label[100:300], label[500:700] = 0, 0
    rep = np.zeros(1000, np.int64)
    rep[500:700] = 5
    path = _npz(tmp_path / "s.npz", label=label, rest_label=np.int64(-1), repetition=rep)
    (rec,) = import_recordings(path)
    assert rec.trials[["motion", "repetition"]].tolist() == [(0, 0), (0, 5)]
    assert rec.attrs["repetition_source"] == "field"


def test_missing_keys_and_bad_unit(tmp_path):
    np.savez(tmp_path / "a.npz", signal=np.zeros((10, 2)))
    with pytest.raises(DataFormatError, match=r"a\.npz: key 'emg' is missing; the archive has \['signal'\]"):
        import_recordings(tmp_path / "a.npz")
    with pytest.raises(DataFormatError, match=r"unit 'furlongs' is not one of: uV, mV, V, counts"):
        import_recordings(_npz(tmp_path / "b.npz", unit=np.str_("furlongs")))
    with pytest.raises(DataFormatError, match=r"'label' must have shape \(1000,\) like emg, got \(999,\)"):
        import_recordings(_npz(tmp_path / "c.npz", label=np.zeros(999, np.int64)))


def test_pickled_member_is_refused(tmp_path):
    path = tmp_path / "p.npz"
    np.savez(path, emg=np.zeros((1000, 2)), label=np.array([{"x": 1}] * 1000, dtype=object))
    with pytest.raises(DataFormatError, match=r"p\.npz: cannot read as \.npz"):
        import_recordings(path)


def test_non_finite_samples(tmp_path):
    emg = np.zeros((1000, 3))
    emg[10, 1] = np.nan
    with pytest.raises(
        DataFormatError, match=r"EMG holds 1 NaN or infinite sample\(s\) \(first in channel 1\)"
    ):
        import_recordings(_npz(tmp_path / "n.npz", emg=emg))


@needs_myo
@pytest.mark.real_data
@pytest.mark.parametrize("name", ["right_hand/69069-1.npz", "right_hand/12345-2.npz", "left_hand/6666-1.npz"])
def test_myo_file_matches_the_myo_loader(name):
    path = MYO_ROOT / name
    assert detect_format(path) == "myo"
    (rec,) = import_recordings(path)
    ref = load_myo_recording(path)
    for field in ("emg", "emg_label", "emg_trial", "trials"):
        np.testing.assert_array_equal(getattr(rec, field), getattr(ref, field))
    assert (rec.subject_id, rec.fs, rec.scale_uV) == (ref.subject_id, ref.fs, ref.scale_uV)
    for key in (
        "session",
        "emg_unit",
        "label_track",
        "class_names",
        "channel_names",
        "fixes",
        "fs_estimated_hz",
    ):
        assert rec.attrs[key] == ref.attrs[key], key
    assert rec.attrs["class_names"] == list(MYO_CLASS_NAMES) and rec.attrs["provenance"]["importer"] == "myo"


@needs_myo
@pytest.mark.real_data
@pytest.mark.slow
def test_myo_folder_is_detected_and_has_sessions():
    assert detect_format(MYO_ROOT) == "myo"
    recs = import_recordings(MYO_ROOT / "right_hand", fmt="myo")
    keys = [(r.subject_id, r.attrs["session"]) for r in recs]
    assert len(keys) == len(set(keys)) >= 38
    assert {s for sid, s in keys if sid == 12345} == {1, 2, 3}


def test_folder_skips_symbolic_links_and_hidden_files(tmp_path):
    src, outside = tmp_path / "src", tmp_path / "outside"
    src.mkdir()
    outside.mkdir()
    _npz(src / "a.npz")
    _npz(outside / "b.npz", subject=np.int64(9))
    (src / "b.npz").symlink_to(outside / "b.npz")
    (src / "linked").symlink_to(outside, target_is_directory=True)
    _npz(src / ".hidden.npz", subject=np.int64(8))
    recs = import_recordings(src)
    assert [r.attrs["provenance"]["source_file"] for r in recs] == ["a.npz"]
