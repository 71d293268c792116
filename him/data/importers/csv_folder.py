"""A folder of CSV/TXT files, one trial per file, named by a pattern (as LibEMG's loaders take them).

``--pattern`` describes the files' names relative to the folder, with fields ``{gesture}``
(required), ``{subject}``, ``{session}``, ``{repetition}`` (digits) and ``*`` (any characters but
"/"); "/" separates sub-folders. Example: ``S{subject}/G{gesture}_R{repetition}.csv``.

* Each matching file is one trial of its gesture, the whole file (rest at its ends included); files
  of one (subject, session) are concatenated, ordered by repetition, then motion id, then name,
  into one recording. A gesture that means rest ("rest", …) makes its file rest, no trial.
* Gestures given as numbers are motion ids (``--classes`` names them, else ``gesture_<id>``);
  gestures given as names are classes (``--classes`` fixes their ids, else they are numbered in
  sorted order).
* Columns are channels. A first row that is not numeric is a header and names the channels; a time
  column (``--time-column``, a header name or a 0-based index) is dropped. Delimiter: comma,
  semicolon, tab or white space, taken from the first row; "#" starts a comment.
* The files carry no rate and no unit: ``--fs`` is required, and without ``--unit`` the values must
  be integer counts. The label track is "cue" (the protocol's, not the movement's).
"""

from __future__ import annotations

import hashlib
import logging
import re
from collections import defaultdict
from pathlib import Path
from typing import NamedTuple

import numpy as np

from him._validation import format_choices
from him.data.importers.core import ImportOptions, Provenance, assemble
from him.data.importers.labels import is_rest
from him.data.importers.paths import SourceFile, list_source_files
from him.data.manifest import file_sha256
from him.data.recording import Recording
from him.errors import DataFormatError, InvalidInputError
from him.motions import REST_LABEL

__all__ = ["PATTERN_FIELDS", "compile_pattern", "import_csv_folder", "read_table"]

log = logging.getLogger(__name__)

PATTERN_FIELDS: tuple[str, ...] = ("gesture", "subject", "session", "repetition")
"""Fields a ``--pattern`` may hold; ``gesture`` is required."""

_TOKEN = re.compile(r"\{([^{}]*)\}|\*")
_SHOWN = 5  # file names listed when nothing matches


def compile_pattern(pattern: str) -> re.Pattern[str]:
    """The regular expression of a file name pattern (see the module docstring).

    Raises:
        InvalidInputError: an unknown or repeated field, no ``{gesture}``, or a path that is absolute
            or climbs out of the folder (``..``).
    """
    parts = pattern.replace("\\", "/").split("/")
    if pattern.startswith(("/", "\\")) or ".." in parts or re.match(r"^[A-Za-z]:", pattern):
        raise InvalidInputError(
            f"pattern {pattern!r} must name files inside the folder: no absolute path and no '..'"
        )
    out, seen, pos = [], set(), 0
    for m in _TOKEN.finditer(pattern):
        out.append(re.escape(pattern[pos : m.start()]))
        pos = m.end()
        if m[0] == "*":
            out.append(r"[^/]*")
            continue
        name = m[1]
        if name not in PATTERN_FIELDS:
            raise InvalidInputError(
                f"unknown pattern field {{{name}}}; expected one of: {format_choices(PATTERN_FIELDS)}"
            )
        if name in seen:
            raise InvalidInputError(f"pattern {pattern!r} has the field {{{name}}} twice")
        seen.add(name)
        out.append(rf"(?P<{name}>[^/]+?)" if name == "gesture" else rf"(?P<{name}>\d+)")
    out.append(re.escape(pattern[pos:]))
    if "gesture" not in seen:
        raise InvalidInputError(
            f"pattern {pattern!r} has no {{gesture}} field; each file is one gesture's trial"
        )
    return re.compile("".join(out).replace(r"\/", "/"))


def _first_row(path: Path, where: str) -> tuple[int, str]:
    with path.open(encoding="utf-8-sig", errors="replace") as fh:
        for i, line in enumerate(fh):
            text = line.split("#", 1)[0].strip()
            if text:
                return i, text
    raise DataFormatError(f"{where}: the file holds no rows")


def _delimiter(row: str) -> str | None:
    return next((d for d in (",", ";", "\t") if d in row), None)


def _ragged(path: Path, skip: int, delimiter: str | None) -> str | None:
    """The first row whose column count differs from the first data row's, as a sentence, or None."""
    want = None
    with path.open(encoding="utf-8-sig", errors="replace") as fh:
        for i, line in enumerate(fh):
            text = line.split("#", 1)[0].strip()
            if i < skip or not text:
                continue
            k = len(text.split(delimiter))
            if want is None:
                want, first = k, i + 1
            elif k != want:
                return f"row {i + 1} has {k} columns, row {first} has {want}"
    return None


def read_table(path: Path, where: str, time_column: str | None = None) -> tuple[np.ndarray, list[str] | None]:
    """The samples of one CSV/TXT file, (n, C) float64, and its channel names (None without header).

    Raises:
        DataFormatError: no rows, rows of differing column counts (naming the row), a value that is
            not a number, or a ``time_column`` the file does not have.
    """
    line, row = _first_row(path, where)
    delimiter = _delimiter(row)
    tokens = [t.strip() for t in row.split(delimiter)]
    try:
        [float(t) for t in tokens]
        header = None
    except ValueError:
        header = tokens
    skip = line + 1 if header else line
    try:
        values = np.loadtxt(
            path, delimiter=delimiter, skiprows=skip, ndmin=2, comments="#", encoding="utf-8-sig"
        )
    except ValueError as e:
        ragged = _ragged(path, skip, delimiter)
        why = f"rows have differing numbers of columns: {ragged}" if ragged else str(e)
        raise DataFormatError(f"{where}: {why}") from None
    if values.shape[0] == 0:
        raise DataFormatError(f"{where}: the file holds no data rows")
    if header is not None and len(header) != values.shape[1]:
        raise DataFormatError(f"{where}: the header has {len(header)} columns, the rows {values.shape[1]}")
    if time_column is not None:
        if header is not None and time_column in header:
            k = header.index(time_column)
        elif time_column.isdigit() and int(time_column) < values.shape[1]:
            k = int(time_column)
        else:
            cols = format_choices(header) if header else f"0–{values.shape[1] - 1} (no header)"
            raise DataFormatError(f"{where}: no time column {time_column!r}; the columns are {cols}")
        values = np.delete(values, k, axis=1)
        header = None if header is None else header[:k] + header[k + 1 :]
    if values.shape[1] == 0:
        raise DataFormatError(f"{where}: no EMG columns are left")
    return values, header


class _Trial(NamedTuple):
    src: SourceFile
    motion: int
    repetition: int
    key: tuple[int, int]


def _gesture_ids(
    gestures: list[str], classes: tuple[str, ...] | None, where: str
) -> tuple[dict[str, int], list[str]]:
    """Motion id of each gesture string (``REST_LABEL`` for rest) and the class names."""
    if all(g.isdigit() for g in gestures):
        top = max(int(g) for g in gestures)
        if classes is not None and len(classes) <= top:
            raise InvalidInputError(
                f"{where}: gestures go up to {top} but --classes names {len(classes)} classes; it must name "
                f"ids 0–{top}"
            )
        names = list(classes) if classes is not None else [f"gesture_{i}" for i in range(top + 1)]
        return {g: REST_LABEL if is_rest(names[int(g)]) else int(g) for g in gestures}, names
    names = list(classes) if classes is not None else sorted({g for g in gestures if not is_rest(g)})
    index = {c.lower(): i for i, c in enumerate(names) if not is_rest(c)}
    unknown = sorted({g for g in gestures if not is_rest(g) and g.lower() not in index})
    if unknown:
        raise InvalidInputError(
            f"{where}: gestures {unknown} are not among the classes {names}; fix --classes or the file names"
        )
    return {g: REST_LABEL if is_rest(g) else index[g.lower()] for g in gestures}, names


def import_csv_folder(root: Path, options: ImportOptions) -> list[Recording]:
    """Every (subject, session) of a folder of CSV/TXT trials (see the module docstring).

    Raises:
        InvalidInputError: no ``pattern`` (or a bad one), gestures outside ``classes``.
        DataFormatError: no file matches (the message gives the pattern, the folder and a few file
            names seen), channel counts that differ between files, and every refusal of
            :func:`read_table` and :func:`~him.data.importers.core.assemble`.
    """
    if options.pattern is None:
        raise InvalidInputError(
            f"{root}: a folder of CSV/TXT trials needs --pattern, e.g. "
            "'S{subject}_G{gesture}_R{repetition}.csv'"
        )
    rx = compile_pattern(options.pattern)
    files = list_source_files(root)
    matched = [(f, m) for f in files if (m := rx.fullmatch(f.relative))]
    if not matched:
        seen = ", ".join(f.relative for f in files[:_SHOWN]) + (
            f", … ({len(files)} files)" if len(files) > _SHOWN else ""
        )
        raise DataFormatError(
            f"{root}: no file matches the pattern {options.pattern!r}; files seen: {seen or 'none'}"
        )
    ids, class_names = _gesture_ids(sorted({m["gesture"] for _, m in matched}), options.classes, str(root))
    groups: dict[tuple[int, int], list[_Trial]] = defaultdict(list)
    for f, m in matched:
        d = m.groupdict()
        subject = options.subject if options.subject is not None else int(d.get("subject") or 0)
        session = options.session if options.session is not None else int(d.get("session") or 1)
        if session < 1:
            raise DataFormatError(f"{f.relative}: session {session}; sessions are numbered from 1")
        rep = int(d["repetition"]) if d.get("repetition") is not None else 0
        groups[subject, session].append(_Trial(f, ids[d["gesture"]], rep, (subject, session)))
    has_rep = "repetition" in rx.groupindex
    return [
        _recording(
            sorted(ts, key=lambda t: (t.repetition, t.motion, t.src.relative)),
            root,
            class_names,
            has_rep,
            options,
        )
        for _, ts in sorted(groups.items())
    ]


def _recording(
    trials: list[_Trial], root: Path, class_names: list[str], has_rep: bool, options: ImportOptions
) -> Recording:
    subject, session = trials[0].key
    where = f"{root.name} subject {subject} session {session}"
    blocks, names, hashes = [], None, []
    for t in trials:
        values, header = read_table(t.src.path, t.src.relative, options.time_column)
        if blocks and values.shape[1] != blocks[0].shape[1]:
            raise DataFormatError(
                f"{t.src.relative}: {values.shape[1]} channels, but {trials[0].src.relative} has "
                f"{blocks[0].shape[1]}; the files of one session must have the same columns"
            )
        blocks.append(values)
        names = names or header
        hashes.append((t.src.relative, file_sha256(t.src.path)))
    lengths = np.array([b.shape[0] for b in blocks])
    listing = "".join(f"{h}  {r}\n" for r, h in hashes).encode()
    prov = Provenance(
        f"{root.name}/{options.pattern}", hashlib.sha256(listing).hexdigest(), "csv", files=tuple(hashes)
    )
    return assemble(
        np.concatenate(blocks),
        where=where,
        provenance=prov,
        options=options,
        fs=None,
        units=None,
        labels=np.repeat(np.array([t.motion for t in trials], np.int16), lengths),
        class_names=class_names,
        label_track="cue",
        channel_names=names,
        subject=subject,
        session=session,
        split=np.repeat(np.arange(len(trials)), lengths),
        repetition=np.repeat(np.array([t.repetition for t in trials]), lengths) if has_rep else None,
        attrs={"trial_files": [t.src.relative for t in trials]},
    )
