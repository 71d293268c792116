"""What every importer shares: the options, units, and the assembly of a :class:`Recording`.

An importer reads its format into plain arrays (the samples as the file holds them, their unit and
resolution, a label track) and hands them to :func:`assemble`, which applies the user's options,
converts to µV, quantises to int16 (:mod:`.quantise`), cuts the trials (:mod:`.labels`), refuses a
recording shorter than one feature window, and writes the attributes other parts of the library
read:

* ``session`` (int ≥ 1), ``class_names`` (list, indexed by motion id; rest is -1),
  ``channel_names`` (list);
* ``emg_unit``: "uV" (``emg * scale_uV`` is µV) or "counts" (the physical unit is unknown and
  ``scale_uV`` is a nominal 1.0); ``emg_unit_source``: what the file (or ``--unit``) said;
* ``label_track``: "cue" (labels from a cue or stimulus schedule) or "observed" (from the movement);
* ``quantisation``: the scale, the largest rounding error, whether it is lossless, offsets removed;
* ``provenance``: ``source_file``, ``sha256``, ``importer``, ``options``, ``him_version`` (and the
  reading library's version, ``reader``, where one is used).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from him._validation import check_sampling_rate, format_choices
from him._version import __version__
from him.data.importers.labels import build_trials
from him.data.importers.quantise import Quantised, quantise_uV
from him.data.recording import Recording
from him.errors import DataFormatError, InvalidInputError

__all__ = [
    "EMG_UNITS",
    "LABEL_TRACKS",
    "MIN_DURATION_S",
    "UV_PER_UNIT",
    "ImportOptions",
    "Provenance",
    "assemble",
    "missing_extra",
    "parse_unit",
]

EMG_UNITS: tuple[str, ...] = ("uV", "mV", "V", "counts")
"""Units ``--unit`` accepts; "counts" means the physical unit is unknown."""
UV_PER_UNIT: dict[str, float] = {"uV": 1.0, "mV": 1e3, "V": 1e6}
"""µV per unit of each physical unit."""
LABEL_TRACKS: tuple[str, ...] = ("cue", "observed")
"""What a label track follows: a cue/stimulus schedule, or the movement as observed."""
MIN_DURATION_S = 0.2
"""Shortest recording imported, s: one feature window of the recogniser (``window_s`` = 0.2 s)."""

_UNIT_WORDS = {
    "uV": ("uv", "µv", "μv", "microvolt", "microvolts", "micro volts", "1e-6 v"),
    "mV": ("mv", "millivolt", "millivolts", "milli volts", "1e-3 v"),
    "V": ("v", "volt", "volts"),
    "counts": ("counts", "count", "adu", "lsb", "digital", "raw", "a.u.", "au", "arbitrary"),
}
_PARSE = {w: unit for unit, words in _UNIT_WORDS.items() for w in words}


def parse_unit(text: object) -> str | None:
    """The unit of :data:`EMG_UNITS` that a file's unit string names, or None when it names none.

    Case and surrounding spaces are ignored; "µV", "uV", "microvolts" are "uV"; "mV", "millivolts"
    "mV"; "V", "volts" "V"; "counts", "ADU", "a.u." "counts".
    """
    if not isinstance(text, str):
        return None
    return _PARSE.get(text.strip().lower())


def missing_extra(module: str) -> ImportError:
    """The error raised when an optional reader is not installed, naming the extra that installs it."""
    return ImportError(
        f"reading this format needs the Python package {module!r}, which is not installed; install it "
        'with: pip install "him-skill-transfer[import]"'
    )


@dataclass(frozen=True, kw_only=True)
class ImportOptions:
    """The user's choices for an import (each None: what the file says, or the format's default).

    Attributes:
        fs: EMG sampling rate, Hz; overrides the file's.
        unit: EMG unit, one of :data:`EMG_UNITS`; overrides the file's.
        classes: class names indexed by motion id (names meaning rest hold their place).
        pattern: CSV folders: file name pattern with fields ``{subject}``, ``{session}``,
            ``{gesture}``, ``{repetition}`` and ``*`` wildcards, e.g.
            ``S{subject}_G{gesture}_R{repetition}.csv``.
        time_column: CSV: name (header) or 0-based index of a time column to drop.
        emg_stream: XDF: name of the EMG stream.
        marker_stream: XDF: name of the marker stream.
        subject: subject id (≥ 0); overrides the file's.
        session: session number (≥ 1); overrides the file's.
        label_track: "cue" or "observed"; overrides the format's default.

    Raises:
        InvalidInputError: a value of wrong type or range (on construction).
    """

    fs: float | None = None
    unit: str | None = None
    classes: tuple[str, ...] | None = None
    pattern: str | None = None
    time_column: str | None = None
    emg_stream: str | None = None
    marker_stream: str | None = None
    subject: int | None = None
    session: int | None = None
    label_track: str | None = None

    def __post_init__(self) -> None:
        if self.fs is not None:
            object.__setattr__(self, "fs", check_sampling_rate(self.fs, "fs"))
        if self.unit is not None and self.unit not in EMG_UNITS:
            raise InvalidInputError(
                f"unknown unit {self.unit!r}; expected one of: {format_choices(EMG_UNITS)}"
            )
        if self.label_track is not None and self.label_track not in LABEL_TRACKS:
            raise InvalidInputError(
                f"unknown label track {self.label_track!r}; expected one of: {format_choices(LABEL_TRACKS)}"
            )
        if self.classes is not None:
            names = tuple(str(c).strip() for c in self.classes)
            if not names or not all(names) or len({n.lower() for n in names}) != len(names):
                raise InvalidInputError(f"classes must be distinct non-empty names, got {list(self.classes)}")
            object.__setattr__(self, "classes", names)
        for name, low in (("subject", 0), ("session", 1)):
            v = getattr(self, name)
            if v is not None and (isinstance(v, bool) or not isinstance(v, int | np.integer) or v < low):
                raise InvalidInputError(f"{name} must be an integer ≥ {low}, got {v!r}")
        for name in ("pattern", "time_column", "emg_stream", "marker_stream"):
            v = getattr(self, name)
            if v is not None and (not isinstance(v, str) or not v):
                raise InvalidInputError(f"{name} must be a non-empty string, got {v!r}")

    @classmethod
    def from_kwargs(cls, **options: Any) -> ImportOptions:
        """Build from keywords, refusing an unknown one with the list of known options."""
        known = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(options) - set(known))
        if unknown:
            raise InvalidInputError(
                f"unknown import option(s) {unknown}; expected one of: {format_choices(known)}"
            )
        return cls(**options)

    def as_dict(self) -> dict[str, Any]:
        """The options given (not None), JSON-able, for the provenance record."""
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if v is not None:
                out[f.name] = list(v) if isinstance(v, tuple) else v
        return out


class Provenance(NamedTuple):
    """Where a recording came from (``attrs["provenance"]``)."""

    source_file: str
    """The file, relative to the import source (the file name when the source is a file)."""
    sha256: str
    """Hex SHA-256 of its bytes (of the list of files and their hashes, for a folder of trials)."""
    importer: str
    """The format name, one of :data:`him.data.importers.IMPORT_FORMATS`."""
    reader: str | None = None
    """The library that parsed the file and its version, if any ("pyxdf 1.17.5")."""
    files: tuple[tuple[str, str], ...] = ()
    """(relative name, SHA-256) of each file, when several files make one recording."""


def _units(units: str | Sequence[str | None] | None, n_ch: int, opts: ImportOptions, where: str) -> list:
    if opts.unit is not None:
        return [opts.unit] * n_ch
    per = [units] * n_ch if units is None or isinstance(units, str) else list(units)
    if len(per) != n_ch:
        raise DataFormatError(f"{where}: {len(per)} channel units for {n_ch} channels")
    physical = [u in UV_PER_UNIT for u in per]
    if any(physical) and not all(physical):
        raise DataFormatError(
            f"{where}: some channels state a unit and others do not ({per}); pass --unit to say which "
            f"unit every channel is in ({format_choices(EMG_UNITS)})"
        )
    return per


def _quantise(values: np.ndarray, per: list, step: Any, where: str) -> tuple[Quantised, str, str]:
    """(Quantised, emg_unit, unit_source) of the samples in the given per-channel units."""
    x = np.asarray(values, np.float64)
    bad = ~np.isfinite(x)
    if bad.any():
        raise DataFormatError(
            f"{where}: EMG holds {int(bad.sum())} NaN or infinite sample(s) (first in channel "
            f"{int(np.flatnonzero(bad.any(axis=0))[0])}); samples must be finite"
        )
    if per[0] not in UV_PER_UNIT:
        try:
            return quantise_uV(x, step_uV=1.0, exact=True), "counts", "counts"
        except InvalidInputError as e:
            raise DataFormatError(
                f"{where}: the EMG unit is unknown (counts) but the values (from {x.min():.6g} to "
                f"{x.max():.6g}) are not int16 counts: {e}; pass --unit uV, mV or V to say what they are"
            ) from None
    try:
        factor = np.array([UV_PER_UNIT[u] for u in per])
        x = x * factor  # a new array: never the caller's
        step_uV = None
        if step is not None:
            s = np.broadcast_to(np.asarray(step, np.float64), factor.shape) * factor
            if np.all(s > 0) and np.ptp(s) <= 1e-9 * s.max():
                step_uV = float(s[0])
        return quantise_uV(x, step_uV=step_uV), "uV", ",".join(dict.fromkeys(per))
    except InvalidInputError as e:
        raise DataFormatError(f"{where}: {e}") from None


def assemble(
    values: np.ndarray,
    *,
    where: str,
    provenance: Provenance,
    options: ImportOptions,
    fs: float | None,
    units: str | Sequence[str | None] | None,
    unit_source: str | None = None,
    step: float | np.ndarray | None = None,
    labels: np.ndarray,
    class_names: Sequence[str],
    label_track: str,
    channel_names: Sequence[str] | None = None,
    subject: int | None = None,
    session: int | None = None,
    split: np.ndarray | None = None,
    repetition: np.ndarray | None = None,
    attrs: dict[str, Any] | None = None,
) -> Recording:
    """Build the recording of one imported session.

    Args:
        values: (n, C) samples as the file holds them (any real dtype), in ``units``.
        where: the file, for messages.
        provenance: where the samples came from.
        options: the user's options (``fs``, ``unit``, ``subject``, ``session``, ``label_track``
            override what the file says).
        fs: the file's sampling rate, Hz, or None when it states none.
        units: the file's unit (one of :data:`EMG_UNITS`, or None: unknown), for all channels or
            one per channel.
        unit_source: the unit as the file wrote it (default: ``units``).
        step: the file's resolution in its unit (per channel or one for all; EDF's gain, 1 for
            integer samples), or None to detect it.
        labels: (n,) int16 motion ids, -1 at rest.
        class_names: names indexed by motion id.
        label_track: the format's default of "cue" / "observed".
        channel_names: C names (default ``ch1`` …).
        subject, session: the file's subject id and session, or None (defaults 0 and 1).
        split: (n,) track whose changes end a trial (the source file of each sample), or None.
        repetition: (n,) repetition number of each sample, or None (numbered by run).
        attrs: format-specific attributes to add.

    Raises:
        DataFormatError: no sampling rate, too short, units missing or mixed, values that cannot
            be stored, or labels beyond the class names; the message names the file.
    """
    values = np.asarray(values)
    if values.ndim != 2 or values.shape[1] < 1 or values.dtype.kind not in "iuf":
        raise DataFormatError(
            f"{where}: EMG must be a 2-D numeric array (n_samples, n_channels), got {values.dtype} "
            f"of shape {values.shape}"
        )
    n, n_ch = values.shape
    rate = options.fs if options.fs is not None else fs
    if rate is None:
        raise DataFormatError(f"{where}: the file states no sampling rate; pass --fs HZ")
    try:
        rate = check_sampling_rate(rate, "fs")
    except InvalidInputError as e:
        raise DataFormatError(f"{where}: {e}") from None
    need = math.ceil(MIN_DURATION_S * rate - 1e-9)
    if n < need:
        raise DataFormatError(
            f"{where}: the recording is {n / rate:.3g} s long ({n} samples at {rate:g} Hz); the minimum is "
            f"{MIN_DURATION_S} s, one feature window ({need} samples)"
        )
    if labels.shape != (n,):
        raise DataFormatError(f"{where}: {labels.shape[0]} labels for {n} EMG samples")
    top = int(labels.max(initial=-1))
    if top >= len(class_names):
        raise DataFormatError(f"{where}: motion id {top} has no class name ({len(class_names)} names)")
    per = _units(units, n_ch, options, where)
    q, emg_unit, said = _quantise(values, per, step, where)
    if options.unit is not None:
        said = options.unit
    elif unit_source is not None:
        said = unit_source
    trials, emg_trial, rep_source = build_trials(labels, split=split, repetition=repetition, where=where)
    names = list(channel_names) if channel_names is not None else [f"ch{i + 1}" for i in range(n_ch)]
    if len(names) != n_ch:
        raise DataFormatError(f"{where}: {len(names)} channel names for {n_ch} channels")
    prov = {
        "source_file": provenance.source_file,
        "sha256": provenance.sha256,
        "importer": provenance.importer,
        "options": options.as_dict(),
        "him_version": __version__,
    }
    if provenance.reader:
        prov["reader"] = provenance.reader
    if provenance.files:
        prov["files"] = [list(f) for f in provenance.files]
    core = {
        "session": int(options.session or (session if session is not None else 1)),
        "class_names": [str(c) for c in class_names],
        "channel_names": [str(c) for c in names],
        "emg_unit": emg_unit,
        "emg_unit_source": str(said),
        "label_track": options.label_track or label_track,
        "repetition_source": rep_source,
        "quantisation": {
            "scale_uV": q.scale_uV,
            "max_error_uV": q.max_error_uV,
            "lossless": q.lossless,
            "offset_removed_uV": q.offset_uV.tolist() if np.any(q.offset_uV) else None,
        },
        "provenance": prov,
    }
    extra = {k: v for k, v in (attrs or {}).items() if k not in core}
    sid = options.subject if options.subject is not None else (subject if subject is not None else 0)
    if sid < 0 or core["session"] < 1:
        raise DataFormatError(
            f"{where}: subject {sid} and session {core['session']}; subject ids are ≥ 0 and sessions ≥ 1 "
            "(--subject and --session override the file's)"
        )
    return Recording(
        subject_id=int(sid),
        fs=rate,
        emg=q.counts,
        scale_uV=q.scale_uV if emg_unit == "uV" else 1.0,
        emg_label=labels.astype(np.int16),
        emg_trial=emg_trial,
        trials=trials,
        attrs={**core, **extra},
    )
