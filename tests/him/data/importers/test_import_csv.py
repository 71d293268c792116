"""CSV folder import: the file name pattern, one trial per file, headers, time columns, refusals."""

from __future__ import annotations

import os

import numpy as np
import pytest

from him.data import import_recordings
from him.data.importers.csv_folder import compile_pattern
from him.errors import DataFormatError, InvalidInputError

PATTERN = "S{subject}_G{gesture}_R{repetition}.csv"


def _write(path, values, header=None, fmt="%d", delimiter=","):
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, values, fmt=fmt, delimiter=delimiter, header=header or "", comments="")
    return path


def _folder(tmp_path, *, subjects=(1,), gestures=(0, 1), reps=(1, 2), n=300, c=4):
    rng = np.random.default_rng(0)
    data = {}
    for s in subjects:
        for g in gestures:
            for r in reps:
                v = rng.integers(-500, 500, (n + 10 * g + r, c))
                _write(tmp_path / f"S{s}_G{g}_R{r}.csv", v)
                data[s, g, r] = v
    return data


def test_round_trip_one_recording_per_subject(tmp_path):
    data = _folder(tmp_path, subjects=(1, 2))
    recs = import_recordings(tmp_path, pattern=PATTERN, fs=1000)
    assert [r.subject_id for r in recs] == [1, 2]
    rec = recs[0]
    # ordered by repetition, then motion: G0_R1, G1_R1, G0_R2, G1_R2, one trial each, whole file
    order = [(0, 1), (1, 1), (0, 2), (1, 2)]
    np.testing.assert_array_equal(rec.emg, np.concatenate([data[1, g, r] for g, r in order]))
    assert rec.trials["motion"].tolist() == [0, 1, 0, 1] and rec.trials["repetition"].tolist() == [0, 0, 1, 1]
    lengths = [len(data[1, g, r]) for g, r in order]
    assert (rec.trials["stop"] - rec.trials["start"]).tolist() == lengths
    assert rec.attrs["emg_unit"] == "counts" and rec.scale_uV == 1.0 and rec.attrs["label_track"] == "cue"
    assert rec.attrs["class_names"] == ["gesture_0", "gesture_1"]
    assert [f for f, _ in rec.attrs["provenance"]["files"]] == [f"S1_G{g}_R{r}.csv" for g, r in order]
    assert rec.attrs["provenance"]["source_file"].endswith(PATTERN)


def test_named_gestures_header_and_time_column(tmp_path):
    t = np.arange(400)[:, None] / 1000
    for g in ("fist", "pinch", "rest"):
        v = np.hstack([t, np.full((400, 2), 0.25) * (1 + np.arange(400)[:, None] % 7)])
        _write(tmp_path / "sub3" / f"{g}_1.txt", v, header="time;FDS;EDC", fmt="%.4f", delimiter=";")
    recs = import_recordings(
        tmp_path,
        fmt="csv",
        pattern="sub{subject}/{gesture}_{repetition}.txt",
        fs=1000,
        unit="mV",
        time_column="time",
    )
    (rec,) = recs
    assert rec.subject_id == 3 and rec.attrs["channel_names"] == ["FDS", "EDC"]
    assert rec.attrs["class_names"] == ["fist", "pinch"] and rec.n_trials == 2  # the rest file is rest
    assert rec.scale_uV == pytest.approx(250.0) and rec.attrs["emg_unit_source"] == "mV"
    np.testing.assert_allclose(rec.emg_uV()[:7, 0], 250.0 * np.arange(1, 8))


def test_classes_fix_ids(tmp_path):
    for g in ("open", "close"):
        _write(tmp_path / f"{g}.csv", np.ones((300, 2)))
    (rec,) = import_recordings(tmp_path, pattern="{gesture}.csv", fs=1000, classes=("rest", "close", "open"))
    assert sorted(rec.trials["motion"].tolist()) == [1, 2]
    with pytest.raises(InvalidInputError, match=r"gestures \['close'\] are not among the classes \['open'\]"):
        import_recordings(tmp_path, pattern="{gesture}.csv", fs=1000, classes=("open",))


def test_ragged_rows_name_the_row(tmp_path):
    _write(tmp_path / "S1_G0_R1.csv", np.ones((300, 3)))
    bad = tmp_path / "S1_G1_R1.csv"
    rows = ["1,2,3"] * 300
    rows[16] = "1,2"
    bad.write_text("\n".join(rows) + "\n")
    with pytest.raises(
        DataFormatError,
        match=r"S1_G1_R1\.csv: rows have differing numbers of columns: row 17 has 2 columns, row 1 has 3",
    ):
        import_recordings(tmp_path, pattern=PATTERN, fs=1000)


def test_files_of_differing_channel_counts(tmp_path):
    _write(tmp_path / "S1_G0_R1.csv", np.ones((300, 3)))
    _write(tmp_path / "S1_G1_R1.csv", np.ones((300, 4)))
    with pytest.raises(DataFormatError, match=r"S1_G1_R1\.csv: 4 channels, but S1_G0_R1\.csv has 3"):
        import_recordings(tmp_path, pattern=PATTERN, fs=1000)


def test_pattern_matching_no_file(tmp_path):
    _folder(tmp_path)
    with pytest.raises(
        DataFormatError,
        match=rf"{tmp_path}: no file matches the pattern 'G{{gesture}}\.csv'; "
        r"files seen: S1_G0_R1\.csv, S1_G0_R2\.csv",
    ):
        import_recordings(tmp_path, pattern="G{gesture}.csv", fs=1000)


def test_no_rate_and_no_pattern(tmp_path):
    _folder(tmp_path)
    with pytest.raises(DataFormatError, match=r"states no sampling rate; pass --fs HZ"):
        import_recordings(tmp_path, pattern=PATTERN)
    with pytest.raises(InvalidInputError, match=r"needs --pattern"):
        import_recordings(tmp_path, fmt="csv", fs=1000)


@pytest.mark.parametrize(
    ("pattern", "message"),
    [
        ("../S{subject}_G{gesture}.csv", r"inside the folder: no absolute path and no '\.\.'"),
        ("/etc/{gesture}", r"inside the folder"),
        ("S{subject}.csv", r"has no \{gesture\} field"),
        (
            "{gesture}_{hand}.csv",
            r"unknown pattern field \{hand\}; expected one of: gesture, subject, session, repetition",
        ),
        ("{gesture}_{gesture}.csv", r"has the field \{gesture\} twice"),
    ],
)
def test_bad_patterns(pattern, message):
    with pytest.raises(InvalidInputError, match=message):
        compile_pattern(pattern)


def test_wildcard_and_sessions(tmp_path):
    for sess in (1, 2):
        for g in (0, 1):
            _write(tmp_path / f"x_S1_s{sess}_G{g}.csv", np.ones((300, 2)))
    recs = import_recordings(tmp_path, pattern="*_S{subject}_s{session}_G{gesture}.csv", fs=1000)
    assert [(r.subject_id, r.attrs["session"]) for r in recs] == [(1, 1), (1, 2)]


def test_symlinked_files_and_folders_are_not_followed(tmp_path):
    src = tmp_path / "src"
    outside = tmp_path / "outside"
    _folder(src)
    _write(outside / "S1_G5_R1.csv", np.ones((300, 4)))
    os.symlink(outside / "S1_G5_R1.csv", src / "S1_G5_R1.csv")
    os.symlink(outside, src / "more")
    (rec,) = import_recordings(src, pattern=PATTERN, fs=1000)
    assert 5 not in rec.trials["motion"].tolist() and rec.n_trials == 4
    with pytest.raises(DataFormatError, match="no file matches"):
        import_recordings(src, pattern="more/S{subject}_G{gesture}_R{repetition}.csv", fs=1000)


def test_too_short_session(tmp_path):
    _write(tmp_path / "S1_G0_R1.csv", np.ones((50, 2)))
    with pytest.raises(
        DataFormatError, match=r"is 0\.05 s long \(50 samples at 1000 Hz\); the minimum is 0\.2 s"
    ):
        import_recordings(tmp_path, pattern=PATTERN, fs=1000)
