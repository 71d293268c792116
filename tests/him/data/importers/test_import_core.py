"""The shared parts of the importers: quantisation, label tracks, trials, options, format detection."""

from __future__ import annotations

import numpy as np
import pytest

from him.data import detect_format, import_recordings
from him.data.importers import ImportOptions, parse_unit, quantise_uV
from him.data.importers.labels import build_trials, events_to_labels, integer_labels, resolve_classes
from him.errors import DataFormatError, InvalidInputError


def test_quantise_keeps_a_grid_that_fits():
    counts = np.array([[-3, 0], [5, 32000]])
    q = quantise_uV(counts * 0.05)
    assert q.scale_uV == 0.05 and q.lossless and q.max_error_uV < 1e-9
    np.testing.assert_array_equal(q.counts, counts)


def test_quantise_uses_the_full_range_off_grid():
    x = np.array([[0.0, 1.234567], [-7.5, 3.3333333]])
    q = quantise_uV(x)
    assert q.scale_uV == pytest.approx(7.5 / 32767)
    assert q.counts.min() == -32767 and not q.lossless
    assert q.max_error_uV <= q.scale_uV / 2 * (1 + 1e-9)


def test_quantise_grid_too_fine_for_int16_takes_a_multiple():
    counts = np.array([[-100_000], [3], [99_999]])  # 24-bit counts of 0.03125 µV
    q = quantise_uV(counts * 0.03125, step_uV=0.03125)
    assert q.scale_uV == pytest.approx(0.03125 * 4)  # ceil(100000 / 32767) = 4
    assert np.abs(q.counts).max() <= 32767 and q.max_error_uV <= q.scale_uV / 2


def test_quantise_removes_a_large_offset_only():
    rng = np.random.default_rng(0)
    x = rng.normal(0, 100, (1000, 2))
    x[:, 1] += 50_000
    q = quantise_uV(x)
    assert q.offset_uV[1] == pytest.approx(50_000, abs=500) and q.scale_uV < 0.05
    q0 = quantise_uV(rng.normal(0, 100, (1000, 2)))
    assert not np.any(q0.offset_uV)


def test_quantise_exact_counts():
    assert quantise_uV(np.array([[1.0], [-4.0]]), step_uV=1.0, exact=True).counts.tolist() == [[1], [-4]]
    with pytest.raises(InvalidInputError, match=r"not integer multiples of 1"):
        quantise_uV(np.array([[1.5], [2.0]]), step_uV=1.0, exact=True)
    with pytest.raises(
        InvalidInputError, match=r"spans ±1000000 counts even after removing per-channel offsets"
    ):
        quantise_uV(np.array([[-1e6], [1e6]]), step_uV=1.0, exact=True)
    q = quantise_uV(np.array([[0.0], [60000.0], [2000.0]]), step_uV=1.0, exact=True)  # unsigned counts
    assert (
        q.offset_uV.tolist() == [30000.0]
        and q.lossless
        and q.counts[:, 0].tolist() == [-30000, 30000, -28000]
    )


@pytest.mark.parametrize(
    ("text", "unit"),
    [
        ("µV", "uV"),
        ("microvolts", "uV"),
        (" uV ", "uV"),
        ("mV", "mV"),
        ("Volts", "V"),
        ("ADU", "counts"),
        ("Hz", None),
    ],
)
def test_parse_unit(text, unit):
    assert parse_unit(text) == unit


def test_events_to_labels_by_hand():
    labels = events_to_labels(10, np.array([2, 5, 8]), np.array([0, -1, 1]), np.array([-1, -1, 9]))
    assert labels.tolist() == [-1, -1, 0, 0, 0, -1, -1, -1, 1, -1]


def test_resolve_classes():
    names, ids = resolve_classes(["start", "fist", "Rest", "pinch"], None, "f")
    assert names == ["start", "fist", "pinch"] and ids == {"start": 0, "fist": 1, "pinch": 2}
    names, ids = resolve_classes(["start", "Fist", "rest"], ("rest", "fist"), "f")
    assert names == ["rest", "fist"] and ids == {"Fist": 1}


def test_integer_labels_default_names_and_short_classes():
    labels, names = integer_labels(
        np.array([0.0, 2.0, 0.0, 1.0]), rest_value=0, classes=None, prefix="m", where="f"
    )
    assert labels.tolist() == [-1, 2, -1, 1] and names == ["rest", "m_1", "m_2"]
    with pytest.raises(DataFormatError, match=r"labels go up to 2 but 2 class names were given"):
        integer_labels(np.array([0, 2]), rest_value=0, classes=("rest", "a"), prefix="m", where="f")
    with pytest.raises(DataFormatError, match=r"labels must be integers"):
        integer_labels(np.array([0.5]), rest_value=0, classes=None, prefix="m", where="f")


def test_build_trials_split_and_field():
    labels = np.array([-1, 1, 1, 1, 1, -1, 2, 2, -1, 1], np.int16)
    split = np.array([0, 0, 0, 1, 1, 1, 1, 1, 1, 1])
    trials, emg_trial, source = build_trials(labels, split=split)
    assert trials[["start", "stop", "motion", "repetition"]].tolist() == [
        (1, 3, 1, 0),
        (3, 5, 1, 1),
        (6, 8, 2, 0),
        (9, 10, 1, 2),
    ]
    assert emg_trial.tolist() == [-1, 0, 0, 1, 1, -1, 2, 2, -1, 3] and source == "run"
    rep = np.array([0, 1, 1, 2, 2, 0, 1, 1, 0, 3])
    trials, _, source = build_trials(labels, split=split, repetition=rep)
    assert trials["repetition"].tolist() == [0, 1, 0, 2] and source == "field"


def test_build_trials_falls_back_to_runs_on_repeated_numbers(caplog):
    labels = np.array([1, 1, -1, 1, 1], np.int16)
    trials, _, source = build_trials(labels, repetition=np.ones(5, np.int64), where="f.mat")
    assert source == "run" and trials["repetition"].tolist() == [0, 1]
    assert "numbered by run instead" in caplog.text


def test_options_are_checked():
    with pytest.raises(InvalidInputError, match=r"unknown unit 'nV'; expected one of: uV, mV, V, counts"):
        ImportOptions(unit="nV")
    with pytest.raises(InvalidInputError, match=r"session must be an integer ≥ 1, got 0"):
        ImportOptions(session=0)
    with pytest.raises(InvalidInputError, match=r"fs = 0.001 Hz is not a plausible sampling rate"):
        ImportOptions(fs=0.001)
    with pytest.raises(InvalidInputError, match=r"classes must be distinct non-empty names"):
        ImportOptions(classes=("a", "A"))
    with pytest.raises(
        InvalidInputError, match=r"unknown import option\(s\) \['rate'\]; expected one of: fs, unit"
    ):
        import_recordings("x", rate=3)
    with pytest.raises(
        InvalidInputError, match=r"unknown import format 'wav'; expected one of: xdf, edf, ninapro"
    ):
        import_recordings("x", fmt="wav")


def test_unknown_format_lists_the_known_ones(tmp_path):
    p = tmp_path / "x.wav"
    p.write_bytes(b"RIFF" + bytes(100))
    with pytest.raises(
        DataFormatError,
        match=r"x\.wav: not a file of a known format; the known formats are "
        r"xdf: .*; edf: .*; ninapro: .*; csv: .*; npz: .*; myo: ",
    ):
        detect_format(p)
    with pytest.raises(DataFormatError, match=r"holds no file of a known format"):
        import_recordings(tmp_path)


def test_folder_of_several_formats_needs_format(tmp_path):
    np.savez(tmp_path / "a.npz", emg=np.zeros((300, 2)), label=np.zeros(300, np.int64))
    (tmp_path / "b.xdf").write_bytes(b"XDF:")
    with pytest.raises(
        DataFormatError, match=r"files of several formats \(1 npz, 1 xdf\); choose one with --format"
    ):
        detect_format(tmp_path)
