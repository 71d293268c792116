"""A data set: a directory of recording files (one per subject session) and a JSON manifest.

::

    my_dataset/
        manifest.json       format "him-dataset" 1.1, protocol, seed, generator version, file list
        subject_00.h5       one recording file per subject session (:mod:`him.data.hdf5`)
        subject_01.h5
        subject_01_s2.h5    subject 1's second session
        ...

The manifest (:mod:`him.data.manifest`) lists, per file, its subject id, session, size in bytes,
SHA-256 and a few figures (samples, channels, trials, frames, rate); :class:`Dataset` checks each file
against it when the data set is opened and when a recording is read. The manifest's names are
re-exported here.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from him.data.hdf5 import RecordingInfo, read_recording, read_recording_info
from him.data.hdf5_probe import judged, probe_all
from him.data.manifest import (
    DATASET_FORMAT_NAME,
    DATASET_FORMAT_VERSION,
    MANIFEST_NAME,
    Manifest,
    ManifestEntry,
    file_sha256,
    manifest_entry,
    read_manifest,
    write_manifest,
)
from him.data.recording import Recording
from him.errors import DataFormatError, InvalidInputError

__all__ = [
    "DATASET_FORMAT_NAME",
    "DATASET_FORMAT_VERSION",
    "MANIFEST_NAME",
    "PROBE_AHEAD",
    "Dataset",
    "Manifest",
    "ManifestEntry",
    "is_dataset",
    "manifest_entry",
    "open_dataset",
    "read_manifest",
    "recording_filename",
    "write_manifest",
]


PROBE_AHEAD = 16
"""Files a read of a data set's file judges ahead in the same child process (:func:`probe_all`)."""


def recording_filename(subject_id: int, session: int = 1) -> str:
    """File name of a subject session's recording in a data set.

    Session 1 is ``subject_03.h5`` (the name of data sets with one session per subject); session
    ``k`` ≥ 2 is ``subject_03_s2.h5``.

    Raises:
        InvalidInputError: ``subject_id`` < 0 or ``session`` < 1.
    """
    subject_id, session = int(subject_id), int(session)
    if subject_id < 0 or session < 1:
        raise InvalidInputError(f"subject id must be ≥ 0 and session ≥ 1, got {subject_id} and {session}")
    suffix = "" if session == 1 else f"_s{session}"
    return f"subject_{subject_id:02d}{suffix}.h5"


def is_dataset(directory: str | os.PathLike[str]) -> bool:
    """True if ``directory`` holds a ``manifest.json`` of format :data:`DATASET_FORMAT_NAME`."""
    try:
        read_manifest(directory)
    except DataFormatError:
        return False
    return True


@dataclass(frozen=True)
class Dataset:
    """An opened data set: its directory and manifest. Recordings are read on demand.

    ``len(ds)`` files; ``ds[i]`` reads file ``i``; iterating reads one recording at a time.
    """

    root: Path
    manifest: Manifest

    @classmethod
    def open(cls, directory: str | os.PathLike[str], *, verify: bool = False) -> Dataset:
        """Open a data set: validate its manifest and check that every listed file exists with its size.

        Args:
            verify: also recompute every file's SHA-256 (reads all data once) and, once the checksum
                matches, check the file's structure (no link, external storage or virtual dataset)
                and that its subject id, sample, channel, trial and frame counts and EMG rate are
                those of the manifest (reads each file's metadata, not its bulk data).

        Raises:
            DataFormatError: bad manifest, a missing file, a file that is a symbolic link or resolves
                outside ``directory``, a size or checksum mismatch, or (``verify``) a file that
                disagrees with its manifest entry or is not a readable recording.
        """
        root = Path(directory)
        manifest = read_manifest(root)
        for e in manifest.files:
            p = _checked_path(root, e)
            if verify:
                digest = file_sha256(p)
                if digest != e.sha256:
                    raise DataFormatError(f"{p}: SHA-256 {digest} differs from the manifest's {e.sha256}")
                _check_figures(p, e, read_recording_info(p))
        return cls(root, manifest)

    def __len__(self) -> int:
        return len(self.manifest.files)

    @property
    def paths(self) -> tuple[Path, ...]:
        """Paths of the recording files, in manifest order."""
        return tuple(self.root / e.file for e in self.manifest.files)

    @property
    def subject_ids(self) -> tuple[int, ...]:
        """Subject id of each file, in manifest order."""
        return tuple(e.subject_id for e in self.manifest.files)

    @property
    def sessions(self) -> tuple[int, ...]:
        """Session of each file (≥ 1), in manifest order."""
        return tuple(e.session for e in self.manifest.files)

    def read(self, i: int, *, load_frames: bool = True) -> Recording:
        """Read recording ``i`` (0 ≤ i < len(self)) from disk.

        The file is checked as :meth:`open` does without ``verify`` (a regular file inside the data
        set, of the manifest's size), read, and its figures compared with its manifest entry.

        Raises:
            InvalidInputError: ``i`` is not an index of the data set.
            DataFormatError: the file is missing, a symbolic link, of another size, not a readable
                recording, or disagrees with its manifest entry.
        """
        if isinstance(i, bool) or not isinstance(i, int) or not 0 <= i < len(self):
            raise InvalidInputError(f"recording index must be an integer in [0, {len(self)}), got {i!r}")
        e = self.manifest.files[i]
        p = _checked_path(self.root, e)
        if not judged(p):  # then its next files are most likely not judged either
            probe_all([p, *self._checked_paths(i + 1, i + PROBE_AHEAD)])
        rec = read_recording(p, load_frames=load_frames)
        _check_figures(p, e, rec)
        return rec

    def _checked_paths(self, start: int, stop: int) -> list[Path]:
        """The files ``start … stop − 1`` (within the data set) that pass :meth:`read`'s path checks."""
        out = []
        for e in self.manifest.files[start:stop]:
            try:
                out.append(_checked_path(self.root, e))
            except DataFormatError:  # refused when it is read
                pass
        return out

    def __getitem__(self, i: int) -> Recording:
        return self.read(i)

    def recordings(self, *, load_frames: bool = True) -> Iterator[Recording]:
        """Read the recordings one at a time, in manifest order."""
        for i in range(len(self)):
            yield self.read(i, load_frames=load_frames)

    def __iter__(self) -> Iterator[Recording]:
        return self.recordings()


def _checked_path(root: Path, e: ManifestEntry) -> Path:
    """``root / e.file`` after checking it is a regular file inside ``root`` of the manifest's size."""
    p = root / e.file
    if p.is_symlink():
        raise DataFormatError(
            f"{p}: is a symbolic link (to {os.readlink(p)!r}); a data set's recordings must be regular "
            "files inside its directory"
        )
    if not p.is_file():
        raise DataFormatError(f"{root}: manifest lists {e.file}, which does not exist")
    if not p.resolve().is_relative_to(root.resolve()):
        raise DataFormatError(f"{p}: resolves to {p.resolve()}, outside the data set directory {root}")
    size = p.stat().st_size
    if size != e.size_bytes:
        raise DataFormatError(
            f"{p}: size is {size} bytes, the manifest says {e.size_bytes}; the file was changed or truncated"
        )
    return p


_FIGURES = ("subject_id", "n_samples", "n_channels", "n_trials", "n_frames", "fs")


def _check_figures(p: Path, e: ManifestEntry, got: Recording | RecordingInfo) -> None:
    """Refuse a file whose subject id, sizes or EMG rate differ from its manifest entry."""
    wrong = [
        f"{name} is {getattr(got, name)!r} in the file but {getattr(e, name)!r} in the manifest"
        for name in _FIGURES
        if getattr(got, name) != getattr(e, name)
    ]
    if wrong:
        raise DataFormatError(f"{p}: the file disagrees with its manifest entry: {'; '.join(wrong)}")


def open_dataset(directory: str | os.PathLike[str], *, verify: bool = False) -> Dataset:
    """Same as :meth:`Dataset.open`."""
    return Dataset.open(directory, verify=verify)
