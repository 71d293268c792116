"""Export of a synthetic data set's frames and ground truth for ML, laid out like the field's hand data sets.

``OUT/export/`` beside the HDF5 recordings holds, per subject and trial (one *sequence*)::

    export/
      export.json                      index: format, frame count, every file written (for --overwrite)
      intrinsics.json                  camera: full-frame and crop intrinsics, depth unit, part and
                                       keypoint names
      subject_00/trial_000/
        keypoints.json                 per frame: 21 keypoints (u, v in crop pixels; x, y, z in camera
                                       metres; visibility), palm centre, crop origin and intrinsics,
                                       camera pose
        depth/000000.png …             (png) 16-bit sensor depth, millimetres, 0 = no reading
        depth_ideal/000000.png …       (png) 16-bit noise-free depth, millimetres, 0 = nothing hit
        labels/000000.png …            (png) 8-bit part labels (intrinsics.json "parts")
        frames.npz                     (npz) the same three stacks, (n, H, W) each

Frames are the sequence's Kinect crops (the recording's ``depth``), in the unmirrored image of
:mod:`teleop.sim.ground_truth`. Writing is per subject in the generating worker; the data set's writer
moves the subjects' folders into place and writes the index. Only files the index lists are ever
removed (``--overwrite``), and then the folders this layout names if they are left empty.
:class:`him.data.export_reader.ExportReader` reads it back without MuJoCo.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from him import __version__
from him._validation import format_choices
from him.depth.camera import KINECT_V1
from him.errors import InvalidInputError
from teleop.sim.ground_truth import KEYPOINT_NAMES, PART_NAMES, FrameTruth
from teleop.sim.kinect import KinectCrop

__all__ = [
    "EXPORT_DIR",
    "EXPORT_FORMATS",
    "EXPORT_INDEX",
    "SubjectExporter",
    "check_export_dir",
    "check_export_format",
    "install_export",
    "write_intrinsics",
]

EXPORT_FORMATS: tuple[str, ...] = ("png", "npz")
"""``png``: one 16-bit PNG per frame and image kind; ``npz``: one compressed stack per sequence."""
EXPORT_DIR = "export"
"""The export's folder inside the data set's output directory."""
EXPORT_INDEX = "export.json"
"""The export's index file (format marker and the list of files written)."""
_FORMAT_MARK = "him-export"


def check_export_format(fmt: object) -> str:
    """Return ``fmt`` if it is one of :data:`EXPORT_FORMATS`; raise listing them otherwise."""
    if not isinstance(fmt, str) or fmt not in EXPORT_FORMATS:
        raise InvalidInputError(
            f"unknown export format {fmt!r}; expected one of: {format_choices(EXPORT_FORMATS)}"
        )
    return fmt


def _read_index(d: Path) -> dict[str, Any] | None:
    try:
        index = json.loads((d / EXPORT_INDEX).read_text())
    except (OSError, ValueError):
        return None
    return index if isinstance(index, dict) and index.get("format") == _FORMAT_MARK else None


def check_export_dir(out: str | os.PathLike[str], *, overwrite: bool = False) -> None:
    """Raise unless ``out/export`` may receive an export; change nothing.

    Absent or empty: fine. Holding an export of ours (its index): refused unless ``overwrite``.
    Anything else in it: refused even with ``overwrite`` (nothing there is known to be ours).
    """
    d = Path(out) / EXPORT_DIR
    if d.exists() and not d.is_dir():
        raise InvalidInputError(f"{d} exists and is not a directory; move it away to export frames")
    if not d.exists() or not any(d.iterdir()):
        return
    if _read_index(d) is None:
        raise InvalidInputError(
            f"{d} is not empty and holds no export index ({EXPORT_INDEX}); refusing to write an export "
            "into it even with --overwrite: move it away or choose another output directory"
        )
    if not overwrite:
        raise InvalidInputError(
            f"{d} already holds an export; pass --overwrite (overwrite=True) to replace the files it wrote"
        )


def _remove_export(d: Path) -> None:
    """Remove the files the index of ``d`` lists, then the index and the folders left empty."""
    index = _read_index(d)
    if index is None:
        return
    dirs: set[Path] = set()
    for rel in index.get("files", []):
        p = (d / rel).resolve()
        if d.resolve() not in p.parents:
            continue  # never outside the export
        if p.is_file() and not p.is_symlink():
            p.unlink()
        parent = p.parent
        while parent != d.resolve() and d.resolve() in parent.parents:
            dirs.add(parent)
            parent = parent.parent
    for folder in sorted(dirs, key=lambda x: len(x.parts), reverse=True):
        try:
            folder.rmdir()
        except OSError:
            pass  # not empty: something not ours stays
    (d / EXPORT_INDEX).unlink(missing_ok=True)


def _png(path: Path, image: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), image):
        raise InvalidInputError(f"cannot write {path}")


def _mm(depth_m: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore"):
        mm = np.rint(np.nan_to_num(depth_m, nan=0.0) * 1000.0)
    return np.clip(mm, 0, np.iinfo(np.uint16).max).astype(np.uint16)


def _frame_record(index: int, crop: KinectCrop, t: FrameTruth) -> dict[str, Any]:
    k = t.intrinsics
    return {
        "frame": index,
        "keypoints_uv": np.round(t.keypoints_uv, 3).tolist(),
        "keypoints_cam_m": np.round(t.keypoints_cam, 6).tolist(),
        "visible": t.visible.astype(int).tolist(),
        "palm_center_uv": np.round(t.palm_center_uv, 3).tolist(),
        "palm_center_cam_m": np.round(t.palm_center_cam, 6).tolist(),
        "crop_origin": [int(v) for v in crop.origin],
        "intrinsics": {"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy, "width": k.width, "height": k.height},
        "camera_pos_m": np.round(t.camera_pos, 6).tolist(),
        "camera_rot": np.round(t.camera_rot, 8).tolist(),
    }


class SubjectExporter:
    """Writes one subject's frames and ground truth; a :data:`teleop.generate.demonstrator.FrameSink`.

    Args:
        root: the export folder of this run (``…/export``); the subject's folder is created in it.
        fmt: one of :data:`EXPORT_FORMATS`.
        subject_id: the subject, for the folder name ``subject_NN``.

    Call :meth:`close` after the last frame (it writes the last sequence); :attr:`files` then lists
    every file written, relative to ``root``.
    """

    def __init__(self, root: str | os.PathLike[str], fmt: str, subject_id: int) -> None:
        self.root = Path(root)
        self.fmt = check_export_format(fmt)
        self.subject = f"subject_{int(subject_id):02d}"
        self.files: list[str] = []
        self._trial: int | None = None
        self._records: list[dict[str, Any]] = []
        self._stacks: dict[str, list[np.ndarray]] = {"depth": [], "depth_ideal": [], "labels": []}

    def _seq(self, trial: int) -> Path:
        return Path(self.subject) / f"trial_{trial:03d}"

    def __call__(self, trial: int, frame: int, crop: KinectCrop, truth: FrameTruth) -> None:
        """Write frame ``frame`` of sequence ``trial``."""
        if self._trial is not None and trial != self._trial:
            self._flush()
        self._trial = trial
        images = {"depth": crop.depth_mm, "depth_ideal": _mm(truth.depth_ideal), "labels": truth.labels}
        if self.fmt == "png":
            for kind, img in images.items():
                rel = self._seq(trial) / kind / f"{frame:06d}.png"
                _png(self.root / rel, img)
                self.files.append(rel.as_posix())
        else:
            for kind, img in images.items():
                self._stacks[kind].append(img)
        self._records.append(_frame_record(frame, crop, truth))

    def _flush(self) -> None:
        if self._trial is None:
            return
        seq = self._seq(self._trial)
        (self.root / seq).mkdir(parents=True, exist_ok=True)
        if self.fmt == "npz":
            rel = seq / "frames.npz"
            np.savez_compressed(self.root / rel, **{k: np.stack(v) for k, v in self._stacks.items()})
            self.files.append(rel.as_posix())
            for v in self._stacks.values():
                v.clear()
        rel = seq / "keypoints.json"
        doc = {"subject": self.subject, "trial": self._trial, "frames": self._records}
        (self.root / rel).write_text(json.dumps(doc, separators=(",", ":")))
        self.files.append(rel.as_posix())
        self._records = []
        self._trial = None

    def close(self) -> list[str]:
        """Write the last sequence; return the files written (relative to ``root``)."""
        self._flush()
        return self.files


def write_intrinsics(root: Path, crop_size: int) -> str:
    """Write ``root/intrinsics.json``; returns its name."""
    k = KINECT_V1
    doc = {
        "camera": "Kinect v1 depth camera (synthetic), unmirrored image",
        "full_frame": {"width": k.width, "height": k.height, "fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy},
        "crop_size": crop_size,
        "crop_intrinsics": "per frame in keypoints.json: cx, cy of the full frame minus the crop origin",
        "depth_unit": "millimetre, uint16, 0 = no reading",
        "camera_frame": "x right, y down, z along the optical axis, metres",
        "parts": list(PART_NAMES),
        "keypoints": list(KEYPOINT_NAMES),
    }
    (root / "intrinsics.json").write_text(json.dumps(doc, indent=1))
    return "intrinsics.json"


def install_export(staging: Path, out: Path, fmt: str, n_frames: int, crop_size: int, seed: int) -> Path:
    """Move the staged subject folders into ``out/export`` (its old export removed) and write the index.

    Args:
        staging: the staged export folder the subjects wrote into (everything in it is ours).
        out: the data set's output directory (it exists).
    """
    files = sorted(p.relative_to(staging).as_posix() for p in staging.rglob("*") if p.is_file())
    d = out / EXPORT_DIR
    if d.exists():
        _remove_export(d)
    d.mkdir(parents=True, exist_ok=True)
    clash = [f for f in files if (d / f).exists() or (d / f).is_symlink()]
    if clash:  # left after removing what the old index listed: not ours
        raise InvalidInputError(
            f"{d / clash[0]} exists and is not part of an export of ours; move it away "
            f"({len(clash)} such file(s))"
        )
    for f in files:
        (d / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.move(str(staging / f), str(d / f))
    listed = [write_intrinsics(d, crop_size), *files]
    index = {
        "format": _FORMAT_MARK,
        "export_format": fmt,
        "generator_version": __version__,
        "seed": seed,
        "n_frames": n_frames,
        "files": listed,
    }
    tmp = d / f".{EXPORT_INDEX}.tmp"
    tmp.write_text(json.dumps(index, indent=0))
    os.replace(tmp, d / EXPORT_INDEX)
    return d
