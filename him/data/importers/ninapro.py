"""MATLAB ``.mat`` files in the NinaPro layout (one file per subject and exercise).

Keys read (MATLAB column vectors (N, 1) or rows (1, N) both accepted):

* ``emg`` (N, C): the samples. NinaPro files state no unit, so without ``--unit`` the values must
  be integer counts (DB5's Myo values are); the floating-point databases need ``--unit``.
* ``restimulus`` (relabelled after the recording to the movement actually performed: an
  "observed" label track) or else ``stimulus`` (the cue shown to the subject: "cue"). 0 is rest;
  each other value is its motion id, and ``class_names`` default to ``movement_<id>``.
* ``rerepetition`` (with ``restimulus``) or ``repetition`` (with ``stimulus``): the repetition of
  each sample, 1-based in NinaPro; stored 0-based. Without it, repetitions are numbered by run.
* optional scalars ``frequency`` (or ``fs``), Hz; ``subject``; ``exercise`` (kept in attrs).

Version 5 files are read with :func:`scipy.io.loadmat`; version 7.3 files are HDF5 and read with
h5py (arrays stored transposed, as MATLAB writes them). A 7.3 file is probed and checked like a
recording file before it is read: links out of the file, external storage and virtual datasets are
refused.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import h5py
import numpy as np
import scipy.io

from him.data.hdf5_probe import probe
from him.data.hdf5_scan import structure_problems
from him.data.importers.core import ImportOptions, Provenance, assemble
from him.data.importers.labels import integer_labels
from him.data.importers.paths import SourceFile
from him.data.manifest import file_sha256
from him.data.recording import Recording
from him.errors import DataFormatError

__all__ = ["NINAPRO_KEYS", "import_ninapro", "read_mat"]

NINAPRO_KEYS: tuple[str, ...] = ("emg", "restimulus", "stimulus", "rerepetition", "repetition")
"""The keys of the layout; ``emg`` and one of ``restimulus`` / ``stimulus`` are required."""

_SCALARS = ("frequency", "fs", "subject", "exercise")


def read_mat(path: Path, where: str, wanted: tuple[str, ...]) -> tuple[dict[str, np.ndarray], list[str]]:
    """The numeric arrays ``wanted`` of a MAT file (those present), and every variable name it has.

    Raises:
        DataFormatError: the file is not a readable MAT file (v5 or v7.3), or a wanted variable is
            not a numeric array.
    """
    if h5py.is_hdf5(path):
        return _read_v73(path, where, wanted)
    try:
        names = [w[0] for w in scipy.io.whosmat(path)]
        data = scipy.io.loadmat(path, variable_names=[w for w in wanted if w in names], squeeze_me=False)
    except (ValueError, TypeError, NotImplementedError, OSError, EOFError, KeyError) as e:
        raise DataFormatError(
            f"{where}: cannot read as a MATLAB .mat file ({type(e).__name__}: {e})"
        ) from None
    out = {}
    for k in wanted:
        if k in data:
            v = data[k]
            if not isinstance(v, np.ndarray) or v.dtype.kind not in "iufb":
                raise DataFormatError(
                    f"{where}: variable {k!r} must be a numeric array, got {type(v).__name__}"
                )
            out[k] = v
    return out, names


def _read_v73(path: Path, where: str, wanted: tuple[str, ...]) -> tuple[dict[str, np.ndarray], list[str]]:
    probe(path)
    try:
        with h5py.File(path, "r") as f:
            problems = structure_problems(f)
            if problems:
                raise DataFormatError(f"{where}: {'; '.join(problems)}; a MAT file must hold its own data")
            names = [k for k in f if not k.startswith("#")]
            out = {}
            for k in wanted:
                if k not in f:
                    continue
                ds = f[k]
                if not isinstance(ds, h5py.Dataset) or ds.dtype.kind not in "iufb":
                    raise DataFormatError(f"{where}: variable {k!r} must be a numeric array")
                out[k] = np.asarray(ds[()]).T  # MATLAB stores column-major: (C, N) on disk is (N, C)
    except DataFormatError:
        raise
    except (OSError, KeyError, ValueError, TypeError) as e:
        raise DataFormatError(f"{where}: cannot read as a MATLAB 7.3 (HDF5) file ({e})") from None
    return out, names


def _vector(data: dict[str, np.ndarray], key: str, n: int, where: str) -> np.ndarray:
    v = data[key]
    if v.ndim > 2 or (v.ndim == 2 and 1 not in v.shape) or v.size != n:
        raise DataFormatError(
            f"{where}: {key!r} has shape {v.shape}; expected {n} values like emg ({n} rows)"
        )
    return v.reshape(-1)


def _scalar(data: dict[str, np.ndarray], key: str, where: str) -> Any:
    if key not in data:
        return None
    v = data[key]
    if v.size != 1:
        raise DataFormatError(f"{where}: {key!r} must be a scalar, got shape {v.shape}")
    return v.reshape(-1)[0].item()


def import_ninapro(src: SourceFile, options: ImportOptions) -> Recording:
    """One NinaPro ``.mat`` file (see the module docstring).

    Raises:
        DataFormatError: unreadable, ``emg`` or both stimulus keys missing (the message lists the
            variables the file has), shapes that disagree, non-integral labels, and every refusal
            of :func:`~him.data.importers.core.assemble`.
    """
    where = src.relative
    data, names = read_mat(src.path, where, NINAPRO_KEYS + _SCALARS)
    label_key = next((k for k in ("restimulus", "stimulus") if k in data), None)
    if "emg" not in data or label_key is None:
        raise DataFormatError(
            f"{where}: not a NinaPro file: it needs 'emg' and 'restimulus' (or 'stimulus'), and has "
            f"{sorted(names) or 'no variables'}"
        )
    emg = data["emg"]
    if emg.ndim != 2:
        raise DataFormatError(f"{where}: 'emg' must be (samples, channels), got shape {emg.shape}")
    n = emg.shape[0]
    rep_key = "rerepetition" if label_key == "restimulus" else "repetition"
    repetition = _vector(data, rep_key, n, where) if rep_key in data else None
    if repetition is not None:
        if repetition.dtype.kind == "f" and not np.array_equal(repetition, np.rint(repetition)):
            raise DataFormatError(f"{where}: {rep_key!r} must hold integers, got non-integral values")
        repetition = repetition.astype(np.int64)
    labels, class_names = integer_labels(
        _vector(data, label_key, n, where),
        rest_value=0,
        classes=options.classes,
        prefix="movement",
        where=f"{where} {label_key!r}",
    )
    fs = _scalar(data, "frequency", where)
    fs = fs if fs is not None else _scalar(data, "fs", where)
    subject = _scalar(data, "subject", where)
    exercise = _scalar(data, "exercise", where)
    attrs = {"label_key": label_key, "repetition_key": rep_key if repetition is not None else None}
    if exercise is not None:
        attrs["exercise"] = int(exercise)
    return assemble(
        emg,
        where=where,
        provenance=Provenance(src.relative, file_sha256(src.path), "ninapro"),
        options=options,
        fs=float(fs) if fs is not None else None,
        units=None,
        step=1.0 if emg.dtype.kind in "iu" else None,
        labels=labels,
        class_names=class_names,
        label_track="observed" if label_key == "restimulus" else "cue",
        subject=int(subject) if subject is not None else None,
        repetition=repetition,
        attrs=attrs,
    )
