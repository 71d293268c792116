"""The manifest of a data set: ``manifest.json``, what it lists about each recording file, and its checks.

The manifest lists, per file, its subject id, session, size in bytes, SHA-256 and a few figures
(samples, channels, trials, frames, rate), so a reader can check a copy without opening every file
(:meth:`him.data.dataset.Dataset.open`). A subject may have several sessions, one file each; (subject,
session) pairs are unique. Version 1.1 added the ``session`` field; a 1.0 manifest (without it) reads
with session 1 for every file.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import hashlib
import json
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from him.data.hdf5 import atomic_file
from him.data.recording import Recording
from him.errors import DataFormatError, InvalidInputError

__all__ = [
    "DATASET_FORMAT_NAME",
    "DATASET_FORMAT_VERSION",
    "MANIFEST_NAME",
    "Manifest",
    "ManifestEntry",
    "file_sha256",
    "manifest_entry",
    "read_manifest",
    "write_manifest",
]


DATASET_FORMAT_NAME = "him-dataset"
DATASET_FORMAT_VERSION = "1.1"
MANIFEST_NAME = "manifest.json"


@dataclass(frozen=True)
class ManifestEntry:
    """One recording file of a data set (``file`` is relative to the data set directory)."""

    file: str
    subject_id: int
    size_bytes: int
    sha256: str
    n_samples: int
    n_channels: int
    n_trials: int
    n_frames: int
    fs: float
    session: int = 1
    """Session number of the subject (≥ 1); 1 in manifests written before sessions were recorded."""


@dataclass(frozen=True)
class Manifest:
    """The content of ``manifest.json``.

    Attributes:
        files: the recording files, in (subject, session) order as written.
        preset: name of the generation preset or protocol ("paper", "quick", "myo", ...).
        seed: root random seed of the generator, or None (real data).
        generator_version: version of the software that wrote the data set.
        created: creation time, ISO 8601 in UTC.
        protocol: free-form JSON-able protocol parameters.
        format_version: manifest format version ("major.minor").
    """

    files: tuple[ManifestEntry, ...]
    preset: str
    seed: int | None
    generator_version: str
    created: str
    protocol: dict[str, Any] = field(default_factory=dict)
    format_version: str = DATASET_FORMAT_VERSION


def manifest_entry(path: str | os.PathLike[str], rec: Recording) -> ManifestEntry:
    """Describe the written file ``path`` holding ``rec``: size and SHA-256 are taken from the file.

    The session is ``rec.attrs["session"]`` (an integer ≥ 1), or 1 when the recording has none.

    Raises:
        InvalidInputError: ``rec.attrs["session"]`` is not an integer ≥ 1.
    """
    p = Path(path)
    session = rec.attrs.get("session", 1)
    if isinstance(session, bool) or not isinstance(session, int) or session < 1:
        raise InvalidInputError(f"attrs['session'] must be an integer ≥ 1, got {session!r}")
    return ManifestEntry(
        file=p.name,
        subject_id=rec.subject_id,
        size_bytes=p.stat().st_size,
        sha256=file_sha256(p),
        n_samples=rec.n_samples,
        n_channels=rec.n_channels,
        n_trials=rec.n_trials,
        n_frames=rec.n_frames,
        fs=float(rec.fs),
        session=session,
    )


def file_sha256(path: Path) -> str:
    """Hex SHA-256 of the file's bytes, read 1 MiB at a time."""
    digest = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def write_manifest(
    directory: str | os.PathLike[str],
    entries: Iterable[ManifestEntry],
    *,
    preset: str,
    seed: int | None,
    generator_version: str,
    protocol: Mapping[str, Any] | None = None,
    created: str | None = None,
) -> Path:
    """Write ``directory/manifest.json`` atomically and return its path.

    Raises:
        InvalidInputError: a listed file is absent from ``directory``, file names or (subject,
            session) pairs repeat, or ``protocol`` is not JSON-able.
    """
    d = Path(directory)
    files = tuple(entries)
    names = [e.file for e in files]
    if len(set(names)) != len(names):
        raise InvalidInputError(f"manifest lists a file more than once: {names}")
    _check_sessions_unique(files, str(d))
    absent = [n for n in names if not (d / n).is_file()]
    if absent:
        raise InvalidInputError(f"manifest lists files that are not in {d}: {absent}")
    doc = {
        "format": DATASET_FORMAT_NAME,
        "format_version": DATASET_FORMAT_VERSION,
        "preset": str(preset),
        "seed": None if seed is None else int(seed),
        "generator_version": str(generator_version),
        "created": created or _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "protocol": dict(protocol or {}),
        "files": [dataclasses.asdict(e) for e in files],
    }
    try:
        text = json.dumps(doc, indent=2, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise InvalidInputError(f"manifest protocol must be JSON-able: {e}") from None
    target = d / MANIFEST_NAME
    with atomic_file(target) as tmp:
        tmp.write_text(text + "\n", encoding="utf-8")
    return target


def read_manifest(directory: str | os.PathLike[str]) -> Manifest:
    """Read and validate ``directory/manifest.json``.

    Raises:
        DataFormatError: no manifest, not JSON, not ours, a newer major version, a missing or
            mistyped field, or a file listed twice; the message names the file. (Two files of one
            subject session are refused by :func:`write_manifest`, not here, so that a hand-edited
            manifest still reads.)
    """
    p = Path(directory) / MANIFEST_NAME
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DataFormatError(f"{p}: no manifest; {Path(directory)} is not a data set") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise DataFormatError(f"{p}: cannot read the manifest ({e})") from None
    if not isinstance(doc, dict) or doc.get("format") != DATASET_FORMAT_NAME:
        got = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
        raise DataFormatError(f"{p}: format is {got!r}, expected {DATASET_FORMAT_NAME!r}")
    version = str(doc.get("format_version", ""))
    major = version.split(".")[0]
    if not major.isdigit() or int(major) != int(DATASET_FORMAT_VERSION.split(".")[0]):
        raise DataFormatError(
            f"{p}: format_version {version!r} is not supported; this reader reads {DATASET_FORMAT_VERSION}"
        )
    types = {"preset": str, "generator_version": str, "created": str, "protocol": dict, "files": list}
    for key, typ in types.items():
        if not isinstance(doc.get(key), typ):
            raise DataFormatError(f"{p}: field {key!r} must be a {typ.__name__}, got {doc.get(key)!r}")
    seed = doc.get("seed")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)):
        raise DataFormatError(f"{p}: field 'seed' must be an integer or null, got {seed!r}")
    entries: list[ManifestEntry] = []
    first: dict[str, int] = {}
    for i, row in enumerate(doc["files"]):
        try:
            entry = _entry(row)
        except (TypeError, ValueError) as e:
            raise DataFormatError(f"{p}: files[{i}] is invalid: {e}") from None
        if entry.file in first:
            raise DataFormatError(
                f"{p}: files[{i}] lists {entry.file} again (it is files[{first[entry.file]}]); each "
                "recording file is listed once"
            )
        first[entry.file] = i
        entries.append(entry)
    return Manifest(
        files=tuple(entries),
        preset=doc["preset"],
        seed=seed,
        generator_version=doc["generator_version"],
        created=doc["created"],
        protocol=doc["protocol"],
        format_version=version,
    )


def _entry(row: object) -> ManifestEntry:
    if not isinstance(row, dict):
        raise TypeError(f"expected an object, got {row!r}")
    kinds = {f: int for f in ("subject_id", "size_bytes", "n_samples", "n_channels", "n_trials", "n_frames")}
    kinds |= {"file": str, "sha256": str, "fs": float}
    values = {}
    for name, kind in kinds.items():
        v = row.get(name)
        ok = isinstance(v, int | float) if kind is float else isinstance(v, kind)
        if not ok or isinstance(v, bool):
            raise ValueError(f"field {name!r} must be a {kind.__name__}, got {v!r}")
        values[name] = kind(v)
    session = row.get("session", 1)  # absent from 1.0 manifests
    if isinstance(session, bool) or not isinstance(session, int) or session < 1:
        raise ValueError(f"field 'session' must be an integer ≥ 1, got {session!r}")
    values["session"] = session
    if Path(values["file"]).name != values["file"]:
        raise ValueError(f"file {values['file']!r} must be a plain file name inside the data set")
    return ManifestEntry(**values)


def _check_sessions_unique(entries: Iterable[ManifestEntry], where: str) -> None:
    first: dict[tuple[int, int], str] = {}
    for e in entries:
        key = (e.subject_id, e.session)
        if key in first:
            raise InvalidInputError(
                f"{where}: {first[key]} and {e.file} are both subject {key[0]} session {key[1]}; each "
                "subject session is one recording file"
            )
        first[key] = e.file
