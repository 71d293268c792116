"""EDF+/BDF+ import: digital values with their gain, annotations as labels, signals that disagree."""

from __future__ import annotations

import numpy as np
import pytest
from import_fixtures import write_edf

from him.data import detect_format, import_recordings
from him.errors import DataFormatError

pyedflib = pytest.importorskip("pyedflib")

FS = 1000.0
N = 3000


def _signals(seed: int = 0, c: int = 3, scale: float = 300.0) -> np.ndarray:
    return np.random.default_rng(seed).normal(0, scale, (N, c))


def _physical(path) -> np.ndarray:
    r = pyedflib.EdfReader(str(path))
    try:
        return np.stack([r.readSignal(i) for i in range(r.signals_in_file)], axis=1)
    finally:
        r.close()


ANNOTATIONS = [(0.5, 0.5, "fist"), (1.5, -1, "pinch"), (2.0, -1, "rest"), (2.4, 0.3, "fist")]


def test_round_trip_is_lossless_and_labels_follow_annotations(tmp_path):
    path = write_edf(tmp_path / "s.edf", _signals(), FS, annotations=ANNOTATIONS)
    assert detect_format(path) == "edf"
    (rec,) = import_recordings(path)
    assert rec.fs == FS and rec.n_channels == 3 and rec.scale_uV == pytest.approx(0.1, rel=1e-12)
    np.testing.assert_allclose(rec.emg.astype(np.float64) * rec.scale_uV, _physical(path), rtol=0, atol=1e-9)
    assert rec.attrs["quantisation"]["lossless"] is True
    assert rec.attrs["emg_unit"] == "uV" and rec.attrs["emg_unit_source"] == "uV"
    assert rec.attrs["channel_names"] == ["EMG1", "EMG2", "EMG3"] and rec.attrs["file_type"] == "EDF"
    assert rec.attrs["class_names"] == ["fist", "pinch"] and rec.attrs["label_track"] == "cue"
    # fist 0.5 s for 0.5 s; pinch from 1.5 s until the rest at 2.0 s; fist again 2.4–2.7 s
    got = rec.trials[["start", "stop", "motion", "repetition"]].tolist()
    assert got == [(500, 1000, 0, 0), (1500, 2000, 1, 0), (2400, 2700, 0, 1)]


def test_millivolts_default_digital_range(tmp_path):
    """Default digital range −32768…32767 puts a half-count offset on the grid: error ≤ half a count."""
    sig = _signals(scale=0.3)
    path = write_edf(tmp_path / "m.edf", sig, FS, dimension="mV", physical=3.0, digital=(-32768, 32767))
    (rec,) = import_recordings(path)
    gain_uV = 6000.0 / 65535
    assert rec.scale_uV == pytest.approx(gain_uV, rel=1e-9)
    err = np.abs(rec.emg * rec.scale_uV - _physical(path) * 1e3).max()
    assert err <= gain_uV / 2 + 1e-9


def test_bdf_24_bit_is_requantised_without_clipping(tmp_path):
    sig = _signals(scale=2000.0)
    sig[:, 0] += 40_000.0  # a BioSemi-like electrode offset of 40 mV on channel 0
    path = write_edf(tmp_path / "b.bdf", sig, FS, physical=99_999.0, digital=(-8388607, 8388607), bdf=True)
    (rec,) = import_recordings(path)
    q = rec.attrs["quantisation"]
    phys = _physical(path)
    offset = np.asarray(q["offset_removed_uV"])
    assert offset[0] == pytest.approx(40_000, abs=2_000) and abs(offset[1]) < 2_000
    assert np.abs(rec.emg).max() <= 32767
    assert np.abs(rec.emg * rec.scale_uV + offset - phys).max() <= rec.scale_uV / 2 + 1e-9
    assert rec.scale_uV < 0.8  # the signal's ±10 mV range at better than 1 µV, not the offset's


def test_unit_counts_stores_digital_values(tmp_path):
    path = write_edf(tmp_path / "s.edf", _signals(), FS)
    (rec,) = import_recordings(path, unit="counts")
    assert rec.scale_uV == 1.0 and rec.attrs["emg_unit"] == "counts"
    np.testing.assert_allclose(rec.emg * 0.1, _physical(path), atol=1e-9)


def test_signals_of_differing_rates_are_listed(tmp_path):
    sig = [np.zeros(N), np.zeros(N // 2)]
    path = write_edf(tmp_path / "s.edf", sig, [FS, FS / 2], labels=["EMG1", "ACC"])
    with pytest.raises(
        DataFormatError,
        match=r"differ in rate or length \('EMG1' 1000 Hz, 3000 samples; 'ACC' 500 Hz, 1500 samples\)",
    ):
        import_recordings(path)


def test_dimension_without_unit_needs_unit(tmp_path):
    path = write_edf(tmp_path / "s.edf", _signals(), FS, dimension="")
    with pytest.raises(DataFormatError, match=r"unit is unknown.*pass --unit"):
        import_recordings(path)
    (rec,) = import_recordings(path, unit="uV")
    assert rec.attrs["emg_unit_source"] == "uV" and rec.scale_uV == pytest.approx(0.1)


def test_annotations_matching_no_class(tmp_path):
    path = write_edf(tmp_path / "s.edf", _signals(), FS, annotations=ANNOTATIONS)
    with pytest.raises(DataFormatError, match=r"events: 'fist', 'pinch'; classes: 'open', 'close'"):
        import_recordings(path, classes=("open", "close"))


def test_not_an_edf_file(tmp_path):
    path = tmp_path / "bad.edf"
    path.write_bytes(b"0       " + b"x" * 300)
    with pytest.raises(DataFormatError, match=r"bad\.edf: cannot read as EDF/BDF"):
        import_recordings(path)
