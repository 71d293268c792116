"""Reading back a data set's ML export (``OUT/export``, written by ``him generate --export``), without MuJoCo.

The layout is described in :mod:`teleop.generate.export`: per sequence (subject, trial) a
``keypoints.json`` and either PNG files per frame (``depth/``, ``depth_ideal/``, ``labels/``) or one
``frames.npz``. :class:`ExportReader` lists the sequences, returns single frames and yields batches.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any, NamedTuple

import cv2
import numpy as np

from him.errors import DataFormatError, InvalidInputError

__all__ = ["ExportBatch", "ExportReader"]

_INDEX = "export.json"


class ExportBatch(NamedTuple):
    """A batch of exported frames; unpacks as ``depth, labels, keypoints``.

    Attributes:
        depth: (B, H, W) uint16 sensor depth, millimetres, 0 = no reading.
        labels: (B, H, W) uint8 part labels (:attr:`ExportReader.parts`).
        keypoints: (B, 21, 6) float32 per keypoint ``u, v`` (crop pixels), ``x, y, z`` (camera frame,
            metres) and visibility (1 visible, 0 not).
    """

    depth: np.ndarray
    labels: np.ndarray
    keypoints: np.ndarray


class ExportReader:
    """The frames of an export folder.

    Args:
        path: the export folder (``OUT/export``) or the data set's output directory ``OUT``.

    Raises:
        DataFormatError: ``path`` holds no export (no ``export.json`` of ours) or a file is unreadable.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        p = Path(path)
        if not (p / _INDEX).is_file() and (p / "export" / _INDEX).is_file():
            p = p / "export"
        try:
            index = json.loads((p / _INDEX).read_text())
            meta = json.loads((p / "intrinsics.json").read_text())
        except (OSError, ValueError) as e:
            raise DataFormatError(f"{p} holds no readable export ({_INDEX}, intrinsics.json): {e}") from None
        if not isinstance(index, dict) or index.get("format") != "him-export":
            raise DataFormatError(f"{p / _INDEX} is not the index of a him export")
        self.root = p
        self.format: str = index["export_format"]
        self.intrinsics: dict[str, Any] = meta
        self.parts: tuple[str, ...] = tuple(meta["parts"])
        self.keypoint_names: tuple[str, ...] = tuple(meta["keypoints"])
        self.sequences: tuple[str, ...] = tuple(
            sorted({str(Path(f).parent) for f in index["files"] if f.endswith("keypoints.json")})
        )
        """Sequence folders relative to the export, ``subject_NN/trial_KKK``, sorted."""
        self._kp: dict[str, list[dict[str, Any]]] = {}
        self._npz: dict[str, dict[str, np.ndarray]] = {}

    def _sequence(self, sequence: str | int) -> str:
        if isinstance(sequence, (int, np.integer)) and not isinstance(sequence, bool):
            if not 0 <= int(sequence) < len(self.sequences):
                raise InvalidInputError(
                    f"sequence {sequence} does not exist; the export has {len(self.sequences)} sequences "
                    f"(0–{len(self.sequences) - 1})"
                )
            return self.sequences[int(sequence)]
        if sequence not in self.sequences:
            raise InvalidInputError(
                f"unknown sequence {sequence!r}; expected an index or a name like {self.sequences[:1]}"
            )
        return str(sequence)

    def keypoint_records(self, sequence: str | int) -> list[dict[str, Any]]:
        """The per-frame records of ``keypoints.json`` of a sequence (index or name)."""
        seq = self._sequence(sequence)
        if seq not in self._kp:
            try:
                self._kp[seq] = json.loads((self.root / seq / "keypoints.json").read_text())["frames"]
            except (OSError, ValueError, KeyError) as e:
                raise DataFormatError(f"{self.root / seq / 'keypoints.json'} is unreadable: {e}") from None
        return self._kp[seq]

    def n_frames(self, sequence: str | int) -> int:
        """Number of frames of a sequence."""
        return len(self.keypoint_records(sequence))

    def _image(self, seq: str, kind: str, frame: int) -> np.ndarray:
        if self.format == "npz":
            if seq not in self._npz:
                with np.load(self.root / seq / "frames.npz") as z:
                    self._npz = {seq: {k: z[k] for k in z.files}}  # one sequence cached
            return self._npz[seq][kind][frame]
        path = self.root / seq / kind / f"{frame:06d}.png"
        img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if img is None:
            raise DataFormatError(f"{path} is missing or not an image")
        return img

    def frame(self, sequence: str | int, frame: int) -> ExportBatch:
        """Frame ``frame`` of a sequence as a batch of one.

        Raises:
            InvalidInputError: an unknown sequence or a frame beyond the sequence (the message gives
                its length).
        """
        seq = self._sequence(sequence)
        records = self.keypoint_records(seq)
        n = len(records)
        if isinstance(frame, bool) or not isinstance(frame, (int, np.integer)) or not 0 <= frame < n:
            raise InvalidInputError(
                f"frame {frame!r} does not exist in {seq}: the sequence has {n} frames (0–{n - 1})"
            )
        i = int(frame)
        r = records[i]
        kp = np.concatenate(
            [
                np.asarray(r["keypoints_uv"], np.float32),
                np.asarray(r["keypoints_cam_m"], np.float32),
                np.asarray(r["visible"], np.float32)[:, None],
            ],
            axis=1,
        )
        return ExportBatch(self._image(seq, "depth", i)[None], self._image(seq, "labels", i)[None], kp[None])

    def depth_ideal(self, sequence: str | int, frame: int) -> np.ndarray:
        """(H, W) uint16 noise-free depth of a frame, millimetres, 0 = nothing hit."""
        self.frame(sequence, frame)  # checks the arguments
        return self._image(self._sequence(sequence), "depth_ideal", int(frame))

    def batches(self, batch_size: int = 32) -> Iterator[ExportBatch]:
        """All frames, sequence after sequence, in batches of ``batch_size`` (the last may be smaller)."""
        if isinstance(batch_size, bool) or not isinstance(batch_size, (int, np.integer)) or batch_size < 1:
            raise InvalidInputError(f"batch_size must be an integer ≥ 1, got {batch_size!r}")
        buf: list[ExportBatch] = []
        for seq in self.sequences:
            for i in range(self.n_frames(seq)):
                buf.append(self.frame(seq, i))
                if len(buf) == batch_size:
                    yield _stack(buf)
                    buf = []
        if buf:
            yield _stack(buf)


def _stack(items: list[ExportBatch]) -> ExportBatch:
    return ExportBatch(*(np.concatenate(parts) for parts in zip(*items, strict=True)))
