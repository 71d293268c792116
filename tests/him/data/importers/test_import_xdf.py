"""XDF import: the EMG stream, markers as labels, units and the streams that are refused."""

from __future__ import annotations

import numpy as np
import pytest
from import_fixtures import XdfStream, write_xdf

from him.data import detect_format, import_recordings
from him.errors import DataFormatError

pytest.importorskip("pyxdf")

FS = 1000.0
N = 3000
T0 = 100.0


def _emg(
    fmt: str = "int16", units: str = "microvolts", name: str = "Delsys", type_: str = "EMG"
) -> XdfStream:
    rng = np.random.default_rng(0)
    values = rng.integers(-2000, 2000, (N, 4))
    values = values.astype(np.int16) if fmt == "int16" else (values * 0.25e-3).astype(np.float64)
    return XdfStream(
        name,
        type_,
        FS,
        fmt,
        values,
        T0 + np.arange(N) / FS,
        labels=["FDS", "FDP", "EDC", "ECU"],
        units=[units] * 4,
    )


def _markers(texts=("fist", "rest", "pinch", "rest"), times=(0.5, 1.0, 1.5, 2.2), name="Cues") -> XdfStream:
    return XdfStream(name, "Markers", 0, "string", list(texts), [T0 + t for t in times])


def test_round_trip_int16_microvolts(tmp_path):
    src = _emg()
    path = write_xdf(tmp_path / "s.xdf", [src, _markers()])
    assert detect_format(path) == "xdf"
    (rec,) = import_recordings(path)
    assert rec.fs == FS and rec.n_samples == N and rec.scale_uV == 1.0
    np.testing.assert_array_equal(rec.emg, src.samples)  # lossless: int16 µV stored as they are
    assert rec.attrs["class_names"] == ["fist", "pinch"]
    assert rec.attrs["channel_names"] == ["FDS", "FDP", "EDC", "ECU"]
    assert rec.attrs["emg_unit"] == "uV" and rec.attrs["emg_unit_source"] == "microvolts"
    assert rec.attrs["label_track"] == "cue" and rec.attrs["session"] == 1
    assert rec.attrs["markers"] == "Cues" and rec.attrs["provenance"]["importer"] == "xdf"
    assert rec.attrs["provenance"]["reader"].startswith("pyxdf ")
    # fist from 0.5 s to the rest marker at 1.0 s; pinch from 1.5 s to 2.2 s
    assert rec.trials[["start", "stop", "motion", "repetition"]].tolist() == [
        (500, 1000, 0, 0),
        (1500, 2200, 1, 0),
    ]
    assert set(rec.emg_label[:500]) == {-1} and set(rec.emg_label[500:1000]) == {0}


def test_float_millivolts_scaled_exactly(tmp_path):
    src = XdfStream(
        "amp",
        "EMG",
        FS,
        "double64",
        np.zeros((N, 2)),
        T0 + np.arange(N) / FS,
        labels=["a", "b"],
        units=["mV", "mV"],
    )
    counts = np.random.default_rng(1).integers(-30000, 30000, (N, 2))
    src.samples = counts * 0.5e-3  # mV on a 0.5 µV grid
    (rec,) = import_recordings(write_xdf(tmp_path / "f.xdf", [src, _markers()]))
    assert rec.scale_uV == pytest.approx(0.5, rel=1e-12)
    np.testing.assert_array_equal(rec.emg, counts)
    assert rec.attrs["quantisation"]["lossless"] is True


def test_classes_fix_ids_and_repetitions_count_runs(tmp_path):
    marks = _markers(("pinch", "rest", "pinch", "rest", "fist"), (0.2, 0.6, 1.0, 1.4, 2.0))
    (rec,) = import_recordings(
        write_xdf(tmp_path / "s.xdf", [_emg(), marks]), classes=("rest", "fist", "pinch")
    )
    assert rec.attrs["class_names"] == ["rest", "fist", "pinch"]
    assert rec.trials[["motion", "repetition"]].tolist() == [(2, 0), (2, 1), (1, 0)]
    assert rec.trials["stop"][-1] == N  # the last cue holds to the end of the recording


def test_no_marker_stream_gives_no_trials(tmp_path, caplog):
    (rec,) = import_recordings(write_xdf(tmp_path / "s.xdf", [_emg()]))
    assert rec.n_trials == 0 and "no marker stream" in caplog.text


def test_no_emg_like_stream_lists_the_streams(tmp_path):
    path = write_xdf(tmp_path / "s.xdf", [_emg(name="BioSemi", type_="EEG"), _markers()])
    with pytest.raises(DataFormatError, match=r"no EMG-like stream.*'BioSemi' \(type 'EEG'.*--emg-stream"):
        import_recordings(path)
    (rec,) = import_recordings(path, emg_stream="BioSemi")
    assert rec.n_channels == 4


def test_several_emg_streams_are_named(tmp_path):
    path = write_xdf(tmp_path / "s.xdf", [_emg(name="left"), _emg(name="right"), _markers()])
    with pytest.raises(
        DataFormatError, match=r"2 EMG-like streams \('left', 'right'\); choose one with --emg-stream"
    ):
        import_recordings(path)
    assert import_recordings(path, emg_stream="right")[0].attrs["stream"] == "right"
    with pytest.raises(DataFormatError, match=r"no stream named 'middle'.*the file has: 'left'"):
        import_recordings(path, emg_stream="middle")


def test_several_marker_streams_are_named(tmp_path):
    path = write_xdf(tmp_path / "s.xdf", [_emg(), _markers(name="a"), _markers(name="b")])
    with pytest.raises(
        DataFormatError, match=r"2 marker streams \('a', 'b'\); choose one with --marker-stream"
    ):
        import_recordings(path)
    assert import_recordings(path, marker_stream="b")[0].attrs["markers"] == "b"


def test_markers_matching_no_class_are_listed(tmp_path):
    path = write_xdf(tmp_path / "s.xdf", [_emg(), _markers(("start", "fist", "stop"), (0.1, 0.5, 2.0))])
    with pytest.raises(
        DataFormatError,
        match=r"no event names one of the classes; "
        r"events: 'start', 'fist', 'stop'; classes: 'pinch', 'tripod'",
    ):
        import_recordings(path, classes=("pinch", "tripod"))


def test_unknown_unit_float_needs_unit(tmp_path):
    path = write_xdf(tmp_path / "s.xdf", [_emg("double64", units=""), _markers()])
    with pytest.raises(DataFormatError, match=r"unit is unknown \(counts\).*pass --unit uV, mV or V"):
        import_recordings(path)
    (rec,) = import_recordings(path, unit="V")
    assert rec.attrs["emg_unit"] == "uV" and rec.attrs["emg_unit_source"] == "V"


def test_truncated_file_is_refused(tmp_path):
    path = write_xdf(tmp_path / "s.xdf", [_emg(), _markers()], truncate=3000)
    with pytest.raises(DataFormatError, match=r"s\.xdf: .*corrupt|s\.xdf: cannot read as XDF"):
        import_recordings(path)


def test_too_short_is_refused(tmp_path):
    short = XdfStream("amp", "EMG", FS, "int16", np.ones((150, 2), np.int16), T0 + np.arange(150) / FS)
    with pytest.raises(
        DataFormatError, match=r"0\.15 s long \(150 samples at 1000 Hz\); the minimum is 0\.2 s.*200 samples"
    ):
        import_recordings(write_xdf(tmp_path / "s.xdf", [short]))
