"""Files of an import source: a safe walk of a folder (the SHA-256 that provenance records is
:func:`him.data.manifest.file_sha256`).

A folder of recordings is untrusted input: :func:`list_source_files` never follows a symbolic link
(to a file or a folder), never leaves the folder, skips hidden entries (names starting with ".") and
descends at most :data:`MAX_DEPTH` levels. What it skips is logged.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path
from typing import NamedTuple

from him.errors import DataFormatError

__all__ = ["MAX_DEPTH", "SourceFile", "list_source_files"]

log = logging.getLogger(__name__)

MAX_DEPTH = 4
"""Folder levels below the source folder that are searched for recordings."""


class SourceFile(NamedTuple):
    """One file of an import source."""

    path: Path
    relative: str
    """Its name relative to the source folder, POSIX style (the file name when the source is a file)."""


def list_source_files(root: Path, suffixes: tuple[str, ...] | None = None) -> list[SourceFile]:
    """Regular files under ``root`` (symbolic links and hidden entries skipped), sorted by relative name.

    Args:
        root: the source folder.
        suffixes: lower-case suffixes to keep (".xdf", ...); None keeps every file.

    Raises:
        DataFormatError: ``root`` is not a folder.
    """
    if not root.is_dir():
        raise DataFormatError(f"{root}: not a folder")
    base = root.resolve()
    out: list[SourceFile] = []
    for dirpath, dirnames, filenames in os.walk(root, followlinks=False):
        here = Path(dirpath)
        depth = len(here.relative_to(root).parts)
        kept = []
        for d in sorted(dirnames):
            p = here / d
            if d.startswith("."):
                continue
            if p.is_symlink():
                log.warning("skipped %s: a symbolic link to a folder is not followed", p)
            elif depth < MAX_DEPTH:
                kept.append(d)
        dirnames[:] = kept
        for name in sorted(filenames):
            p = here / name
            if name.startswith("."):
                continue
            if p.is_symlink():
                log.warning("skipped %s: a symbolic link is not followed", p)
                continue
            if not p.is_file() or not p.resolve().is_relative_to(base):
                continue
            if suffixes is None or p.suffix.lower() in suffixes:
                out.append(SourceFile(p, p.relative_to(root).as_posix()))
    return sorted(out, key=lambda f: f.relative)
