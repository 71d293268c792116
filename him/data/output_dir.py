"""Getting a directory ready to receive a data set, removing only what this package wrote there.

:func:`check_output_dir` decides, without changing anything, whether a directory may receive a data
set (so a generator can refuse before hours of work); :func:`prepare_output_dir` then acts on the same
decision. What counts as ours is decided by each file's content and name, never by a manifest's word:

* a recording file named as a data set's writer names it (``subject_NN.h5``, ``subject_NN_sK.h5``, see
  :func:`~him.data.recording_filename`) whose root attribute ``format`` is ``him-recording``;
* the data set's ``manifest.json``, when it is a manifest of ours;
* leftover temporaries of interrupted atomic writes of those names (``.subject_NN.h5.<8 hex>.tmp``,
  ``.manifest.json.<8 hex>.tmp``).

Anything else stays, including a file the manifest lists (a hand-edited or foreign manifest may list
any name) and a recording renamed by its user; each file that stays although a manifest lists it, or
that is an ``.h5`` file, is reported with a logged warning.
"""

from __future__ import annotations

import logging
import os
import re
from pathlib import Path

from him.data.dataset import MANIFEST_NAME, is_dataset, read_manifest, recording_filename
from him.data.hdf5_read import is_recording_file
from him.errors import DataFormatError, InvalidInputError

__all__ = ["check_output_dir", "prepare_output_dir"]

log = logging.getLogger(__name__)

_RECORDING_RE = re.compile(r"subject_(\d+)(?:_s(\d+))?\.h5")
_TMP_RE = re.compile(r"\.(subject_\d+(?:_s\d+)?\.h5|manifest\.json)\.[0-9a-f]{8}\.tmp")  # of atomic_file


def _is_our_name(name: str) -> bool:
    m = _RECORDING_RE.fullmatch(name)
    session = int(m[2]) if m is not None and m[2] else 1
    return m is not None and session >= 1 and recording_filename(int(m[1]), session) == name


def _nearest_existing(d: Path) -> Path:
    a = d
    while not a.exists() and a != a.parent:
        a = a.parent
    return a


def _check_writable(d: Path) -> None:
    if d.exists():
        if not d.is_dir():
            raise InvalidInputError(f"output {d} exists and is not a directory")
        where = d
    else:
        where = _nearest_existing(d)
        if not where.is_dir():
            raise InvalidInputError(f"cannot create output directory {d}: {where} is a file, not a directory")
    if not os.access(where, os.W_OK | os.X_OK):
        raise InvalidInputError(
            f"cannot write output directory {d}: no write permission in {where}; choose another directory"
        )


def _plan(d: Path, overwrite: bool) -> list[Path]:
    """The files to remove from ``d`` (empty for an absent or empty directory), or raise a refusal."""
    _check_writable(d)
    if not d.exists():
        return []
    content = sorted(d.iterdir())
    if not content:
        return []
    dataset = is_dataset(d)
    if not overwrite:
        what = "already holds a data set" if dataset else "is not empty and is not a data set"
        raise InvalidInputError(
            f"output directory {d} {what}; pass --overwrite (overwrite=True) to replace the recordings in it"
        )
    manifest = d / MANIFEST_NAME
    if not dataset and (manifest.exists() or manifest.is_symlink()):
        raise InvalidInputError(
            f"{manifest} is not a him data set manifest; refusing to replace it even with --overwrite: move "
            "it away or choose another output directory"
        )
    listed = set()
    if dataset:
        try:
            listed = {e.file for e in read_manifest(d).files}
        except DataFormatError:  # pragma: no cover - is_dataset read it a moment ago
            listed = set()
    doomed, kept = [], []
    for p in content:
        regular = p.is_file() and not p.is_symlink()
        if p.name == MANIFEST_NAME:
            doomed.append(p)  # ours: is_dataset(d)
        elif _TMP_RE.fullmatch(p.name) and regular:
            doomed.append(p)
        elif _is_our_name(p.name):
            if regular and is_recording_file(p):
                doomed.append(p)
            elif p.exists() or p.is_symlink():
                what = "a symbolic link" if p.is_symlink() else "not a him recording (or not a readable one)"
                raise InvalidInputError(
                    f"{p} is {what}; refusing to replace it even with --overwrite: move it away or choose "
                    "another output directory"
                )
        elif p.name in listed or p.suffix == ".h5":
            kept.append(p)
    for p in kept:
        why = "the manifest lists it, but" if p.name in listed else "an .h5 file, but"
        log.warning(
            "kept %s: %s only him recordings named subject_NN.h5 and the manifest are removed; delete it "
            "yourself if it is no longer wanted",
            p,
            why,
        )
    return doomed


def check_output_dir(directory: str | os.PathLike[str], *, overwrite: bool = False) -> None:
    """Raise if :func:`prepare_output_dir` would refuse ``directory``; change nothing.

    Raises:
        InvalidInputError: as :func:`prepare_output_dir`.
    """
    _plan(Path(directory), overwrite)


def prepare_output_dir(directory: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
    """Make ``directory`` ready to receive a new data set and return it.

    * absent: created (with parents);
    * empty directory: used as is;
    * a data set (our manifest): refused unless ``overwrite``; with ``overwrite`` its manifest and
      our recording files in it are removed (see the module docstring for what is ours);
    * a non-empty directory that is not a data set: refused unless ``overwrite``; with ``overwrite``
      only our recording files in it are removed.

    Nothing else is ever removed, whatever a manifest lists, and sub-directories are not entered.
    Files kept although a manifest lists them, and ``.h5`` files kept, are reported as logged
    warnings. Even with ``overwrite``, a file that a writer would replace but that is not ours (a
    ``manifest.json`` that is not ours, a ``subject_NN.h5`` that is not a readable recording, or a
    symbolic link by those names) makes the call refuse.

    Raises:
        InvalidInputError: ``directory`` is a file, lies under a file, cannot be written, or the
            refusals above (the message names the directory and says to pass ``--overwrite``).
    """
    d = Path(directory)
    doomed = _plan(d, overwrite)
    if not d.exists():
        try:
            d.mkdir(parents=True)
        except OSError as e:
            raise InvalidInputError(f"cannot create output directory {d}: {e.strerror or e}") from None
        return d
    for p in doomed:
        p.unlink(missing_ok=True)
        log.info("removed %s", p)
    return d
