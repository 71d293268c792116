"""Loaders for the real recordings kept next to the project (``../shared/data/real``).

Two sources, both recorded from real people (see that folder's README for provenance and licences):

* ``myo_readings_wrist/``: Thalmic Myo armband, 8 channels at about 200 Hz, 8 classes (rest and seven
  wrist/hand gestures), one ``.npz`` file per participant session. :func:`load_myo_recording` turns one
  file into a :class:`~him.data.recording.Recording`.
* ``asl_kinect_depth/``: Kinect v1 depth crops of one signer's hand spelling 24 static ASL letters
  (Pugeault & Bowden, ICCV workshops 2011). :func:`load_asl_depth` reads them.

The folder is found at ``$HIM_REAL_DATA`` if that variable is set, else at ``shared/data/real`` next to
the project root (the directory that holds this repository). Functions taking ``root=None`` resolve it
when called; :data:`MYO_ROOT` and :data:`ASL_ROOT` are the defaults at import time.
"""

from __future__ import annotations

import os
import re
import zipfile
import zlib
from collections.abc import Iterable
from pathlib import Path
from typing import NamedTuple

import cv2
import numpy as np

from him._validation import format_choices
from him.data.recording import Recording, make_trials
from him.errors import DataFormatError, InvalidInputError
from him.motions import REST_LABEL

__all__ = [
    "ASL_LETTERS",
    "ASL_ROOT",
    "MYO_CLASS_NAMES",
    "MYO_FS_NOMINAL",
    "MYO_ROOT",
    "REAL_DATA_ENV",
    "AslDepthFrame",
    "MyoFile",
    "list_myo_recordings",
    "load_asl_depth",
    "load_myo_recording",
    "real_data_root",
]

REAL_DATA_ENV = "HIM_REAL_DATA"
"""Environment variable that points at the real-data folder (the one holding ``myo_readings_wrist``)."""

MYO_CLASS_NAMES: tuple[str, ...] = (
    "rest",
    "flexion",
    "extension",
    "radial_deviation",
    "ulnar_deviation",
    "pronation",
    "supination",
    "fist",
)
"""Myo classes by source label 0–7; in a loaded Recording rest is -1 and gestures keep ids 1–7."""

MYO_FS_NOMINAL = 200.0
"""Nominal Myo EMG rate in Hz. The source has no timestamps; the 5 s blocks show 190–250 Hz."""

ASL_LETTERS: tuple[str, ...] = tuple("abcdefghiklmnopqrstuvwxy")
"""The 24 static ASL letters (a–y without j, which moves; z is absent too)."""

_MYO_KEYS = {"emg": np.int8, "label": np.int8, "gesture_file": np.int8}
_MYO_BLOCK_S = 5.0  # the protocol alternates rest and gesture every 5 s
_MYO_NAME = re.compile(r"^(?P<participant>\d+)-(?P<session>\d+)\.npz$")
_ASL_NAME = re.compile(r"^depth_(?P<sequence>\d+)_(?P<index>\d+)\.png$")


def real_data_root() -> Path:
    """The real-data folder: ``$HIM_REAL_DATA`` if set, else ``<project root>/../shared/data/real``."""
    env = os.environ.get(REAL_DATA_ENV)
    if env:
        return Path(env).expanduser()
    return Path(__file__).resolve().parents[2].parent / "shared" / "data" / "real"


MYO_ROOT = real_data_root() / "myo_readings_wrist"
"""Default folder of the Myo recordings (resolved at import)."""
ASL_ROOT = real_data_root() / "asl_kinect_depth"
"""Default folder of the ASL depth images (resolved at import)."""


class MyoFile(NamedTuple):
    """One Myo recording file: participant id (as in the source, a digit string), session, hand, path."""

    participant: str
    session: int
    hand: str
    path: Path


def list_myo_recordings(root: str | os.PathLike[str] | None = None) -> list[MyoFile]:
    """The Myo files under ``root/<hand>_hand/<participant>-<session>.npz``, sorted.

    Args:
        root: the ``myo_readings_wrist`` folder; default ``real_data_root() / "myo_readings_wrist"``.

    Raises:
        DataFormatError: ``root`` does not exist or holds no Myo file.
    """
    r = Path(root) if root is not None else real_data_root() / "myo_readings_wrist"
    if not r.is_dir():
        raise DataFormatError(f"{r}: Myo folder not found (set {REAL_DATA_ENV} to the real-data folder)")
    out = []
    for hand_dir in sorted(r.glob("*_hand")):
        for p in sorted(hand_dir.glob("*.npz")):
            m = _MYO_NAME.match(p.name)
            if m:
                hand = hand_dir.name.removesuffix("_hand")
                out.append(MyoFile(m["participant"], int(m["session"]), hand, p))
    if not out:
        raise DataFormatError(f"{r}: no <hand>_hand/<participant>-<session>.npz files")
    return sorted(out, key=lambda f: (f.hand, f.participant, f.session))


def load_myo_recording(path: str | os.PathLike[str]) -> Recording:
    """Read one Myo ``.npz`` file as a Recording.

    * ``emg``: (N, 8) int16, the raw signed 8-bit Myo values unchanged; ``scale_uV = 1.0`` is nominal
      (the source states no physical unit; ``attrs["emg_units"]`` says so).
    * ``fs = 200`` Hz, nominal (no timestamps in the source); ``attrs["fs_estimated_hz"]`` is the rate
      implied by the 5 s rest/gesture alternation of this file.
    * ``emg_label``: source label 0 (rest) becomes -1; gestures keep their ids 1–7, which name
      :data:`MYO_CLASS_NAMES` (they are not the ids of :data:`him.motions.MOTIONS`).
    * ``trials``: one per contiguous gesture block (a run of one non-rest label within one source
      file); ``repetition`` counts the blocks of each gesture from 0; ``emg_trial`` is the block index
      on its samples and -1 at rest.
    * Known defect fixed: in participant 69069 session 1 the radial-deviation file (``gesture_file`` 3)
      is labelled 2 in the source; its gesture rows are relabelled 3, recorded in ``attrs["fixes"]``.

    Raises:
        DataFormatError: the file is missing or unreadable, lacks a key, or has a wrong dtype, shape
            or label; the message names the file.
    """
    p = Path(path)
    if not p.is_file():
        raise DataFormatError(f"{p}: no such Myo recording file")
    data = _read_npz(p)
    for key, dtype in (*_MYO_KEYS.items(), ("participant", None), ("session", None), ("hand", None)):
        if key not in data:
            raise DataFormatError(f"{p}: key {key!r} is missing; keys are {sorted(data)}")
        if dtype is not None and data[key].dtype != dtype:
            raise DataFormatError(f"{p}: {key!r} has dtype {data[key].dtype}, expected {np.dtype(dtype)}")
    for key, kinds in (("participant", "iuUS"), ("session", "iu"), ("hand", "US")):
        if data[key].shape != () or data[key].dtype.kind not in kinds:
            raise DataFormatError(
                f"{p}: {key!r} must be a single {'integer' if kinds == 'iu' else 'value'}, got "
                f"{data[key].dtype} of shape {data[key].shape}"
            )
    emg, label, gfile = data["emg"], data["label"].astype(np.int16), data["gesture_file"]
    n = emg.shape[0]
    if emg.ndim != 2 or label.shape != (n,) or gfile.shape != (n,) or n == 0:
        raise DataFormatError(
            f"{p}: expected emg (N, C) with N > 0 and label, gesture_file (N,); got {emg.shape}, "
            f"{label.shape}, {gfile.shape}"
        )
    if label.min() < 0 or label.max() >= len(MYO_CLASS_NAMES):
        raise DataFormatError(f"{p}: labels must be in 0–{len(MYO_CLASS_NAMES) - 1}, got {np.unique(label)}")
    participant, session = str(data["participant"]), int(data["session"])
    if not participant.isdigit():
        raise DataFormatError(f"{p}: participant must be a digit string, got {participant!r}")
    fixes = []
    if participant == "69069" and session == 1:
        rows = (gfile == 3) & (label == 2)
        label[rows] = 3
        fixes.append(
            f"gesture_file 3 (radial_deviation) was labelled 2 (extension) in the source; "
            f"{int(rows.sum())} rows relabelled 3"
        )
    label[label == 0] = REST_LABEL
    trials, emg_trial = _gesture_blocks(label, gfile)
    lengths = trials["stop"] - trials["start"]
    attrs = {
        "source": "aljazfrancic/myo-readings-dataset (MIT), converted to .npz",
        "source_file": p.name,
        "device": "Thalmic Myo armband, 8 bipolar channels",
        "participant": participant,
        "session": session,
        "hand": str(data["hand"]),
        "curated": bool(data.get("curated", False)),
        "dropped_malformed_lines": int(data.get("dropped_malformed_lines", 0)),
        "class_names": list(MYO_CLASS_NAMES),
        "label_map": "source 0 (rest) -> -1; gestures 1-7 keep their ids (class_names[id])",
        "emg_units": "raw Myo counts (signed 8-bit); unit not stated by the source, scale_uV=1 is nominal",
        "emg_unit": "counts",
        "emg_unit_source": "counts",
        "channel_names": [f"ch{i + 1}" for i in range(emg.shape[1])],
        "label_track": "cue",
        "fs_nominal_hz": MYO_FS_NOMINAL,
        "fs_estimated_hz": round(float(np.median(lengths)) / _MYO_BLOCK_S, 1) if len(lengths) else None,
        "fixes": fixes,
    }
    return Recording(
        subject_id=int(participant),
        fs=MYO_FS_NOMINAL,
        emg=emg.astype(np.int16),
        scale_uV=1.0,
        emg_label=label,
        emg_trial=emg_trial,
        trials=trials,
        attrs=attrs,
    )


def _read_npz(p: Path) -> dict[str, np.ndarray]:
    """Every array of the ``.npz`` file ``p`` (no pickles); any failure is a DataFormatError naming it."""
    try:
        z = np.load(p, allow_pickle=False)
        if not isinstance(z, np.lib.npyio.NpzFile):
            raise DataFormatError(f"{p}: is a single .npy array, expected an .npz archive of arrays")
        with z:
            data = {k: z[k] for k in z.files}
    except DataFormatError:
        raise
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as e:
        raise DataFormatError(f"{p}: cannot read as .npz ({type(e).__name__}: {e})") from None
    bad = sorted(k for k, v in data.items() if not isinstance(v, np.ndarray))
    if bad:
        raise DataFormatError(f"{p}: members {bad} are not .npy arrays; expected an .npz archive of arrays")
    return data


def _gesture_blocks(label: np.ndarray, gfile: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Runs of one non-rest label within one source file → trial table and per-sample trial index."""
    n = label.shape[0]
    change = np.flatnonzero((np.diff(label) != 0) | (np.diff(gfile) != 0)) + 1
    starts = np.concatenate([[0], change])
    stops = np.concatenate([change, [n]])
    keep = label[starts] != REST_LABEL
    starts, stops, motion = starts[keep], stops[keep], label[starts[keep]]
    repetition = np.zeros(len(motion), dtype=np.int64)
    for m in np.unique(motion):
        sel = motion == m
        repetition[sel] = np.arange(sel.sum())
    emg_trial = np.full(n, -1, dtype=np.int16)
    for i, (a, b) in enumerate(zip(starts, stops, strict=True)):
        emg_trial[a:b] = i
    return make_trials(starts, stops, motion, repetition), emg_trial


class AslDepthFrame(NamedTuple):
    """One real Kinect v1 depth crop of a hand spelling a letter."""

    letter: str
    index: int
    """Frame number in the source sequence (``NNNN`` of ``depth_<s>_NNNN.png``; ``s`` numbers the letter)."""
    depth: np.ndarray
    """(H, W) uint16 depth in mm, 0 = no reading."""


def load_asl_depth(
    root: str | os.PathLike[str] | None = None, letters: Iterable[str] | None = None, *, user: str = "A"
) -> list[AslDepthFrame]:
    """Read the depth crops ``root/<user>/<letter>/depth_<s>_NNNN.png``, sorted by letter and frame.

    Args:
        root: the ``asl_kinect_depth`` folder; default ``real_data_root() / "asl_kinect_depth"``.
        letters: the letters to read (default all of :data:`ASL_LETTERS` present on disk).
        user: the signer's folder.

    Raises:
        InvalidInputError: a letter that is not one of :data:`ASL_LETTERS`.
        DataFormatError: a missing folder or letter, or a PNG that is unreadable or not 16-bit
            single-channel.
    """
    base = (Path(root) if root is not None else real_data_root() / "asl_kinect_depth") / user
    if not base.is_dir():
        raise DataFormatError(
            f"{base}: ASL depth folder not found (set {REAL_DATA_ENV} to the real-data folder)"
        )
    if letters is None:
        wanted = [c for c in ASL_LETTERS if (base / c).is_dir()]
    else:
        wanted = [str(c).lower() for c in letters]
        unknown = [c for c in wanted if c not in ASL_LETTERS]
        if unknown:
            raise InvalidInputError(
                f"unknown ASL letter(s) {unknown}; expected: {format_choices(ASL_LETTERS)}"
            )
    out = []
    for c in wanted:
        d = base / c
        files = sorted((int(m["index"]), f) for f in d.glob("*.png") if (m := _ASL_NAME.match(f.name)))
        if not files:
            raise DataFormatError(f"{d}: no depth_<s>_NNNN.png files for letter {c!r}")
        for index, f in files:
            img = cv2.imread(str(f), cv2.IMREAD_UNCHANGED)
            if img is None:
                raise DataFormatError(f"{f}: cannot be read as a PNG image")
            if img.dtype != np.uint16 or img.ndim != 2:
                raise DataFormatError(
                    f"{f}: expected a 16-bit single-channel depth PNG, got {img.dtype} {img.shape}"
                )
            out.append(AslDepthFrame(c, index, img))
    return out
