"""XDF files (LabRecorder's format for Lab Streaming Layer recordings), read with pyxdf.

One file holds several streams. The importer takes:

* the EMG stream: the one named by ``--emg-stream``, else the only numeric stream with a nominal
  rate whose type or name contains "EMG" (case ignored). With none or several, the error lists the
  streams and asks for ``--emg-stream``. The rate is the nominal one (``--fs`` overrides); the
  effective rate pyxdf measures is kept in ``attrs["fs_effective_hz"]``. Channel labels and units
  come from the stream's ``desc/channels/channel`` entries when present.
* the marker stream: ``--marker-stream``, else the only stream of type "Markers" (or of string
  samples at an irregular rate). Each marker names a class (``--classes``, else every marker that
  is not rest, in order of first appearance) and holds from its time stamp to the next marker; a
  marker meaning rest ("rest", …) or naming no class ends it. Markers are cues: the label track is
  "cue". Without a marker stream the recording has no trials (a warning says so).

Clock synchronisation and dejittering are pyxdf's (``load_xdf`` defaults); markers are placed on the
EMG sample at or after their time stamp. pyxdf skips over a corrupted chunk with a logged error
instead of raising; such a file is refused here.
"""

from __future__ import annotations

import importlib.metadata
import logging
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from him.data.importers.core import ImportOptions, Provenance, assemble, missing_extra, parse_unit
from him.data.importers.labels import events_to_labels, resolve_classes
from him.data.importers.paths import SourceFile
from him.data.manifest import file_sha256
from him.data.recording import Recording
from him.errors import DataFormatError

__all__ = ["import_xdf"]

log = logging.getLogger(__name__)

_NUMERIC = ("float32", "double64", "int8", "int16", "int32", "int64")


class _Errors(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.ERROR)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


@contextmanager
def _pyxdf_errors() -> Iterator[_Errors]:
    handler = _Errors()
    logger = logging.getLogger("pyxdf")
    logger.addHandler(handler)
    try:
        yield handler
    finally:
        logger.removeHandler(handler)


def _field(info: dict[str, Any], key: str, default: str = "") -> str:
    v = info.get(key)
    while isinstance(v, list):
        v = v[0] if v else None
    return default if v is None else str(v)


def _describe(s: dict[str, Any]) -> str:
    i = s["info"]
    rate = _field(i, "nominal_srate", "0")
    return (
        f"{_field(i, 'name')!r} (type {_field(i, 'type')!r}, {_field(i, 'channel_count')} ch of "
        f"{_field(i, 'channel_format')}, {rate} Hz)"
    )


def _rate(s: dict[str, Any]) -> float:
    try:
        return float(_field(s["info"], "nominal_srate", "0"))
    except ValueError:
        return 0.0


def _is_numeric(s: dict[str, Any]) -> bool:
    return _field(s["info"], "channel_format") in _NUMERIC and _rate(s) > 0


def _is_marker(s: dict[str, Any]) -> bool:
    i = s["info"]
    return _field(i, "type").lower() == "markers" or (
        _field(i, "channel_format") == "string" and _rate(s) == 0
    )


def _by_name(streams: list[dict[str, Any]], name: str, what: str, where: str) -> dict[str, Any]:
    found = [s for s in streams if _field(s["info"], "name") == name]
    if len(found) != 1:
        listing = "; ".join(_describe(s) for s in streams)
        count = "no stream" if not found else f"{len(found)} streams"
        raise DataFormatError(f"{where}: {count} named {name!r} ({what}); the file has: {listing}")
    return found[0]


def _emg_stream(streams: list[dict[str, Any]], options: ImportOptions, where: str) -> dict[str, Any]:
    if options.emg_stream is not None:
        s = _by_name(streams, options.emg_stream, "EMG", where)
        if not _is_numeric(s):
            raise DataFormatError(f"{where}: stream {_describe(s)} is not numeric at a regular rate")
        return s
    found = [
        s
        for s in streams
        if _is_numeric(s) and "emg" in (_field(s["info"], "type") + _field(s["info"], "name")).lower()
    ]
    if len(found) == 1:
        return found[0]
    if not found:
        listing = "; ".join(_describe(s) for s in streams) or "no streams"
        raise DataFormatError(
            f"{where}: no EMG-like stream (numeric, at a regular rate, 'EMG' in its type or name); the file "
            f"has: {listing}; name the EMG stream with --emg-stream NAME"
        )
    names = ", ".join(repr(_field(s["info"], "name")) for s in found)
    raise DataFormatError(
        f"{where}: {len(found)} EMG-like streams ({names}); choose one with --emg-stream NAME"
    )


def _marker_stream(
    streams: list[dict[str, Any]], options: ImportOptions, where: str
) -> dict[str, Any] | None:
    if options.marker_stream is not None:
        return _by_name(streams, options.marker_stream, "markers", where)
    found = [s for s in streams if _is_marker(s)]
    if len(found) > 1:
        names = ", ".join(repr(_field(s["info"], "name")) for s in found)
        raise DataFormatError(
            f"{where}: {len(found)} marker streams ({names}); choose one with --marker-stream NAME"
        )
    return found[0] if found else None


def _channels(info: dict[str, Any], n_ch: int) -> tuple[list[str], list[str]]:
    """Channel labels and unit strings from ``desc/channels/channel`` (defaults ``ch<i>`` and "")."""
    labels, units = [f"ch{i + 1}" for i in range(n_ch)], [""] * n_ch
    try:
        entries = info["desc"][0]["channels"][0]["channel"]
    except (KeyError, IndexError, TypeError):
        return labels, units
    if not isinstance(entries, list) or len(entries) != n_ch:
        return labels, units
    for i, ch in enumerate(entries):
        if isinstance(ch, dict):
            labels[i] = _field(ch, "label", labels[i]) or labels[i]
            units[i] = _field(ch, "unit")
    return labels, units


def import_xdf(src: SourceFile, options: ImportOptions) -> Recording:
    """One XDF file (see the module docstring).

    Raises:
        ImportError: pyxdf is not installed (the message names the extra to install).
        DataFormatError: unreadable or corrupted, no or several EMG streams, several marker
            streams, markers that match none of ``--classes``, and every refusal of
            :func:`~him.data.importers.core.assemble`.
    """
    try:
        import pyxdf
    except ImportError:
        raise missing_extra("pyxdf") from None
    where = src.relative
    with _pyxdf_errors() as errors:
        try:
            streams, _ = pyxdf.load_xdf(str(src.path))
        except Exception as e:  # pyxdf raises bare Exception, OSError, struct.error, XML errors
            raise DataFormatError(f"{where}: cannot read as XDF ({type(e).__name__}: {e})") from None
    if errors.messages:
        raise DataFormatError(f"{where}: the XDF file is corrupted ({errors.messages[0]})")
    emg_s = _emg_stream(streams, options, where)
    marker_s = _marker_stream(streams, options, where)
    info = emg_s["info"]
    values = np.asarray(emg_s["time_series"])
    stamps = np.asarray(emg_s["time_stamps"], np.float64)
    n_ch = int(_field(info, "channel_count", "0"))
    if values.ndim != 2 or values.shape[1] != n_ch:
        raise DataFormatError(f"{where}: EMG stream holds {values.shape} samples for {n_ch} channels")
    names, unit_text = _channels(info, n_ch)
    units = [parse_unit(u) if u else None for u in unit_text]
    labels, class_names, markers = _labels(marker_s, stamps, values.shape[0], options, where)
    attrs = {
        "stream": _field(info, "name"),
        "stream_type": _field(info, "type"),
        "fs_effective_hz": float(info.get("effective_srate", 0.0) or 0.0),
        "markers": markers,
    }
    return assemble(
        values,
        where=where,
        provenance=Provenance(
            src.relative, file_sha256(src.path), "xdf", f"pyxdf {importlib.metadata.version('pyxdf')}"
        ),
        options=options,
        fs=_rate(emg_s),
        units=units,
        unit_source=",".join(dict.fromkeys(u or "unknown" for u in unit_text)),
        step=1.0 if values.dtype.kind in "iu" else None,
        labels=labels,
        class_names=class_names,
        label_track="cue",
        channel_names=names,
        attrs=attrs,
    )


def _labels(
    marker_s: dict[str, Any] | None, stamps: np.ndarray, n: int, options: ImportOptions, where: str
) -> tuple[np.ndarray, list[str], str | None]:
    if marker_s is None:
        log.warning("%s: no marker stream; the recording has no labels and no trials", where)
        return np.full(n, -1, np.int16), list(options.classes or ()), None
    series = marker_s["time_series"]
    text = [str(row[0]) if len(row) else "" for row in series]
    observed = list(dict.fromkeys(text))
    class_names, ids = resolve_classes(observed, options.classes, where)
    onsets = np.searchsorted(stamps, np.asarray(marker_s["time_stamps"], np.float64), side="left")
    event_ids = np.array([ids.get(t, -1) for t in text], np.int64)
    return events_to_labels(n, onsets, event_ids), class_names, _field(marker_s["info"], "name")
