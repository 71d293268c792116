"""The reader of an ML export (PNG / JSON), on a hand-written export folder: no MuJoCo needed."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from him.data.export_reader import ExportReader
from him.errors import DataFormatError, InvalidInputError

PARTS = ["background", "body", "palm", "thumb", "index", "middle", "ring", "little", "object"]


def _export(root, n_frames=3):
    seq = root / "subject_00" / "trial_000"
    files, frames = [], []
    for i in range(n_frames):
        for kind, img in (
            ("depth", np.full((4, 5), 800 + i, np.uint16)),
            ("depth_ideal", np.full((4, 5), 799 + i, np.uint16)),
            ("labels", np.full((4, 5), i, np.uint8)),
        ):
            (seq / kind).mkdir(parents=True, exist_ok=True)
            cv2.imwrite(str(seq / kind / f"{i:06d}.png"), img)
            files.append(f"subject_00/trial_000/{kind}/{i:06d}.png")
        frames.append(
            {
                "frame": i,
                "keypoints_uv": [[i, 1.0]] * 21,
                "keypoints_cam_m": [[0.0, 0.0, 0.8]] * 21,
                "visible": [1] * 20 + [0],
            }
        )
    (seq / "keypoints.json").write_text(json.dumps({"frames": frames}))
    files.append("subject_00/trial_000/keypoints.json")
    (root / "intrinsics.json").write_text(
        json.dumps({"parts": PARTS, "keypoints": [f"k{i}" for i in range(21)]})
    )
    (root / "export.json").write_text(
        json.dumps({"format": "him-export", "export_format": "png", "files": files})
    )
    return root


def test_reader_yields_depth_labels_keypoints_batches(tmp_path) -> None:
    r = ExportReader(_export(tmp_path))
    batches = list(r.batches(batch_size=2))
    assert [len(b.depth) for b in batches] == [2, 1]
    depth, labels, kp = batches[0]
    assert depth.dtype == np.uint16 and depth[1, 0, 0] == 801 and labels[1, 0, 0] == 1
    assert (
        kp.shape == (2, 21, 6)
        and kp[1, 0, 0] == 1
        and kp[0, 20, 5] == 0
        and kp[0, 0, 4] == pytest.approx(0.8)
    )
    assert r.depth_ideal(0, 2)[0, 0] == 801


def test_reader_refuses_a_folder_without_an_export(tmp_path) -> None:
    with pytest.raises(DataFormatError, match=r"holds no readable export \(export.json, intrinsics.json\)"):
        ExportReader(tmp_path)
    (tmp_path / "export.json").write_text('{"format": "other"}')
    (tmp_path / "intrinsics.json").write_text("{}")
    with pytest.raises(DataFormatError, match=r"is not the index of a him export"):
        ExportReader(tmp_path)


@pytest.mark.parametrize("size", [0, -3, 1.5, True])
def test_reader_refuses_a_bad_batch_size(tmp_path, size) -> None:
    with pytest.raises(InvalidInputError, match=r"batch_size must be an integer ≥ 1, got"):
        next(ExportReader(_export(tmp_path)).batches(size))


def test_reader_refuses_a_frame_beyond_the_sequence_and_a_missing_image(tmp_path) -> None:
    r = ExportReader(_export(tmp_path))
    with pytest.raises(
        InvalidInputError,
        match=r"frame 3 does not exist in subject_00/trial_000: the sequence has 3 frames \(0–2\)",
    ):
        r.frame(0, 3)
    (tmp_path / "subject_00/trial_000/depth/000001.png").unlink()
    with pytest.raises(DataFormatError, match=r"000001.png is missing or not an image"):
        r.frame(0, 1)
