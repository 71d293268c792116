"""The import formats: what each reads, how a source's format is recognised, and the dispatch.

A source is a file or a folder. A file's format is recognised by its first bytes (XDF ``XDF:``, EDF
``0`` and spaces, BDF ``\\xffBIOSEMI``, MATLAB ``MATLAB`` or HDF5, NumPy's zip archive), not by its name;
a Myo archive is an ``.npz`` holding the Myo keys. A folder is imported file by file when its files
are of one format (CSV/TXT files: one trial each, by ``--pattern``); a folder of files of several
formats needs ``--format``.
"""

from __future__ import annotations

import gzip
import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from him._validation import format_choices
from him.data.importers.choices import FORMAT_HELP, IMPORT_FORMATS
from him.data.importers.core import ImportOptions
from him.data.importers.csv_folder import import_csv_folder
from him.data.importers.edf import import_edf
from him.data.importers.ninapro import import_ninapro
from him.data.importers.npz import import_myo, import_npz, is_myo_npz
from him.data.importers.paths import SourceFile, list_source_files
from him.data.importers.xdf import import_xdf
from him.data.recording import Recording
from him.errors import DataFormatError, InvalidInputError

__all__ = ["FORMAT_HELP", "IMPORT_FORMATS", "detect_format", "import_recordings", "iter_recordings"]


_SUFFIXES = {
    "xdf": (".xdf", ".xdfz", ".gz"),
    "edf": (".edf", ".bdf"),
    "ninapro": (".mat",),
    "npz": (".npz",),
    "myo": (".npz",),
    "csv": (".csv", ".txt"),
}
_FILE_IMPORTERS: dict[str, Callable[[SourceFile, ImportOptions], Recording]] = {
    "xdf": import_xdf,
    "edf": import_edf,
    "ninapro": import_ninapro,
    "npz": import_npz,
    "myo": import_myo,
}


def _sniff(path: Path) -> str | None:
    """The format of one file from its first bytes, or None."""
    try:
        with path.open("rb") as fh:
            head = fh.read(520)
    except OSError as e:
        raise DataFormatError(f"{path}: cannot be read ({e.strerror or e})") from None
    if head.startswith(b"XDF:"):
        return "xdf"
    if head.startswith(b"\x1f\x8b") and path.suffix.lower() in (".xdfz", ".gz"):
        try:
            with gzip.open(path, "rb") as fh:
                return "xdf" if fh.read(4) == b"XDF:" else None
        except (OSError, EOFError):
            return None
    if head.startswith(b"\xffBIOSEMI") or head.startswith(b"0       "):
        return "edf"
    if head.startswith(b"MATLAB") or (
        head.startswith(b"\x89HDF\r\n\x1a\n") and path.suffix.lower() == ".mat"
    ):
        return "ninapro"
    if head.startswith(b"PK\x03\x04"):
        return "myo" if is_myo_npz(path) else "npz"
    return None


def _unknown(path: Path, what: str) -> DataFormatError:
    known = "; ".join(f"{k}: {v}" for k, v in FORMAT_HELP.items())
    return DataFormatError(f"{path}: {what}; the known formats are {known}")


def detect_format(path: str | os.PathLike[str]) -> str:
    """The import format of a file or a folder (one of :data:`IMPORT_FORMATS`).

    Raises:
        DataFormatError: the path does not exist, a file of no known format (the message lists the
            formats), a folder holding no recording or files of several formats (pass ``fmt``).
    """
    p = Path(path)
    if p.is_file():
        fmt = _sniff(p)
        if fmt is None:
            if p.suffix.lower() in _SUFFIXES["csv"]:
                raise DataFormatError(
                    f"{p}: a CSV/TXT file is one trial; import its folder with --pattern (format csv)"
                )
            raise _unknown(p, "not a file of a known format")
        return fmt
    if not p.is_dir():
        raise DataFormatError(f"{p}: no such file or folder")
    found: dict[str, int] = {}
    for f in list_source_files(p):
        suffix = f.path.suffix.lower()
        if suffix in _SUFFIXES["csv"]:
            found["csv"] = found.get("csv", 0) + 1
            continue
        fmt = _sniff(f.path)
        if fmt is not None:
            found[fmt] = found.get(fmt, 0) + 1
    if not found:
        raise _unknown(p, "the folder holds no file of a known format")
    if len(found) > 1:
        kinds = ", ".join(f"{n} {k}" for k, n in sorted(found.items()))
        raise DataFormatError(
            f"{p}: the folder holds files of several formats ({kinds}); choose one with --format"
        )
    return next(iter(found))


def _files(p: Path, fmt: str) -> list[SourceFile]:
    if p.is_file():
        return [SourceFile(p, p.name)]
    out = []
    for f in list_source_files(p, _SUFFIXES[fmt]):
        kind = _sniff(f.path)
        if kind == fmt or (kind in ("npz", "myo") and fmt in ("npz", "myo")):
            out.append(f)
    if not out:
        raise DataFormatError(f"{p}: the folder holds no {fmt} file ({FORMAT_HELP[fmt]})")
    return out


def iter_recordings(
    path: str | os.PathLike[str], fmt: str | None = None, **options: Any
) -> Iterator[Recording]:
    """Like :func:`import_recordings`, one recording at a time (the format is checked when called)."""
    opts = ImportOptions.from_kwargs(**options)
    p = Path(path)
    if fmt is None:
        fmt = detect_format(p)
    elif fmt not in IMPORT_FORMATS:
        raise InvalidInputError(
            f"unknown import format {fmt!r}; expected one of: {format_choices(IMPORT_FORMATS)}"
        )
    if not p.exists():
        raise DataFormatError(f"{p}: no such file or folder")
    if fmt == "csv":
        if not p.is_dir():
            raise DataFormatError(f"{p}: format csv imports a folder of CSV/TXT trials; pass the folder")
        return iter(import_csv_folder(p, opts))
    files = _files(p, fmt)
    return (_FILE_IMPORTERS[fmt](f, opts) for f in files)


def import_recordings(
    path: str | os.PathLike[str], fmt: str | None = None, **options: Any
) -> list[Recording]:
    """Import a file or a folder as recordings of the recording format.

    Args:
        path: a file, or a folder (searched without following symbolic links, at most
            :data:`~him.data.importers.paths.MAX_DEPTH` levels down).
        fmt: one of :data:`IMPORT_FORMATS`; None detects it (:func:`detect_format`).
        options: keywords of :class:`~him.data.importers.core.ImportOptions` (``fs``, ``unit``,
            ``classes``, ``pattern``, ``time_column``, ``emg_stream``, ``marker_stream``,
            ``subject``, ``session``, ``label_track``).

    Returns:
        One recording per session, in the order of the source files (CSV: of (subject, session)).

    Raises:
        InvalidInputError: an unknown format or option, or an option value out of range.
        DataFormatError: as :func:`detect_format`, and every refusal of the format's importer.
        ImportError: the format's reader (pyxdf, pyedflib) is not installed.
    """
    return list(iter_recordings(path, fmt, **options))
