"""`him generate --export`: frames and ground truth for ML beside the recordings, read back as batches."""

from __future__ import annotations

import json

import numpy as np
import pytest

from him import InvalidInputError
from him.cli import main
from him.data import read_recording
from him.data.export_reader import ExportReader
from teleop.generate.dataset import generate_dataset
from teleop.generate.protocol import Protocol

ONE = Protocol(
    "one",
    n_subjects=1,
    repetitions=1,
    motions=(0,),
    rest_s=0.5,
    lead_in_s=0.5,
    frames="all",
    fps=10.0,
    store_rgb=False,
)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("exp") / "ds"
    generate_dataset(ONE, out, seed=2, progress=False, export="png")
    return out


def test_export_matches_the_recording_and_loads_as_batches(exported) -> None:
    rec = read_recording(exported / "subject_00.h5")
    r = ExportReader(exported)
    assert r.format == "png" and r.sequences == ("subject_00/trial_000",)
    depth, labels, keypoints = next(r.batches(batch_size=1000))
    assert depth.dtype == np.uint16 and labels.dtype == np.uint8
    assert depth.shape == rec.depth.shape == labels.shape and keypoints.shape == (len(depth), 21, 6)
    assert np.array_equal(depth, rec.depth)  # the sensor depth in mm, 0 = no reading
    ideal = r.depth_ideal(0, 0)
    hand = labels[0] >= r.parts.index("palm")
    assert np.median(np.abs(ideal[hand].astype(float) - depth[0][hand])) < 10
    tips = [r.keypoint_names.index(f"{f}_tip") for f in ("thumb", "index", "middle", "ring", "little")]
    seen = 0
    for b in range(len(depth)):
        for t in tips:
            u, v, *_, vis = keypoints[b, t]
            if vis:
                assert (
                    r.parts[labels[b, int(np.floor(v + 0.5)), int(np.floor(u + 0.5))]] in r.keypoint_names[t]
                )
                seen += 1
    assert seen > len(depth)
    meta = json.loads((exported / "export" / "intrinsics.json").read_text())
    assert meta["full_frame"]["fx"] == 580.0 and meta["parts"][0] == "background"


def test_export_is_deterministic_for_a_seed(exported, tmp_path) -> None:
    again = tmp_path / "again"
    generate_dataset(ONE, again, seed=2, progress=False, export="png")
    name = "export/subject_00/trial_000/keypoints.json"
    assert (again / name).read_bytes() == (exported / name).read_bytes()
    assert (again / "export/subject_00/trial_000/labels/000003.png").read_bytes() == (
        exported / "export/subject_00/trial_000/labels/000003.png"
    ).read_bytes()


def test_npz_export_loads_like_png(exported, tmp_path) -> None:
    out = tmp_path / "npz"
    generate_dataset(ONE, out, seed=2, progress=False, export="npz")
    a, b = ExportReader(out), ExportReader(exported)
    assert a.format == "npz"
    for x, y in zip(next(a.batches(4)), next(b.batches(4)), strict=True):
        assert np.array_equal(x, y)


def test_an_unknown_export_format_is_refused_listing_the_formats(tmp_path, capsys) -> None:
    with pytest.raises(InvalidInputError, match=r"unknown export format 'jpeg'; expected one of: png, npz"):
        generate_dataset(ONE, tmp_path / "x", progress=False, export="jpeg")
    with pytest.raises(SystemExit):
        main(["generate", "--out", str(tmp_path / "y"), "--export", "tiff"])
    assert "unknown export format 'tiff'; expected one of: png, npz" in capsys.readouterr().err
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


def test_an_existing_export_is_refused_and_overwrite_removes_only_what_it_wrote(tmp_path) -> None:
    out = tmp_path / "ds"
    generate_dataset(ONE, out, seed=1, progress=False, export="npz")
    mine = out / "export" / "subject_00" / "notes.txt"
    mine.write_text("keep me")
    with pytest.raises(InvalidInputError, match=r"export already holds an export; pass --overwrite"):
        generate_dataset(ONE, out, seed=1, progress=False, export="npz")
    generate_dataset(ONE, out, seed=1, progress=False, export="png", overwrite=True)
    assert mine.read_text() == "keep me"
    assert not list(out.glob("export/subject_00/trial_000/frames.npz"))
    assert ExportReader(out).format == "png"


def test_a_foreign_export_folder_is_refused_even_with_overwrite(tmp_path) -> None:
    (tmp_path / "ds" / "export").mkdir(parents=True)
    (tmp_path / "ds" / "export" / "mine.png").write_bytes(b"x")
    with pytest.raises(InvalidInputError, match=r"holds no export index \(export.json\); refusing"):
        generate_dataset(ONE, tmp_path / "ds", progress=False, export="png", overwrite=True)


@pytest.mark.parametrize(
    ("sequence", "frame", "message"),
    [
        (
            0,
            10_000,
            r"frame 10000 does not exist in subject_00/trial_000: the sequence has \d+ frames \(0–\d+\)",
        ),
        (0, -1, r"frame -1 does not exist in subject_00/trial_000"),
        (5, 0, r"sequence 5 does not exist; the export has 1 sequences \(0–0\)"),
        ("subject_09/trial_000", 0, r"unknown sequence 'subject_09/trial_000'"),
    ],
)
def test_a_frame_beyond_the_recording_is_refused(exported, sequence, frame, message) -> None:
    with pytest.raises(InvalidInputError, match=message):
        ExportReader(exported).frame(sequence, frame)
