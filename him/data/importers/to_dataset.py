"""Writing imported recordings as a data set: one HDF5 file per (subject, session) and a manifest.

:func:`import_to_dataset` is all or nothing. It checks the output directory first (refusing a
non-empty one unless ``overwrite``), then imports and writes each recording into a hidden staging
folder inside it (``.him-import-<8 hex>.tmp``), so the memory held is one recording at a time. Only
when every recording is written does it clear the old data set's files (with ``overwrite``: only
files of ours, see :func:`~him.data.prepare_output_dir`), move the new files in and write the
manifest. On any failure, Ctrl-C included, the staging folder and everything moved are removed and
a directory the import created is removed again; an old data set is left as it was unless the
failure came after it was cleared.
"""

from __future__ import annotations

import logging
import os
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Any

from him._version import __version__
from him.data.dataset import Dataset, ManifestEntry, manifest_entry, recording_filename, write_manifest
from him.data.hdf5 import write_recording
from him.data.hdf5_probe import trust
from him.data.importers.core import ImportOptions
from him.data.importers.registry import detect_format, iter_recordings
from him.data.output_dir import check_output_dir, prepare_output_dir
from him.data.recording import Recording
from him.errors import DataFormatError

__all__ = ["IMPORT_PRESET", "import_to_dataset"]

log = logging.getLogger(__name__)

IMPORT_PRESET = "import"
"""The ``preset`` of the manifest of an imported data set."""


def import_to_dataset(
    src: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    fmt: str | None = None,
    overwrite: bool = False,
    compression: str | None = "gzip",
    on_recording: Callable[[Recording, Path], None] | None = None,
    **options: Any,
) -> Dataset:
    """Import ``src`` (a file or a folder) and write it as a data set in ``out_dir``.

    Args:
        src: the source, as :func:`~him.data.importers.import_recordings` takes it.
        out_dir: the data set directory; absent or empty, or (``overwrite``) a previous data set.
        fmt: the import format; None detects it.
        overwrite: replace the recordings and manifest of ours in ``out_dir``.
        compression: of the recording files (:func:`~him.data.write_recording`).
        on_recording: called with each recording and its file name once it is written (staged).
        options: keywords of :class:`~him.data.importers.core.ImportOptions`.

    Returns:
        The data set, opened.

    Raises:
        InvalidInputError: a refused output directory, an unknown format or option.
        DataFormatError: every refusal of the importer; two recordings of one (subject, session)
            (the message names their sources); a source without any recording.
        ImportError: the format's reader is not installed.
    """
    opts = ImportOptions.from_kwargs(**options)
    source = Path(src)
    fmt = fmt or detect_format(source)
    recordings = iter_recordings(source, fmt, **options)
    out = Path(out_dir)
    check_output_dir(out, overwrite=overwrite)
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    staging = out / f".him-import-{uuid.uuid4().hex[:8]}.tmp"
    staging.mkdir()
    moved: list[Path] = []
    try:
        entries = _stage(recordings, staging, compression, on_recording)
        if not entries:
            raise DataFormatError(f"{source}: no recording was imported")
        if overwrite:
            prepare_output_dir(out, overwrite=True)
        for e in entries:
            target = out / e.file
            os.replace(staging / e.file, target)
            moved.append(target)
            trust(target)
        protocol = {"importer": fmt, "source": source.name, "options": opts.as_dict()}
        write_manifest(
            out, entries, preset=IMPORT_PRESET, seed=None, generator_version=__version__, protocol=protocol
        )
        staging.rmdir()
    except BaseException:
        _clean(staging, moved, out if created else None)
        raise
    return Dataset.open(out)


def _stage(
    recordings: Any,
    staging: Path,
    compression: str | None,
    on_recording: Callable[[Recording, Path], None] | None,
) -> list[ManifestEntry]:
    entries: list[ManifestEntry] = []
    sources: dict[tuple[int, int], str] = {}
    for rec in recordings:
        key = (rec.subject_id, int(rec.attrs.get("session", 1)))
        src = rec.attrs.get("provenance", {}).get("source_file", "?")
        if key in sources:
            raise DataFormatError(
                f"{sources[key]} and {src} are both subject {key[0]} session {key[1]}; a data set holds one "
                "recording per subject session: pass --subject / --session, or import them into separate "
                "data sets"
            )
        sources[key] = src
        path = write_recording(staging / recording_filename(*key), rec, compression=compression)
        entries.append(manifest_entry(path, rec))
        if on_recording is not None:
            on_recording(rec, path)
    return sorted(entries, key=lambda e: (e.subject_id, e.session))


def _clean(staging: Path, moved: list[Path], created: Path | None) -> None:
    for p in moved:
        p.unlink(missing_ok=True)
    if staging.is_dir():
        for p in staging.iterdir():
            p.unlink(missing_ok=True)
        staging.rmdir()
    if created is not None:
        try:
            created.rmdir()
        except OSError:
            log.warning("left %s in place: it is not empty", created)
