"""EDF/EDF+ and BDF/BDF+ files (clinical and research amplifiers), read with pyedflib.

Every signal of the file is an EMG channel; they must share one sampling rate and length (the error
lists each signal's rate and length otherwise). Samples are read as the file's digital values and
converted with each signal's own gain and offset to its physical dimension ("uV", "mV", "V"…): EDF's
16-bit values are stored losslessly, BDF's 24-bit values are requantised as
:mod:`~him.data.importers.quantise` explains. A file whose physical dimension names no unit of
voltage needs ``--unit``; ``--unit counts`` stores the digital values themselves.

EDF+/BDF+ annotations become labels: an annotation naming a class (``--classes``, else every
annotation that is not rest, in order of first appearance) holds from its onset for its duration, or
until the next annotation when it has none. Annotations are cues unless ``--label-track observed``
says otherwise.
"""

from __future__ import annotations

import importlib.metadata

import numpy as np

from him.data.importers.core import ImportOptions, Provenance, assemble, missing_extra, parse_unit
from him.data.importers.labels import events_to_labels, resolve_classes
from him.data.importers.paths import SourceFile
from him.data.manifest import file_sha256
from him.data.recording import Recording
from him.errors import DataFormatError

__all__ = ["import_edf"]


def import_edf(src: SourceFile, options: ImportOptions) -> Recording:
    """One EDF(+) or BDF(+) file (see the module docstring).

    Raises:
        ImportError: pyedflib is not installed (the message names the extra to install).
        DataFormatError: unreadable, no signals, signals of differing rates or lengths, units
            missing or mixed, and every refusal of :func:`~him.data.importers.core.assemble`.
    """
    try:
        import pyedflib
    except ImportError:
        raise missing_extra("pyedflib") from None
    where = src.relative
    try:
        reader = pyedflib.EdfReader(str(src.path))
    except (OSError, ValueError, RuntimeError) as e:
        raise DataFormatError(f"{where}: cannot read as EDF/BDF ({e})") from None
    try:
        n_sig = reader.signals_in_file
        if n_sig == 0:
            raise DataFormatError(f"{where}: the file holds no signals")
        names = [str(s).strip() for s in reader.getSignalLabels()]
        rates = [float(reader.getSampleFrequency(i)) for i in range(n_sig)]
        lengths = [int(k) for k in reader.getNSamples()[:n_sig]]
        if len(set(rates)) != 1 or len(set(lengths)) != 1:
            listing = "; ".join(
                f"{s!r} {r:g} Hz, {k} samples" for s, r, k in zip(names, rates, lengths, strict=True)
            )
            raise DataFormatError(
                f"{where}: the signals differ in rate or length ({listing}); every EMG channel must have "
                "one rate and one length"
            )
        digital = np.stack([reader.readSignal(i, digital=True) for i in range(n_sig)], axis=1)
        pmin = np.array([reader.getPhysicalMinimum(i) for i in range(n_sig)], np.float64)
        pmax = np.array([reader.getPhysicalMaximum(i) for i in range(n_sig)], np.float64)
        dmin = np.array([reader.getDigitalMinimum(i) for i in range(n_sig)], np.float64)
        dmax = np.array([reader.getDigitalMaximum(i) for i in range(n_sig)], np.float64)
        dims = [str(reader.getPhysicalDimension(i)).strip() for i in range(n_sig)]
        onsets, durations, texts = reader.readAnnotations()
        kind = "BDF" if reader.filetype in (pyedflib.FILETYPE_BDF, pyedflib.FILETYPE_BDFPLUS) else "EDF"
    finally:
        reader.close()
    gain = (pmax - pmin) / np.where(dmax > dmin, dmax - dmin, 1.0)
    if options.unit == "counts":
        values, step, units = digital, 1.0, "counts"
    else:
        offset = pmin - gain * dmin
        values = digital * gain + offset
        step, units = gain, [parse_unit(d) for d in dims]
    fs = rates[0]
    n = digital.shape[0]
    texts = [str(t) for t in texts]
    class_names, ids = resolve_classes(list(dict.fromkeys(texts)), options.classes, where)
    start = np.rint(np.asarray(onsets, np.float64) * fs).astype(np.int64)
    dur = np.asarray(durations, np.float64)
    stop = np.where(dur > 0, start + np.rint(np.where(dur > 0, dur, 0) * fs).astype(np.int64), -1)
    labels = events_to_labels(n, start, np.array([ids.get(t, -1) for t in texts], np.int64), stop)
    return assemble(
        values,
        where=where,
        provenance=Provenance(
            src.relative, file_sha256(src.path), "edf", f"pyedflib {importlib.metadata.version('pyedflib')}"
        ),
        options=options,
        fs=fs,
        units=units,
        unit_source=",".join(dict.fromkeys(d or "unknown" for d in dims)),
        step=step,
        labels=labels,
        class_names=class_names,
        label_track="cue",
        channel_names=names,
        attrs={"file_type": kind, "annotations": len(texts)},
    )
