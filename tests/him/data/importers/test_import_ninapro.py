"""NinaPro .mat import: v5 (scipy) and v7.3 (HDF5) files, stimulus keys, repetitions, refusals."""

from __future__ import annotations

import h5py
import numpy as np
import pytest
import scipy.io
from import_fixtures import write_mat_v73

from him.data import detect_format, import_recordings
from him.errors import DataFormatError

FS = 2000
N = 4000


def _session(float_emg: bool = True) -> dict[str, np.ndarray]:
    """Two movements × two repetitions: restimulus 1, 2, 1, 2 with rerepetition 1, 1, 2, 2."""
    rng = np.random.default_rng(0)
    counts = rng.integers(-20000, 20000, (N, 3))
    stim = np.zeros(N)
    rep = np.zeros(N)
    for a, m, r in [(400, 1, 1), (1200, 2, 1), (2000, 1, 2), (2800, 2, 2)]:
        stim[a : a + 600], rep[a : a + 600] = m, r
    cue = np.roll(stim, -50)  # the cue leads the movement
    return {
        "emg": counts * 1e-7 if float_emg else counts.astype(np.float64),  # V on a 0.1 µV grid, or counts
        "restimulus": stim[:, None],
        "rerepetition": rep[:, None],
        "stimulus": cue[:, None],
        "repetition": rep[:, None],
        "subject": np.array([[7.0]]),
        "exercise": np.array([[2.0]]),
        "frequency": np.array([[float(FS)]]),
        "_counts": counts,
    }


def _save_v5(path, d):
    scipy.io.savemat(path, {k: v for k, v in d.items() if not k.startswith("_")})
    return path


def _save_v73(path, d):
    return write_mat_v73(path, {k: v for k, v in d.items() if not k.startswith("_")})


@pytest.mark.parametrize("save", [_save_v5, _save_v73], ids=["v5", "v7.3"])
def test_round_trip(tmp_path, save):
    d = _session()
    path = save(tmp_path / "S7_E2_A1.mat", d)
    assert detect_format(path) == "ninapro"
    (rec,) = import_recordings(path, unit="V")
    assert rec.fs == FS and rec.subject_id == 7 and rec.n_channels == 3
    assert rec.scale_uV == pytest.approx(0.1, rel=1e-12)
    np.testing.assert_array_equal(rec.emg, d["_counts"])  # 0.1 µV grid: lossless
    assert rec.attrs["label_track"] == "observed" and rec.attrs["label_key"] == "restimulus"
    assert rec.attrs["class_names"] == ["rest", "movement_1", "movement_2"]
    assert rec.attrs["exercise"] == 2 and rec.attrs["repetition_source"] == "field"
    got = rec.trials[["start", "stop", "motion", "repetition"]].tolist()
    assert got == [(400, 1000, 1, 0), (1200, 1800, 2, 0), (2000, 2600, 1, 1), (2800, 3400, 2, 1)]


def test_stimulus_is_a_cue_track(tmp_path):
    d = _session()
    del d["restimulus"], d["rerepetition"]
    (rec,) = import_recordings(_save_v5(tmp_path / "s.mat", d), unit="V", classes=("rest", "open", "close"))
    assert rec.attrs["label_track"] == "cue" and rec.attrs["label_key"] == "stimulus"
    assert rec.attrs["class_names"] == ["rest", "open", "close"]
    assert rec.trials["start"].tolist() == [350, 1150, 1950, 2750]


def test_integer_counts_need_no_unit(tmp_path):
    (rec,) = import_recordings(_save_v5(tmp_path / "s.mat", _session(float_emg=False)))
    assert rec.attrs["emg_unit"] == "counts" and rec.scale_uV == 1.0


def test_float_emg_without_unit_is_refused(tmp_path):
    with pytest.raises(DataFormatError, match=r"s\.mat: the EMG unit is unknown.*pass --unit uV, mV or V"):
        import_recordings(_save_v5(tmp_path / "s.mat", _session()))


def test_no_rate_needs_fs(tmp_path):
    d = _session()
    del d["frequency"]
    path = _save_v5(tmp_path / "s.mat", d)
    with pytest.raises(DataFormatError, match=r"states no sampling rate; pass --fs HZ"):
        import_recordings(path, unit="V")
    assert import_recordings(path, unit="V", fs=2000)[0].fs == 2000


@pytest.mark.parametrize("save", [_save_v5, _save_v73], ids=["v5", "v7.3"])
def test_without_ninapro_keys_lists_what_it_has(tmp_path, save):
    path = save(tmp_path / "other.mat", {"data": np.zeros((10, 2)), "fs": np.array([[100.0]])})
    with pytest.raises(
        DataFormatError,
        match=r"not a NinaPro file: it needs 'emg' and 'restimulus' \(or 'stimulus'\), "
        r"and has \['data', 'fs'\]",
    ):
        import_recordings(path)


def test_labels_of_other_length(tmp_path):
    d = _session()
    d["restimulus"] = d["restimulus"][:-5]
    with pytest.raises(DataFormatError, match=r"'restimulus' has shape \(3995, 1\); expected 4000 values"):
        import_recordings(_save_v5(tmp_path / "s.mat", d), unit="V")


def test_v73_with_external_link_is_refused(tmp_path):
    path = _save_v73(tmp_path / "s.mat", _session())
    with h5py.File(path, "a") as f:
        f["glove"] = h5py.ExternalLink("/etc/passwd", "/x")
    with pytest.raises(DataFormatError, match=r"'glove' is an external link"):
        import_recordings(path, unit="V")
