"""NumPy ``.npz`` archives: a generic layout, and the Myo armband files of the real-data folder.

Generic layout (one archive per session; arrays only, no pickles)::

    emg          (N, C) numeric      samples
    label        (N,)   integer      label per sample; ``rest_label`` (default 0) and values < 0 are rest
    fs           scalar              sampling rate, Hz (else --fs)
    unit         str                 "uV", "mV", "V", "counts", ... (else counts: unit unknown)
    class_names  (K,)   str          names indexed by label value
    channel_names (C,)  str
    subject, session, rest_label     integer scalars
    label_track  str                 "cue" or "observed" (default "cue")
    repetition   (N,)   integer      repetition number per sample (else numbered by run)

Myo layout (``format "myo"``, the files of ``myo_readings_wrist``): ``emg`` int8 (N, 8), ``label`` int8
(N,) with 0 = rest, ``gesture_file`` int8 (N,), scalars ``participant``, ``session``, ``hand``. Trials
break where ``gesture_file`` changes, the rate is the nominal 200 Hz (the files have no timestamps),
the unit is unknown (raw signed 8-bit values), labels follow the 5 s rest/gesture alternation of the
protocol (a cue track), and the known mislabelled file of participant 69069 session 1 is fixed as
:func:`him.data.load_myo_recording` fixes it.
"""

from __future__ import annotations

import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from him.data.importers.core import EMG_UNITS, ImportOptions, Provenance, assemble, parse_unit
from him.data.importers.labels import build_trials, integer_labels
from him.data.importers.paths import SourceFile
from him.data.manifest import file_sha256
from him.data.real import MYO_CLASS_NAMES, MYO_FS_NOMINAL
from him.data.recording import Recording
from him.errors import DataFormatError

__all__ = ["MYO_KEYS", "import_myo", "import_npz", "is_myo_npz", "read_npz"]

MYO_KEYS = frozenset({"emg", "label", "gesture_file", "participant", "session", "hand"})
"""Keys that make an ``.npz`` archive a Myo file."""

_MYO_BLOCK_S = 5.0  # the Myo protocol alternates rest and gesture every 5 s


def read_npz(path: Path, where: str) -> dict[str, np.ndarray]:
    """Every array of the archive (``allow_pickle=False``); any failure is a DataFormatError."""
    try:
        z = np.load(path, allow_pickle=False)
        if not isinstance(z, np.lib.npyio.NpzFile):
            raise DataFormatError(f"{where}: is a single .npy array, expected an .npz archive of arrays")
        with z:
            return {k: z[k] for k in z.files}
    except DataFormatError:
        raise
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as e:
        raise DataFormatError(f"{where}: cannot read as .npz ({type(e).__name__}: {e})") from None


def is_myo_npz(path: Path) -> bool:
    """True if the archive's members include every key of :data:`MYO_KEYS` (reads its directory only)."""
    try:
        with zipfile.ZipFile(path) as z:
            names = {n.removesuffix(".npy") for n in z.namelist()}
    except (OSError, zipfile.BadZipFile):
        return False
    return MYO_KEYS <= names


def _scalar(data: dict[str, np.ndarray], key: str, kinds: str, where: str) -> Any:
    if key not in data:
        return None
    v = data[key]
    if v.shape != () or v.dtype.kind not in kinds:
        what = {"iu": "an integer", "iuf": "a number", "b": "a boolean"}.get(kinds, "a string or an integer")
        what = "a string" if kinds == "US" else what
        raise DataFormatError(
            f"{where}: {key!r} must be {what} (a 0-d array), got {v.dtype} of shape {v.shape}"
        )
    return v.item()


def _strings(data: dict[str, np.ndarray], key: str, where: str) -> list[str] | None:
    if key not in data:
        return None
    v = data[key]
    if v.ndim != 1 or v.dtype.kind not in "US":
        raise DataFormatError(f"{where}: {key!r} must be a 1-D array of strings, got {v.dtype} {v.shape}")
    return [str(s) for s in v.tolist()]


def _emg_and_labels(data: dict[str, np.ndarray], where: str) -> tuple[np.ndarray, np.ndarray]:
    for key in ("emg", "label"):
        if key not in data:
            raise DataFormatError(f"{where}: key {key!r} is missing; the archive has {sorted(data)}")
    emg, label = data["emg"], data["label"]
    if emg.ndim != 2 or emg.dtype.kind not in "iuf" or emg.shape[1] < 1:
        raise DataFormatError(f"{where}: 'emg' must be a numeric (N, C) array, got {emg.dtype} {emg.shape}")
    if label.shape != (emg.shape[0],):
        raise DataFormatError(
            f"{where}: 'label' must have shape ({emg.shape[0]},) like emg, got {label.shape}"
        )
    return emg, label


def _provenance(src: SourceFile, importer: str) -> Provenance:
    return Provenance(src.relative, file_sha256(src.path), importer)


def import_npz(src: SourceFile, options: ImportOptions) -> Recording:
    """One generic ``.npz`` session (see the module docstring for its keys).

    Raises:
        DataFormatError: unreadable, a key missing or of wrong type or shape, an unknown unit
            string, and every refusal of :func:`~him.data.importers.core.assemble`.
    """
    where = src.relative
    data = read_npz(src.path, where)
    emg, raw = _emg_and_labels(data, where)
    unit_text = _scalar(data, "unit", "US", where)
    unit = parse_unit(unit_text) if unit_text is not None else None
    if unit_text is not None and unit is None:
        raise DataFormatError(
            f"{where}: unit {unit_text!r} is not one of: {', '.join(EMG_UNITS)} (or a synonym)"
        )
    rest = _scalar(data, "rest_label", "iu", where)
    names = options.classes or _strings(data, "class_names", where)
    labels, class_names = integer_labels(
        raw,
        rest_value=0 if rest is None else int(rest),
        classes=names,
        prefix="class",
        where=f"{where} 'label'",
    )
    track = _scalar(data, "label_track", "US", where)
    repetition = data.get("repetition")
    if repetition is not None and (repetition.shape != labels.shape or repetition.dtype.kind not in "iu"):
        raise DataFormatError(f"{where}: 'repetition' must be integer of shape {labels.shape}")
    return assemble(
        emg,
        where=where,
        provenance=_provenance(src, "npz"),
        options=options,
        fs=_scalar(data, "fs", "iuf", where),
        units=unit,
        unit_source=unit_text,
        step=1.0 if emg.dtype.kind in "iu" else None,
        labels=labels,
        class_names=class_names,
        label_track=str(track) if track is not None else "cue",
        channel_names=_strings(data, "channel_names", where),
        subject=_scalar(data, "subject", "iu", where),
        session=_scalar(data, "session", "iu", where),
        repetition=repetition,
    )


def import_myo(src: SourceFile, options: ImportOptions) -> Recording:
    """One Myo ``.npz`` file (see the module docstring), through the same assembly as every format.

    Raises:
        DataFormatError: a key missing or of wrong dtype or shape, labels outside 0–7, a
            participant that is not a digit string.
    """
    where = src.relative
    data = read_npz(src.path, where)
    missing = sorted(MYO_KEYS - set(data))
    if missing:
        raise DataFormatError(f"{where}: Myo keys {missing} are missing; the archive has {sorted(data)}")
    emg, raw = _emg_and_labels(data, where)
    for key in ("emg", "label", "gesture_file"):
        if data[key].dtype != np.int8:
            raise DataFormatError(f"{where}: {key!r} has dtype {data[key].dtype}, expected int8")
    gfile = data["gesture_file"]
    if gfile.shape != raw.shape:
        raise DataFormatError(f"{where}: 'gesture_file' must have shape {raw.shape}, got {gfile.shape}")
    participant = str(_scalar(data, "participant", "iuUS", where))
    session = int(_scalar(data, "session", "iu", where))
    hand = str(_scalar(data, "hand", "US", where))
    if not participant.isdigit():
        raise DataFormatError(f"{where}: participant must be a digit string, got {participant!r}")
    raw = raw.astype(np.int16)
    if raw.min() < 0 or raw.max() >= len(MYO_CLASS_NAMES):
        raise DataFormatError(
            f"{where}: labels must be in 0–{len(MYO_CLASS_NAMES) - 1}, got {np.unique(raw)}"
        )
    fixes = []
    if participant == "69069" and session == 1:  # the source labels its radial-deviation file 2
        rows = (gfile == 3) & (raw == 2)
        raw[rows] = 3
        fixes.append(
            f"gesture_file 3 (radial_deviation) was labelled 2 (extension) in the source; "
            f"{int(rows.sum())} rows relabelled 3"
        )
    labels, _ = integer_labels(raw, rest_value=0, classes=MYO_CLASS_NAMES, prefix="class", where=where)
    trials, _, _ = build_trials(labels, split=gfile, where=where)
    lengths = trials["stop"] - trials["start"]
    attrs = {
        "source": "aljazfrancic/myo-readings-dataset (MIT), converted to .npz",
        "device": "Thalmic Myo armband, 8 bipolar channels",
        "participant": participant,
        "hand": hand,
        "curated": bool(_scalar(data, "curated", "b", where) or False),
        "dropped_malformed_lines": int(_scalar(data, "dropped_malformed_lines", "iu", where) or 0),
        "label_map": "source 0 (rest) -> -1; gestures 1-7 keep their ids (class_names[id])",
        "fs_nominal_hz": MYO_FS_NOMINAL,
        "fs_estimated_hz": round(float(np.median(lengths)) / _MYO_BLOCK_S, 1) if len(lengths) else None,
        "fixes": fixes,
    }
    return assemble(
        emg,
        where=where,
        provenance=_provenance(src, "myo"),
        options=options,
        fs=MYO_FS_NOMINAL,
        units="counts",
        step=1.0,
        labels=labels,
        class_names=list(MYO_CLASS_NAMES),
        label_track="cue",
        subject=int(participant),
        session=session,
        split=gfile,
        attrs=attrs,
    )
