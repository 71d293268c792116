"""Writers of small source files for the importer tests: XDF (a minimal writer), MATLAB 7.3, EDF.

XDF is a chunked binary format (https://github.com/sccn/xdf/wiki/Specifications): the magic
``XDF:``, then chunks ``[NumLengthBytes][Length][Tag][Content]``. This writer emits a FileHeader,
one StreamHeader per stream, one Samples chunk per stream (every sample with its time stamp) and a
StreamFooter, which is what LabRecorder writes minus clock offsets and boundaries.
"""

from __future__ import annotations

import struct
from pathlib import Path
from typing import Any
from xml.sax.saxutils import escape

import h5py
import numpy as np

__all__ = ["XdfStream", "write_edf", "write_mat_v73", "write_xdf"]

_XDF_FORMATS = {
    "float32": np.float32,
    "double64": np.float64,
    "int8": np.int8,
    "int16": np.int16,
    "int32": np.int32,
    "int64": np.int64,
}


def _varlen(n: int) -> bytes:
    if n < 256:
        return b"\x01" + bytes([n])
    if n < 2**32:
        return b"\x04" + struct.pack("<I", n)
    return b"\x08" + struct.pack("<Q", n)


def _chunk(tag: int, content: bytes) -> bytes:
    body = struct.pack("<H", tag) + content
    return _varlen(len(body)) + body


class XdfStream:
    """One stream to write: numeric samples (n, C) or string markers, with time stamps in s."""

    def __init__(
        self,
        name: str,
        type_: str,
        fs: float,
        channel_format: str,
        samples: Any,
        stamps: np.ndarray,
        *,
        labels: list[str] | None = None,
        units: list[str] | None = None,
    ) -> None:
        self.name, self.type, self.fs, self.format = name, type_, fs, channel_format
        self.samples, self.stamps = samples, np.asarray(stamps, np.float64)
        self.labels, self.units = labels, units

    @property
    def n_channels(self) -> int:
        return 1 if self.format == "string" else int(np.asarray(self.samples).shape[1])

    def header(self) -> bytes:
        desc = ""
        if self.labels is not None:
            chans = "".join(
                f"<channel><label>{escape(lab)}</label><unit>{escape(u)}</unit><type>EMG</type></channel>"
                for lab, u in zip(self.labels, self.units or [""] * len(self.labels), strict=True)
            )
            desc = f"<desc><channels>{chans}</channels></desc>"
        return (
            f'<?xml version="1.0"?><info><name>{escape(self.name)}</name><type>{escape(self.type)}</type>'
            f"<channel_count>{self.n_channels}</channel_count><nominal_srate>{self.fs}</nominal_srate>"
            f"<channel_format>{self.format}</channel_format><source_id>test</source_id>"
            f"<created_at>0</created_at>{desc}</info>"
        ).encode()

    def samples_chunk(self) -> bytes:
        out = [_varlen(len(self.stamps))]
        if self.format == "string":
            for ts, text in zip(self.stamps, self.samples, strict=True):
                raw = text.encode()
                out.append(b"\x08" + struct.pack("<d", ts) + _varlen(len(raw)) + raw)
        else:
            values = np.asarray(self.samples, dtype=np.dtype(_XDF_FORMATS[self.format]).newbyteorder("<"))
            for ts, row in zip(self.stamps, values, strict=True):
                out.append(b"\x08" + struct.pack("<d", ts) + row.tobytes())
        return b"".join(out)


def write_xdf(path: Path, streams: list[XdfStream], *, truncate: int = 0) -> Path:
    """Write ``streams`` to ``path``; ``truncate`` > 0 cuts that many bytes off the end."""
    data = [b"XDF:", _chunk(1, b'<?xml version="1.0"?><info><version>1.0</version></info>')]
    for sid, s in enumerate(streams, start=1):
        data.append(_chunk(2, struct.pack("<I", sid) + s.header()))
    for sid, s in enumerate(streams, start=1):
        data.append(_chunk(3, struct.pack("<I", sid) + s.samples_chunk()))
    for sid, s in enumerate(streams, start=1):
        first, last = (s.stamps[0], s.stamps[-1]) if len(s.stamps) else (0.0, 0.0)
        footer = (
            f'<?xml version="1.0"?><info><first_timestamp>{first}</first_timestamp><last_timestamp>{last}'
            f"</last_timestamp><sample_count>{len(s.stamps)}</sample_count></info>"
        ).encode()
        data.append(_chunk(6, struct.pack("<I", sid) + footer))
    raw = b"".join(data)
    path.write_bytes(raw[: len(raw) - truncate] if truncate else raw)
    return path


def write_mat_v73(path: Path, variables: dict[str, np.ndarray]) -> Path:
    """A MATLAB 7.3 file as MATLAB writes it: HDF5 with a 512-byte text header, arrays transposed."""
    with h5py.File(path, "w", userblock_size=512) as f:
        for name, value in variables.items():
            a = np.atleast_2d(np.asarray(value))
            ds = f.create_dataset(name, data=a.T)
            ds.attrs["MATLAB_class"] = np.bytes_({"f": "double", "u": "uint8", "i": "int32"}[a.dtype.kind])
    header = (
        b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5 schema 1.00 ."
    )
    with path.open("r+b") as fh:
        fh.write(header.ljust(116, b" ") + b"\x00" * 8 + b"\x00\x02IM")
    return path


def write_edf(
    path: Path,
    signals: np.ndarray,
    fs: float | list[float],
    *,
    dimension: str = "uV",
    physical: float = 3276.7,
    digital: tuple[int, int] = (-32767, 32767),
    annotations: list[tuple[float, float, str]] = (),
    bdf: bool = False,
    labels: list[str] | None = None,
) -> Path:
    """An EDF+ (or BDF+) file of ``signals`` (list of 1-D arrays or (n, C)) in physical units."""
    import pyedflib

    chans = list(signals.T) if isinstance(signals, np.ndarray) else list(signals)
    rates = fs if isinstance(fs, list) else [fs] * len(chans)
    kind = pyedflib.FILETYPE_BDFPLUS if bdf else pyedflib.FILETYPE_EDFPLUS
    w = pyedflib.EdfWriter(str(path), len(chans), file_type=kind)
    try:
        heads = []
        for i, r in enumerate(rates):
            heads.append(
                {
                    "label": (labels or [f"EMG{j + 1}" for j in range(len(chans))])[i],
                    "dimension": dimension,
                    "sample_frequency": r,
                    "physical_min": -physical,
                    "physical_max": physical,
                    "digital_min": digital[0],
                    "digital_max": digital[1],
                }
            )
        w.setSignalHeaders(heads)
        w.set_number_of_annotation_signals(4)  # room for several annotations per 1 s data record
        for onset, duration, text in annotations:
            w.writeAnnotation(onset, duration, text)
        w.writeSamples([np.ascontiguousarray(c, np.float64) for c in chans])
    finally:
        w.close()
    return path
