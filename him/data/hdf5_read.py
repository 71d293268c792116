"""Reading recording files: :func:`read_recording`, :func:`read_recording_info`, :func:`read_frames`
and :func:`is_recording_file`.

The layout is described in :mod:`him.data.hdf5`, which writes it. Every failure to read a file is a
:class:`~him.errors.DataFormatError` naming the file and what is wrong. A reader

* reads only the file itself: a root link that is soft, external or user-defined, a dataset with
  external raw storage, a virtual dataset, or a filter the writer does not use is refused, naming the
  object, before any attribute or data is read (:func:`~him.data.hdf5_scan.structure_problems`);
* ends in bounded time on a corrupted file: its metadata are first read by a child process with a
  timeout (:mod:`him.data.hdf5_probe`; about 0.3 s per file not written by this process, or per
  16 files of a data set, which are judged together), since
  some corruptions make the HDF5 library loop for ever or crash;
* fails fast: every dataset's dtype and shape and every attribute are checked before bulk arrays are
  read.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, NamedTuple

import h5py
import numpy as np
import numpy.typing as npt

from him.data.hdf5_probe import probe
from him.data.hdf5_scan import MAX_TOUCHED_ELEMENTS, structure_problems
from him.data.recording import RESERVED_ATTRS, TRIAL_DTYPE, Recording, make_trials
from him.depth.camera import CameraIntrinsics
from him.errors import DataFormatError, InvalidInputError

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "FrameBatch",
    "RecordingInfo",
    "is_recording_file",
    "read_frames",
    "read_recording",
    "read_recording_info",
]

FORMAT_NAME = "him-recording"
"""Value of the root attribute ``format`` of a recording file."""
FORMAT_VERSION = "1.0"
"""Version written; a reader accepts any 1.x file and refuses a newer major version."""


def is_recording_file(path: str | os.PathLike[str]) -> bool:
    """True if ``path`` is an HDF5 file whose root attribute ``format`` is :data:`FORMAT_NAME`.

    Never raises for a bad file: a file that is not HDF5, is unreadable, or whose metadata the HDF5
    library cannot read in bounded time (see :mod:`him.data.hdf5_probe`) is not a recording file.
    """
    p = Path(path)
    try:
        if not p.is_file() or not _has_hdf5_signature(p):
            return False
        probe(p)
        with h5py.File(p, "r") as f:
            fmt = f.attrs.get("format")
    except (DataFormatError, OSError, KeyError, RuntimeError, TypeError, ValueError):
        return False
    if isinstance(fmt, bytes):
        fmt = fmt.decode("utf-8", "replace")
    return fmt == FORMAT_NAME


_SIGNATURE = b"\x89HDF\r\n\x1a\n"


def _has_hdf5_signature(p: Path) -> bool:
    """The HDF5 signature at offset 0, 512, 1024, 2048, … (where HDF5 looks for it), read in Python."""
    size = p.stat().st_size
    with p.open("rb") as fh:
        offset = 0
        while offset + len(_SIGNATURE) <= size:
            fh.seek(offset)
            if fh.read(len(_SIGNATURE)) == _SIGNATURE:
                return True
            offset = 512 if offset == 0 else 2 * offset
    return False


class RecordingInfo(NamedTuple):
    """The figures of a recording file a data set's manifest records, read without the bulk data."""

    subject_id: int
    n_samples: int
    n_channels: int
    n_trials: int
    n_frames: int
    fs: float
    """EMG rate in Hz."""


class FrameBatch(NamedTuple):
    """Frames read by :func:`read_frames`, in the order of the requested indices (b of them)."""

    depth: np.ndarray | None
    """(b, H, W) uint16 mm, or None when the file has no depth."""
    rgb: np.ndarray | None
    """(b, H, W, 3) uint8, or None when the file has no colour."""
    frame_t: np.ndarray
    """(b,) float64 s."""
    frame_trial: np.ndarray
    """(b,) int16."""
    crop_origin: np.ndarray
    """(b, 2) int32 (row, col)."""


def read_recording(path: str | os.PathLike[str], *, load_frames: bool = True) -> Recording:
    """Read and validate a recording file.

    Args:
        path: an HDF5 file written by :func:`~him.data.hdf5.write_recording` (any 1.x version).
        load_frames: if false, ``depth`` and ``rgb`` are not read (they come back as None, while
            ``frame_t``, ``frame_trial`` and ``crop_origin`` are read); use :func:`read_frames` later.

    Raises:
        DataFormatError: the file is missing, not HDF5, truncated or corrupt, of another format or a
            newer major version, lacks a dataset or attribute, or holds a wrong dtype, shape or an
            inconsistent recording. The message names the file and what is wrong.
    """
    p = Path(path)
    with _open(p) as f:
        fields = _read_fields(f, p, load_frames)
    try:
        return Recording(**fields)
    except InvalidInputError as e:
        raise DataFormatError(f"{p}: inconsistent recording: {e}") from None


def read_recording_info(path: str | os.PathLike[str]) -> RecordingInfo:
    """Read a recording file's subject id, sizes and EMG rate, with the checks of :func:`read_recording`
    on the structure and the root (but not the bulk arrays, which are not read).

    Raises:
        DataFormatError: as :func:`read_recording`.
    """
    p = Path(path)
    with _open(p) as f:
        emg = _dataset(f, p, "emg", np.int16, 2)
        return RecordingInfo(
            subject_id=int(_num_attr(f, "subject_id", p, "iu")),
            n_samples=int(emg.shape[0]),
            n_channels=int(emg.shape[1]),
            n_trials=int(_dataset(f, p, "trials", None, 1).shape[0]),
            n_frames=int(_dataset(f, p, "frame_t", np.float64, 1).shape[0]),
            fs=float(_num_attr(emg, "fs", p)),
        )


def read_frames(path: str | os.PathLike[str], indices: npt.ArrayLike) -> FrameBatch:
    """Read only the frames ``indices`` (ints in [0, m), any order, repeats allowed) of a file.

    Raises:
        InvalidInputError: an index outside [0, m) or not an integer.
        DataFormatError: as :func:`read_recording`.
    """
    p = Path(path)
    idx = np.asarray(indices)
    if idx.size and idx.dtype.kind not in "iu":
        raise InvalidInputError(f"frame indices must be integers, got dtype {idx.dtype}")
    idx = idx.astype(np.int64).reshape(-1)
    with _open(p) as f:
        m = _dataset(f, p, "frame_t", np.float64, 1).shape[0]
        if idx.size and (idx.min() < 0 or idx.max() >= m):
            raise InvalidInputError(
                f"frame indices must be in [0, {m}) for {p}, got range [{idx.min()}, {idx.max()}]"
            )
        uniq, inverse = np.unique(idx, return_inverse=True)
        specs = {
            "frame_t": (np.float64, 1),
            "frame_trial": (np.int16, 1),
            "crop_origin": (np.int32, 2),
            "depth": (np.uint16, 3),
            "rgb": (np.uint8, 4),
        }
        out: dict[str, np.ndarray | None] = {}
        for name, (dtype, ndim) in specs.items():
            if name in ("depth", "rgb") and name not in f:
                out[name] = None
                continue
            ds = _dataset(f, p, name, dtype, ndim)
            if ds.shape[0] != m:
                raise DataFormatError(f"{p}: dataset '{name}' has {ds.shape[0]} frames, frame_t has {m}")
            part = ds[uniq] if uniq.size else np.zeros((0, *ds.shape[1:]), dtype)
            out[name] = part[inverse.reshape(-1)]
    return FrameBatch(**out)


@contextmanager
def _open(p: Path) -> Iterator[h5py.File]:
    """Open ``p`` read-only; turn every low-level failure into a DataFormatError naming the file.

    Order, cheapest and safest first: the file exists; it carries the HDF5 signature (read in
    Python); its metadata can be read in bounded time (:func:`~him.data.hdf5_probe.probe`, in a child
    process, unless this process wrote the file); then, in-process, nothing at its root leads outside
    the file (:func:`~him.data.hdf5_scan.structure_problems`: links, external storage, virtual
    datasets, foreign filters) before any attribute or data is read.
    """
    if not p.exists():
        raise DataFormatError(f"{p}: no such recording file")
    if not p.is_file():
        raise DataFormatError(f"{p}: is not a file (a recording is one HDF5 file)")
    try:
        if not _has_hdf5_signature(p):
            raise DataFormatError(f"{p}: is not an HDF5 file (no HDF5 signature); expected a recording")
        probe(p)
        with h5py.File(p, "r") as f:
            problems = structure_problems(f)
            if problems:
                raise DataFormatError(
                    f"{p}: refusing to read outside the file: {'; '.join(problems)}; a recording holds "
                    "all its data itself"
                )
            _check_root(f, p)
            yield f
    except (DataFormatError, InvalidInputError):
        raise
    except (OSError, KeyError, RuntimeError, TypeError, ValueError) as e:
        raise DataFormatError(f"{p}: cannot read the file, it is truncated or corrupt ({e})") from e


def _check_root(f: h5py.File, p: Path) -> None:
    fmt = _str_attr(f.attrs, "format", p, "root")
    if fmt != FORMAT_NAME:
        raise DataFormatError(f"{p}: root attribute format is {fmt!r}, expected {FORMAT_NAME!r}")
    version = _str_attr(f.attrs, "format_version", p, "root")
    try:
        major = int(version.split(".")[0])
    except ValueError:
        raise DataFormatError(f"{p}: format_version {version!r} is not 'major.minor'") from None
    ours = int(FORMAT_VERSION.split(".")[0])
    if major > ours:
        raise DataFormatError(
            f"{p}: format version {version} is newer than this reader ({ours}.x); upgrade him to read it"
        )
    if major < 1:
        raise DataFormatError(f"{p}: format version {version} is not supported; expected {ours}.x")


def _str_attr(attrs: h5py.AttributeManager, name: str, p: Path, where: str) -> str:
    if name not in attrs:
        raise DataFormatError(f"{p}: {where} attribute '{name}' is missing")
    v = attrs[name]
    if isinstance(v, bytes):
        v = v.decode("utf-8", "replace")
    if not isinstance(v, str):
        raise DataFormatError(f"{p}: {where} attribute '{name}' must be a string, got {v!r}")
    return v


def _num_attr(ds: h5py.Dataset | h5py.File, name: str, p: Path, kinds: str = "iuf") -> Any:
    where = "root" if isinstance(ds, h5py.File) else f"dataset '{ds.name.lstrip('/')}'"
    if name not in ds.attrs:
        raise DataFormatError(f"{p}: {where} lacks attribute '{name}'")
    v = np.asarray(ds.attrs[name])
    if v.shape != () or v.dtype.kind not in kinds:
        what = "an integer" if kinds == "iu" else "a number"
        raise DataFormatError(f"{p}: {where} attribute '{name}' must be {what}, got {v!r}")
    return v.item()


def _dataset(f: h5py.File, p: Path, name: str, dtype: npt.DTypeLike, ndim: int) -> h5py.Dataset:
    if name not in f:
        raise DataFormatError(f"{p}: dataset '{name}' is missing")
    ds = f[name]
    if not isinstance(ds, h5py.Dataset):
        raise DataFormatError(f"{p}: '{name}' is a {type(ds).__name__}, expected a dataset")
    if dtype is not None and ds.dtype != np.dtype(dtype):
        raise DataFormatError(f"{p}: dataset '{name}' has dtype {ds.dtype}, expected {np.dtype(dtype)}")
    if len(ds.shape) != ndim:
        raise DataFormatError(f"{p}: dataset '{name}' has shape {ds.shape}, expected {ndim}-D")
    return ds


def _read_fields(f: h5py.File, p: Path, load_frames: bool) -> dict[str, Any]:
    """Read the fields of a Recording, failing fast: every dataset's presence, dtype and shape and
    every attribute are checked before any bulk array is read."""
    emg = _dataset(f, p, "emg", np.int16, 2)
    n = emg.shape[0]
    arrays = {"emg": emg}
    for name, dtype in (("emg_label", np.int16), ("emg_trial", np.int16)):
        arrays[name] = _rows(_dataset(f, p, name, dtype, 1), p, n)
    t_ds = _dataset(f, p, "frame_t", np.float64, 1)
    m = t_ds.shape[0]
    arrays["frame_t"] = t_ds
    arrays["frame_trial"] = _rows(_dataset(f, p, "frame_trial", np.int16, 1), p, m)
    arrays["crop_origin"] = _rows(_dataset(f, p, "crop_origin", np.int32, 2), p, m, (2,))
    frames = {"depth": (np.uint16, 3), "rgb": (np.uint8, 4)}
    for name, (dtype, ndim) in frames.items():
        if load_frames and name in f:
            arrays[name] = _rows(_dataset(f, p, name, dtype, ndim), p, m, None)
    trials = _trials_dataset(f, p)
    out: dict[str, Any] = {
        "subject_id": int(_num_attr(f, "subject_id", p, "iu")),
        "fs": float(_num_attr(emg, "fs", p)),
        "scale_uV": float(_num_attr(emg, "scale_uV", p)),
        "attrs": _user_attrs(f, p),
    }
    origin = arrays["crop_origin"]
    if any(k in origin.attrs for k in _CAMERA_KEYS):
        cam = {k: _num_attr(origin, k, p) for k in _CAMERA_KEYS}
        try:
            out["intrinsics"] = CameraIntrinsics(**cam)
        except InvalidInputError as e:
            raise DataFormatError(f"{p}: camera attributes of 'crop_origin' are invalid: {e}") from None
    if "joints" in f:
        joints = _dataset(f, p, "joints", np.float32, 2)
        out["joints_fs"] = float(_num_attr(joints, "fs", p))
        names = _dataset(f, p, "joint_names", None, 1)
        if h5py.check_string_dtype(names.dtype) is None:
            raise DataFormatError(f"{p}: dataset 'joint_names' has dtype {names.dtype}, expected strings")
        if names.shape[0] > MAX_TOUCHED_ELEMENTS:
            raise DataFormatError(
                f"{p}: dataset 'joint_names' has {names.shape[0]} names, at most {MAX_TOUCHED_ELEMENTS} "
                "are read"
            )
        out["joint_names"] = tuple(names.asstr()[()])
        arrays["joints"] = joints
    t = trials[()]
    out["trials"] = make_trials(t["start"], t["stop"], t["motion"], t["repetition"])
    for name, ds in arrays.items():  # the bulk data, last
        out[name] = ds[()]
    return out


def _rows(ds: h5py.Dataset, p: Path, rows: int, rest: tuple[int, ...] | None = ()) -> h5py.Dataset:
    """``ds`` if it has ``rows`` rows (and trailing shape ``rest``, unless None), else refuse it."""
    name = ds.name.lstrip("/")
    if ds.shape[0] != rows or (rest is not None and tuple(ds.shape[1:]) != rest):
        want = f"({rows}, ...)" if rest is None else str((rows, *rest))
        raise DataFormatError(f"{p}: inconsistent recording: {name} must have shape {want}, got {ds.shape}")
    return ds


def _trials_dataset(f: h5py.File, p: Path) -> h5py.Dataset:
    ds = _dataset(f, p, "trials", None, 1)
    names = ds.dtype.names or ()
    missing = [n for n in TRIAL_DTYPE.names if n not in names or ds.dtype[n].kind not in "iu"]
    if missing:
        raise DataFormatError(
            f"{p}: dataset 'trials' has dtype {ds.dtype}, expected a compound with integer fields "
            f"{TRIAL_DTYPE.names}"
        )
    return ds


_CAMERA_KEYS = ("width", "height", "fx", "fy", "cx", "cy")


def _user_attrs(f: h5py.File, p: Path) -> dict[str, Any]:
    try:
        json_keys = set(json.loads(_str_attr(f.attrs, "json_attrs", p, "root")))
    except json.JSONDecodeError as e:
        raise DataFormatError(f"{p}: root attribute 'json_attrs' is not JSON ({e})") from None
    out: dict[str, Any] = {}
    for key, value in f.attrs.items():
        if key in RESERVED_ATTRS:
            continue
        if isinstance(value, bytes):
            value = value.decode("utf-8", "replace")
        if key in json_keys:
            try:
                out[key] = json.loads(value)
            except (TypeError, json.JSONDecodeError) as e:
                raise DataFormatError(f"{p}: root attribute {key!r} is not valid JSON ({e})") from None
        elif isinstance(value, np.ndarray):
            out[key] = value.tolist()
        elif isinstance(value, np.generic):
            out[key] = value.item()
        else:
            out[key] = value
    return out
